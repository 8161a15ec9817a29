"""The arch regime map (docs/strait.md): arch or flow at the strait's mouth over wind speed by channel
width, per method. SPH (explicit) and the grid at two resolutions (Delta and Delta/2: does the
answer depend on particle or cell size?), the DEM over five packing seeds (the fraction of them
that jam: Damsgaard et al. 2018 find jamming a chance event).

The plan is 3 winds x 3 widths x (2 SPH + 2 grid + 5 DEM + 5 DEM at floe friction 0.9) = 126
six-day runs with the paper's Mohr-Coulomb law, and the rheology as a dimension: the sea-ice
field's elliptical law (strait_elliptical's set-up: free-slip coasts, quadratic drag, compact ice)
at e = 2, 1.8, 1.6 and 1.4 through the implicit SPH and the grid's Picard and mEVP at Delta = 5 km,
the mEVP twice (the defaults, alpha = beta = 300 and 500 iterations, and with Kimmritz et al.'s
bound met: strait_elliptical's RUNS), 3 x 3 x 4 x 4 = 144 more (the implicit SPH 1-4 minutes a run, the grid's Picard and
default mEVP 6-8 s, the bound-met mEVP about 70 s), 270 in all. Measured here (one core a run, two at a time): SPH ~1 min at Delta = 5 km and
5-12 min at 2.5 km (four times the particles, steps half as long); the grid 2-4 min at 5 km and
17-32 min at 2.5 km (four times the cells, more Picard iterations and more halved steps), so the
grid's finer row alone is about 3.7 hours of one core. The DEM's second row repeats the five
packings with floe friction mu = 0.9, with which the DEM arched in the 20 km channel
(docs/strait.md): the map then shows where the discrete floes jam, against the default mu = 0.3
with which they do not.

The plan takes hours: the figure is drawn by ``broken-ice figures --long`` (or ``--only
arch_regime_map``) and, from whatever of it is cached, by ``figures --cached`` (a cell whose run
is missing is drawn as "not run"). ``--quick`` draws a coarse one-day version (every cell
"undecided": one day cannot show an arch) as a smoke test of the plumbing.

A channel of width w keeps the strait's centre line (x = 75 km) and funnel: its coasts and gate
are overridden by index (``coasts.0.points``, ``gates.0.a``, ...) from the shipped ``strait``.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from .common import STRAIT, Section, case, save
from .strait_elliptical import ELLIPTICAL
from .strait_elliptical import RUNS as ELLIPTICAL_RUNS

NAME = "arch_regime_map"  # in LONG_FIGURES
PARTIAL = True  # ``figures --cached`` draws it from the runs there are

CENTRE = 75e3
#: the shipped strait's wind, m/s: no override for it, so its cells share strait_arch's runs (and
#: the quick map's 40 km cells are strait_arch's quick runs)
SCENE_WIND = 5.3
FULL = {
    "winds": (5.3, 7.5, 9.3),
    "widths": (20e3, 40e3, 60e3),
    "spacings": (5000.0, 2500.0),
    "seeds": (2024, 1, 2, 3, 4),
    "dem_mu": (None, 0.9),
    "e": (2.0, 1.8, 1.6, 1.4),
}
QUICK = {
    "winds": (SCENE_WIND,),
    "widths": (20e3, 40e3),
    "spacings": (10000.0,),
    "seeds": (2024, 1),
    "dem_mu": (None,),
    "e": (2.0,),
}
#: regime -> colour index
CODES = {"flow": 0, "arch": 1, "undecided": 2, None: 3, "some": 4}  # "some": a minority of the DEM's seeds jam
COLOURS = ListedColormap(["#4c9be8", "#d6604d", "#bbbbbb", "#ffffff", "#f4a582"])
GATE = "mouth"


def plan(quick: bool) -> dict:
    return QUICK if quick else FULL


#: the shipped strait's channel width, m: its cases are the strait's own (shared with strait_arch)
SCENE_WIDTH = 40e3


def geometry(width: float) -> dict:
    """The overrides of a strait whose channel is ``width`` wide (m); none for the scene's own."""
    if width == SCENE_WIDTH:
        return {}
    w, e = CENTRE - width / 2, CENTRE + width / 2
    west = [[0.0, 400e3], [0.0, 150e3], [w, 100e3], [w, -150e3]]
    east = [[150e3, 400e3], [150e3, 150e3], [e, 100e3], [e, -150e3]]
    return {
        "coasts.0.points": west,
        "coasts.1.points": east,
        "gates.0.a": [e + 20e3, 90e3],
        "gates.0.b": [w - 20e3, 90e3],
    }


def _case(quick, method, wind, width, **sets):
    items = {**geometry(width), **({} if wind == SCENE_WIND else {"wind.speed": wind}), **sets}
    return case(STRAIT, method, quick=quick, **{k.replace(".", "__"): v for k, v in items.items()})


def _resolution(quick, spacing):
    if quick:
        return {}
    if spacing == plan(quick)["spacings"][0]:
        return {}
    scale = spacing / plan(quick)["spacings"][0]
    return {"ice.spacing": spacing, "ice.floe_diameter": f"[{2800.0 * scale}, {7000.0 * scale}]", "grid.dx": spacing}


def sph_case(quick, wind, width, spacing):
    return _case(quick, "sph", wind, width, **_resolution(quick, spacing))


def grid_case(quick, wind, width, spacing):
    return _case(quick, "grid", wind, width, **_resolution(quick, spacing))


def dem_case(quick, wind, width, seed, mu=None):
    """A DEM case; ``mu`` the floes' friction coefficient (None: the scene's, sin(phi) = 0.3)."""
    return _case(
        quick,
        "dem",
        wind,
        width,
        **({} if seed == 2024 else {"ice.seed": seed}),
        **({} if mu is None else {"dem.mu": mu}),
    )


def elliptical_case(quick, wind, width, e, run):
    """A case of the elliptical law at ``e``: strait_elliptical's set-up (free slip, quadratic
    drag, compact ice) and its ``run`` (a row of its RUNS: the implicit SPH or a grid solver)."""
    _, _, method, sets = run
    return _case(quick, method, wind, width, **{**ELLIPTICAL, **sets, "rheology__e": e})


def cases(quick: bool):
    p = plan(quick)
    out = []
    for wind in p["winds"]:
        for width in p["widths"]:
            out += [sph_case(quick, wind, width, s) for s in p["spacings"]]
            out += [grid_case(quick, wind, width, s) for s in p["spacings"]]
            out += [dem_case(quick, wind, width, seed, mu) for mu in p["dem_mu"] for seed in p["seeds"]]
            out += [elliptical_case(quick, wind, width, e, run) for e in p["e"] for run in ELLIPTICAL_RUNS]
    return out


def regime(runs, c):
    """The gate's verdict of a case: "arch", "flow", "undecided", or None when not run.

    A run that stopped early (unstable, or the grid's ice at its box edge) keeps the verdict of
    the series it has: decided when the days it ran decide it (the rule needs two days for
    "flow", a whole day below the threshold for "arch"), otherwise "undecided".
    :func:`stopped` says which runs those are, and when and why they stopped."""
    if c not in runs:
        return None
    return _gate(runs, c).get("arch_regime", "undecided")


def _gate(runs, c) -> dict:
    """The gate's entry of a cached run's summary (empty when it has none)."""
    return (runs.summary(c).get("gates") or {}).get(GATE) or {}


def reason(runs, c) -> str:
    """The arch rule's reason for the verdict of a cached run of ``c`` (its summary's)."""
    return _gate(runs, c).get("arch_reason", "")


def stopped(runs, c) -> str | None:
    """Why a cached run of ``c`` stopped before its end (its summary's reason), or None."""
    if c not in runs or runs.summary(c).get("status") == "ok":
        return None
    s = runs.summary(c)
    return f"{s.get('status')} at {s.get('t_end_s', 0.0) / 86400:.2f} d: {s.get('reason', '')}"


def draw(runs, out_dir, quick: bool) -> Section:
    p = plan(quick)
    winds, widths = p["winds"], p["widths"]
    rows = [(f"SPH, Delta = {s / 1e3:g} km", lambda w, b, s=s: [sph_case(quick, w, b, s)]) for s in p["spacings"]]
    rows += [(f"grid, dx = {s / 1e3:g} km", lambda w, b, s=s: [grid_case(quick, w, b, s)]) for s in p["spacings"]]
    rows += [
        (
            f"DEM, {len(p['seeds'])} seeds" + ("" if mu is None else f", floe friction {mu:g}"),
            lambda w, b, mu=mu: [dem_case(quick, w, b, seed, mu) for seed in p["seeds"]],
        )
        for mu in p["dem_mu"]
    ]
    # the continua's law is named (the DEM's floes have their contacts' friction, no rheology)
    rows = [(title + (", Mohr-Coulomb" if title.startswith(("SPH", "grid")) else ""), make) for title, make in rows]
    # one row of panels per e (a panel per solver), below the Mohr-Coulomb and DEM panels
    ncol = len(ELLIPTICAL_RUNS)
    rows += [None] * (-len(rows) % ncol)
    rows += [
        (
            f"{run[0]}, elliptical e = {e:g}",
            lambda w, b, e=e, run=run: [elliptical_case(quick, w, b, e, run)],
        )
        for e in p["e"]
        for run in ELLIPTICAL_RUNS
    ]
    rows += [None] * (-len(rows) % ncol)
    nrow = len(rows) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.8 * ncol + 0.6, 3.6 * nrow), layout="constrained", squeeze=False)
    blank = [ax for ax, row in zip(axes.flat, rows) if row is None]
    for ax in blank:
        ax.set_axis_off()
    if blank:
        labels = ("flow", "arch (or held from the start)", "undecided", "not run", "a minority of packings jam")
        handles = [Patch(facecolor=COLOURS(i), edgecolor="0.5", label=label) for i, label in enumerate(labels)]
        blank[0].legend(handles=handles, loc="center", fontsize=9, title="the gate's verdict over 6 days")
    numbers, missing = [], 0
    for ax, row in zip(axes.flat, rows):
        if row is None:
            continue
        title, make = row
        code = np.full((len(widths), len(winds)), CODES[None], dtype=float)
        text = [["" for _ in winds] for _ in widths]
        for i, width in enumerate(widths):
            for j, wind in enumerate(winds):
                planned = make(wind, width)
                verdicts = [regime(runs, c) for c in planned]
                early = [(c, v, why) for c, v in zip(planned, verdicts) if (why := stopped(runs, c))]
                for _case, v, why in early:
                    numbers.append(
                        (
                            f"{title}: wind {wind:g} m/s, channel {width / 1e3:g} km: stopped early",
                            why + ("" if v is None else f"; the verdict of its series: {v}"),
                            "",
                        )
                    )
                missing += sum(v is None for v in verdicts)
                done = [v for v in verdicts if v is not None]
                if not done:
                    text[i][j] = "not run"
                    continue
                if len(verdicts) == 1:
                    code[i, j] = CODES[done[0]]
                    text[i][j] = done[0] + (
                        f"\n(stopped at\n{runs.summary(early[0][0])['t_end_s'] / 86400:.1f} d)" if early else ""
                    )
                else:  # the DEM's seeds: the fraction of the decided ones that jam
                    decided = [v for v in done if v in ("arch", "flow")]
                    jam = sum(v == "arch" for v in decided)
                    if not decided or jam * 2 == len(decided):
                        code[i, j] = CODES["undecided"]
                    else:
                        code[i, j] = (
                            CODES["arch"] if jam * 2 > len(decided) else CODES["some"] if jam else CODES["flow"]
                        )
                    text[i][j] = f"{jam}/{len(decided)} jam" + (
                        f"\n{len(done) - len(decided)} undecided" if len(done) > len(decided) else ""
                    )
                undecided = [why for c, v in zip(planned, verdicts) if v == "undecided" and (why := reason(runs, c))]
                if undecided:
                    numbers.append(
                        (f"{title}: wind {wind:g} m/s, channel {width / 1e3:g} km: undecided", "; ".join(undecided), "")
                    )
                numbers.append(
                    (f"{title}: wind {wind:g} m/s, channel {width / 1e3:g} km", " ".join(text[i][j].split()), "")
                )
        ax.imshow(code, cmap=COLOURS, vmin=-0.5, vmax=4.5, origin="lower", aspect="auto")
        ax.grid(False)
        for i in range(len(widths)):
            for j in range(len(winds)):
                ax.text(j, i, text[i][j], ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(winds)), [f"{w:g}" for w in winds])
        ax.set_yticks(range(len(widths)), [f"{w / 1e3:g}" for w in widths])
        ax.set(xlabel="wind speed (m/s)", ylabel="channel width (km)", title=title)
    path = save(fig, out_dir, NAME)
    total = len(cases(quick))
    numbers.insert(
        0,
        (
            "runs of the plan computed",
            f"{total - missing} of {total}",
            "Marquis et al. (2024): SPH arches at 5.3 m/s, not at 7.5; no particle-size dependence",
        ),
    )
    return Section(
        NAME,
        "Arch regime map: wind by channel width, per method",
        [path],
        "Each cell: the gate's verdict (comparisons/arch.py) for one six-day run of the strait with that wind "
        "and channel width, with the paper's Mohr-Coulomb law (SPH explicit, the grid) or the floes' contacts (the "
        "DEM), or with the elliptical law at the e of the panel (free-slip coasts, quadratic drag, compact ice: "
        "strait_elliptical's set-up; the implicit SPH and both grid solvers at 5 km) (red: arch, blue: flow, grey: undecided, white: not run; a run that stopped early keeps the "
        "verdict of the days it ran when that is decided, and says so); the DEM's cells give the "
        "fraction of the decided packing seeds that jammed (red when most did, pink when some but fewer than half did, "
        "grey when none is decided or half did).",
        numbers,
    )
