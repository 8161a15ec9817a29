"""Speed against accuracy on the straight coast: error against Eqs. 41 and 39 versus wall time,
for SPH at several C and resolutions, the DEM at several steps and floe counts, and pymunk."""

from __future__ import annotations

import matplotlib.pyplot as plt

from ..results import is_grid
from . import layout
from .common import STRAIGHT, Reading, Section, case, finish
from .convergence import delta_cases, dt_cases
from .convergence import grid_cases as _grid_cases

NAME = "speed_vs_accuracy"
DEM_FRACTIONS = (0.01, 0.02, 0.05)
# A pack of floes starting at rest takes about a day to compact against the coast (docs/dem.md):
# the discrete runs go on for three days, and every method is scored on the mean of its last
# quarter, so stick-slip swings of the floes average out.
FLOE_DAYS = {"time__t_end": 3 * 86400.0, "time__output_interval": 7200.0}
FLOE_SIZES = ("[2000.0, 5000.0]", "[4000.0, 10000.0]", "[8000.0, 20000.0]")


def sph_cases(quick):
    return dt_cases(quick) + delta_cases(quick) + [case(STRAIGHT, quick=quick, sph__dt="auto", sph__eta_max=1e11)]


def dem_cases(quick):
    fr = DEM_FRACTIONS[1:2] if quick else DEM_FRACTIONS
    sizes = FLOE_SIZES[1:2] if quick else FLOE_SIZES
    days = {} if quick else FLOE_DAYS
    out = [case(STRAIGHT, "dem", quick=quick, dem__dt_fraction=f, **days) for f in fr]
    out += [case(STRAIGHT, "dem", quick=quick, ice__floe_diameter=s, **days) for s in sizes if s != FLOE_SIZES[1]]
    return out


def pymunk_cases(quick):
    return [case(STRAIGHT, "pymunk", quick=quick, **({} if quick else FLOE_DAYS))]


def grid_cases(quick):
    """The grid on the whole 16-row scene, as the other methods run it (not the convergence strip)."""
    return _grid_cases(quick, strip=False)[:3]


def cases(quick: bool):
    return sph_cases(quick) + dem_cases(quick) + pymunk_cases(quick) + grid_cases(quick)


def _label(run) -> str:
    r = run.result
    p = r.params
    if r.method == "sph":
        step = "auto" if p.get("dt_mode") == "auto" else f"C={p['C']:g}"
        return f"{step}, D={r.scene.ice.spacing / 1e3:g} km"
    if r.method == "dem":
        return f"dt={run.summary.get('dt_s', 0):.3g} s, {r.n} floes"
    if is_grid(r):
        return f"grid dx={p['dx'] / 1e3:g} km"
    return f"pymunk dt={run.summary.get('dt_s', 0):.3g} s, {r.n} floes"


def draw(runs, out_dir, quick: bool) -> Section:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    numbers = []
    styles = {
        "sph": ("o", "C0", "SPH"),
        "dem": ("s", "C1", "DEM (latching spring, dem.K1 = auto)"),
        "pymunk": ("^", "C2", "pymunk (rigid)"),
        "grid": ("D", "C3", "grid (implicit finite differences)"),
    }
    seen = set()
    marks = {0: [], 1: []}  # per panel: (point, label), placed after the legends
    for c in dict.fromkeys(cases(quick)):  # a case two lists share is drawn once
        run = runs[c]
        s = Reading(run.summary)
        if not s.ok:
            numbers.append((_label(run), f"{s.summary['status']}: {s.summary.get('reason', '')[:60]}", ""))
            continue
        marker, color, name = styles[run.result.method]
        wall = max(s.get("wall_time_s"), 1e-3)
        for j, (ax, key) in enumerate(zip(axes, ("v_rel_error_late", "p_slope_rel_error"))):
            err = s.get(key)
            if err != err:
                continue
            ax.loglog(wall, max(err, 1e-5), marker, color=color, label=name if (name, key) not in seen else None)
            seen.add((name, key))
            marks[j].append(((wall, max(err, 1e-5)), _label(run)))
        numbers.append(
            (
                _label(run),
                f"{100 * s.get('v_rel_error_late'):.2f} % / {100 * s.get('p_slope_rel_error'):.1f} % "
                f"in {s.get('wall_time_s'):.2f} s ({s.summary.get('steps')} steps)",
                "Eq. 41 / Eq. 39",
            )
        )
    axes[0].set(
        xlabel="wall time of the run (s)",
        ylabel="|v_mean - Eq. 41| / Eq. 41 (last quarter of the run)",
        title="(a) along-coast speed",
    )
    axes[1].set(xlabel="wall time of the run (s)", ylabel="|dP/dx - Eq. 39| / Eq. 39", title="(b) pressure gradient")
    for ax in axes:
        ax.legend(fontsize=8)
        ax.margins(0.15)  # room for the labels of the outermost points
    for j, ax in enumerate(axes):  # once every panel has its final size
        if marks[j]:
            layout.place_labels(ax, *zip(*marks[j]), fontsize=7)
    return finish(
        fig,
        out_dir,
        NAME,
        "Speed against accuracy (straight coast)",
        "Each point is one run: its stepping wall time on this machine (compilation excluded) and "
        "its departure from the analytic state (speed: mean over the last quarter of the run; SPH runs "
        "20 h, the floes 3 days because a pack at rest takes about a day to compact). For SPH the error is a discretisation error "
        "(Eq. 41 is the continuum's limit); for the discrete floes it is also a modelling "
        "difference: a pack of disks is not a Mohr-Coulomb continuum with sin(phi) = 0.3, so the "
        "floes need not approach Eq. 41 at any cost. The grid (20 h at dt = 1 h) is the method the paper calls cheaper.",
        numbers,
    )
