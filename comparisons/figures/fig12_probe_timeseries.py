"""Fig. 12: velocity time series at the probe (140, 220) km for C = 0.1 and 0.05."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import probes
from .common import Section, save
from .corner_common import sph

NAME = "fig12_probe_timeseries"


def cases(quick: bool):
    return [sph(quick, C=0.1), sph(quick, C=0.05)]


def draw(runs, out_dir, quick: bool) -> Section:
    a, b = (runs[c] for c in cases(quick))
    sa, sb = probes.series(a.result), probes.series(b.result)
    name = next(iter(sa))
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for ax, comp in zip(axes, ("u", "v")):
        ax.plot(sa[name]["t"] / 86400, sa[name][comp], label="C = 0.1", color="C0")
        ax.plot(sb[name]["t"] / 86400, sb[name][comp], label="C = 0.05", color="C3", ls="--")
        ax.set_ylabel(f"{comp} (m/s)")
        ax.legend(fontsize=8)
    axes[1].set_xlabel("time (days)")
    probe = a.result.scene.probes[0]
    axes[0].set_title(f"Velocity at ({probe.x / 1e3:g}, {probe.y / 1e3:g}) km: (a) x, (b) y component")
    path = save(fig, out_dir, NAME)
    ua, va, ub, vb = sa[name]["u"], sa[name]["v"], sb[name]["u"], sb[name]["v"]
    n = min(len(ua), len(ub))
    both = np.isfinite(ua[:n]) & np.isfinite(ub[:n])
    peak = float(np.nanmax(np.hypot(np.r_[ua, ub], np.r_[va, vb])))
    du = float(np.mean(np.abs(ua[:n] - ub[:n])[both]))
    dv = float(np.mean(np.abs(va[:n] - vb[:n])[both]))
    xa, ya, xb, yb = (r.fields[k][-1] for r in (a.result, b.result) for k in ("x", "y"))
    dpos = float(np.mean(np.hypot(xa - xb, ya - yb)))
    delta = a.result.scene.ice.spacing
    numbers = [("mean |u(C=0.1) - u(C=0.05)| / peak probe speed", f"{100 * du / peak:.2f} %", "issue 4: within 5 %"),
               ("mean |v(C=0.1) - v(C=0.05)| / peak probe speed", f"{100 * dv / peak:.2f} %", "issue 4: within 5 %"),
               ("mean particle-position difference at the end (km)", f"{dpos / 1e3:.2f}", f"issue 4: < Delta/2 = {delta / 2e3:.2f}"),
               ("peak probe speed (m/s)", f"{peak:.4f}", "")]
    return Section(NAME, "Fig. 12: probe velocity for C = 0.1 and 0.05", [path],
                   "The paper finds the two series in reasonable agreement and takes C = 0.1 as appropriate "
                   "for this problem, which the CFL condition controls. The probe sits 2 km from the east "
                   "coast; after the first day the ice there is jammed against the corner and creeps north "
                   "at millimetres to a centimetre per second, and the creep speed depends on the step.",
                   numbers)
