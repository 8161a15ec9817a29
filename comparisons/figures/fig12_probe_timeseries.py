"""Fig. 12: velocity time series at the probe (140, 220) km for C = 0.1 and 0.05.

A third run at C = 0.025 (not in the paper) tests whether the two agree because the series has
converged: the creep of the ice jammed at the probe does not, it falls with the step. A fourth,
the implicit stress (``sph.stress = "implicit"``), is the creep that does not depend on the step.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import metrics, probes
from .common import Section, save
from .corner_common import IMPLICIT_C, sph, sph_implicit

NAME = "fig12_probe_timeseries"


STEPS = (0.1, 0.05, 0.025)
STYLE = {0.1: ("C0", "-"), 0.05: ("C3", "--"), 0.025: ("k", ":"), "implicit": ("C2", "-")}


def cases(quick: bool):
    return [sph(quick, C=C) for C in STEPS] + [sph_implicit(quick)]


def late_creep(result, series) -> tuple[float, float]:
    """The probe's mean v over the second half of the run (m/s), and the fraction of
    particles faster than 1 cm/s at the end."""
    t, v = series["t"], series["v"]
    late = (t >= t[-1] / 2) & np.isfinite(v)
    speed = np.hypot(result.fields["u"][-1], result.fields["v"][-1])
    return float(np.mean(v[late])), float(np.mean(speed > 0.01))


def differences(sa, sb, a, b, name):
    """Mean |du|, |dv| of two probe series, their joint peak speed, and the mean distance
    between the same particles at the end (m)."""
    ua, va, ub, vb = sa[name]["u"], sa[name]["v"], sb[name]["u"], sb[name]["v"]
    n = min(len(ua), len(ub))
    both = np.isfinite(ua[:n]) & np.isfinite(ub[:n])
    peak = float(np.nanmax(np.hypot(np.r_[ua, ub], np.r_[va, vb])))
    du = float(np.mean(np.abs(ua[:n] - ub[:n])[both]))
    dv = float(np.mean(np.abs(va[:n] - vb[:n])[both]))
    xa, ya, xb, yb = (r.fields[k][-1] for r in (a, b) for k in ("x", "y"))
    return du, dv, peak, float(np.mean(np.hypot(xa - xb, ya - yb)))


def draw(runs, out_dir, quick: bool) -> Section:
    keys = STEPS + ("implicit",)
    res = {C: runs[c].result for C, c in zip(keys, cases(quick))}
    ser = {C: probes.series(r) for C, r in res.items()}
    name = next(iter(ser[0.1]))
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for ax, comp in zip(axes, ("u", "v")):
        for C in keys:
            color, ls = STYLE[C]
            label = (
                f"implicit stress, C = {IMPLICIT_C:g} (ours)"
                if C == "implicit"
                else f"C = {C:g}" + (" (ours: is it converged?)" if C == 0.025 else "")
            )
            ax.plot(
                ser[C][name]["t"] / 86400,
                ser[C][name][comp],
                label=label,
                color=color,
                ls=ls,
                lw=2.2 if C == "implicit" else 1.2,
                alpha=0.8 if C == "implicit" else 1.0,
            )
        ax.set_ylabel(f"{comp} (m/s)")
        ax.legend(fontsize=8)
    axes[1].set_xlabel("time (days)")
    probe = res[0.1].scene.probes[0]
    axes[0].set_title(f"Velocity at ({probe.x / 1e3:g}, {probe.y / 1e3:g}) km: (a) x, (b) y component")
    path = save(fig, out_dir, NAME)
    delta = res[0.1].scene.ice.spacing
    numbers = []
    peaks = []
    for Ca, Cb in ((0.1, 0.05), (0.1, 0.025)):
        du, dv, peak, dpos = differences(ser[Ca], ser[Cb], res[Ca], res[Cb], name)
        peaks.append(peak)
        target = "issue 4: within 5 %" if Cb == 0.05 else "not in the paper"
        numbers += [
            (f"mean |u(C={Ca:g}) - u(C={Cb:g})| / peak probe speed", f"{100 * du / peak:.2f} %", target),
            (f"mean |v(C={Ca:g}) - v(C={Cb:g})| / peak probe speed", f"{100 * dv / peak:.2f} %", target),
            (
                f"mean particle-position difference at the end, C={Ca:g} vs {Cb:g} (km)",
                f"{dpos / 1e3:.2f}",
                f"issue 4: < Delta/2 = {delta / 2e3:.2f}" if Cb == 0.05 else "not in the paper",
            ),
        ]
    numbers.append(
        (
            "peak probe speed of the pair (m/s): C = 0.1 and 0.05, C = 0.1 and 0.025",
            f"{peaks[0]:.4f}, {peaks[1]:.4f}",
            "",
        )
    )
    for C in keys:
        creep, moving = late_creep(res[C], ser[C][name])
        what = f"implicit, C = {IMPLICIT_C:g}" if C == "implicit" else f"C = {C:g}"
        numbers.append(
            (
                f"{what} (dt = {res[C].t_end_s / max(res[C].steps, 1):.3g} s): probe v over the second half (m/s), "
                "particles faster than 1 cm/s at the end",
                f"{creep:.4f}, {100 * moving:.0f} %",
                "paper: C = 0.1 appropriate",
            )
        )
    # Nothing else moves: the free-flowing west and the escaped tongue, implicit against C = 0.025.
    boxes = {C: metrics.box_summary(res[C]) for C in (0.025, "implicit")}
    for b in ("west", "tongue"):
        ref, imp = boxes[0.025].get(b, {}), boxes["implicit"].get(b, {})
        if ref.get("n") and imp.get("n"):
            numbers.append(
                (
                    f"speed in the box '{b}' at the end, implicit vs explicit C = 0.025 (m/s)",
                    f"{imp['speed_mean']:.4f} vs {ref['speed_mean']:.4f} "
                    f"({100 * (imp['speed_mean'] / ref['speed_mean'] - 1):+.1f} %)",
                    "issue 13: within 2 %",
                )
            )
    return Section(
        NAME,
        "Fig. 12: probe velocity for C = 0.1 and 0.05 (and 0.025)",
        [path],
        "The paper finds the two series in reasonable agreement and takes C = 0.1 as appropriate "
        "for this problem, which the CFL condition controls. The probe sits 2 km from the east "
        "coast; after the first day the ice there is jammed against the corner and creeps north. "
        "The arrival and the free-flowing west of the field do not depend on the step, but the "
        "creep does: it falls roughly as dt^0.7 from C = 0.1 to 0.05 to 0.025, with the wall "
        "friction law and eta_max making no difference (docs/corner_coast.md). C = 0.1 and 0.05 "
        "meet issue 4's agreement bounds; C = 0.1 against 0.025 does not. The implicit stress (green) "
        "takes the stress at the end of each step: its creep does not depend on the step "
        "(corner_speed_vs_accuracy).",
        numbers,
    )
