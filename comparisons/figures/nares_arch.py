"""Marquis et al.'s Nares Strait (docs/strait.md, "Marquis et al.'s Nares Strait"): the scene
``nares_marquis``, rebuilt from SIMP's source, through every method that can run it, 28 days at
5.3 m/s (Marquis et al.'s arch), at 7.5 m/s (no stable arch, they report) and at 7.5 m/s with ice
twice as thick (an arch again, they report, for thicker ice). Fields of speed at the arch's
formation (or at the first-day peak of the flux, where none forms) and at the end for each method
at 5.3 m/s; the gate's mass flux of every method against time, one panel per forcing, with the
arch threshold (1 % of the first-day peak, comparisons/arch.py).

The methods: the implicit SPH at 7.5 km (the explicit step of this law is 3 ms: 28 days are 8e8
steps, out of reach; docs/strait.md measures its first minutes against SIMP), the grid with mEVP
and with Picard at 15 km and at 7.5 km (two cell sizes), the SPH at 5 and 3.75 km and Picard at 5
and 3.75 km at 5.3 m/s (a panel draws where the arch sits against the particle spacing or cell
size), and the DEM where it can run the scene.
Each 28-day run takes minutes to an hour of one core (REPORT.md states each one's wall time), so
the figure is ``--long``; ``figures --cached`` draws what the cache holds of it (a missing run is
left out and named). ``--quick`` draws six hours at twice the spacing, a smoke test.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import gates
from .common import Section, case, colour_top, save
from .corner_common import nearest_output
from .strait_arch import _map, arch_panel, verdict_text

NAME = "nares_arch"  # in LONG_FIGURES
PARTIAL = True  # ``figures --cached`` draws it from the runs there are
SCENE = "nares_marquis"
GATE = "mouth"


def _sph(label: str, colour: str, **sets) -> tuple:
    """A row of the implicit SPH: 900 s steps unless ``sets`` say otherwise."""
    return (label, colour, "sph", {"sph__stress": "implicit", "sph__dt": 900.0, **sets})


def _picard(label: str, colour: str, **sets) -> tuple:
    """A row of the grid with Picard's solver at the grid's usual 600 s step."""
    return (label, colour, "grid", {"grid__solver": "picard", "grid__dt_max": 600.0, **sets})


#: (label, colour, method, numerics overrides); the grid's step at 15 km keeps Kimmritz et al.'s
#: gamma = c zeta_max dt / (m dx^2) of the scene's 7.5 km and 120 s (docs/strait.md); Picard takes
#: the grid's usual 600 s step at every size
METHODS = (
    _sph("SPH implicit, 7.5 km", "C2"),
    # twice the spacing: the wall spring at the same beta_bc_star (it goes as Delta^3: the scene's
    # file says why it is given in N/m)
    _sph("SPH implicit, 15 km", "C6", ice__spacing=15000.0, sph__beta_bc=6.3e7),
    _sph("SPH implicit, 5 km", "C7", ice__spacing=5000.0, sph__beta_bc=2.34e6),
    # at 3.75 km the 900 s step's Newton iteration did not converge in the first hour (step 4, 0.055
    # m/s after 100 corrections): half the step, as the spacing (at 450 s it failed at step 6 until
    # a failed step was retried at half its length, sph.implicit_direct); the budget's guess of its
    # wall time (51 h, from the explicit step's cost) is far above what it takes, so the cap is raised
    _sph("SPH implicit, 3.75 km", "C0", sph__dt=450.0, ice__spacing=3750.0, sph__beta_bc=9.88e5, run__max_hours=100.0),
    ("grid mEVP, 15 km", "C4", "grid", {"grid__dx": 15000.0, "grid__dt_max": 480.0}),
    _picard("grid Picard, 15 km", "C3", grid__dx=15000.0),
    ("grid mEVP, 7.5 km", "C9", "grid", {}),
    _picard("grid Picard, 7.5 km", "C5"),
    # the grid's cells as fine as the finer SPH's particles (Picard only: the mEVP at 7.5 km took 43
    # min); the budget guesses 26 and 46 h, they take minutes
    _picard("grid Picard, 5 km", "#c49c94", grid__dx=5000.0, run__max_hours=48.0),
    _picard("grid Picard, 3.75 km", "#e0b0a8", grid__dx=3750.0, run__max_hours=48.0),
)
#: the DEM: five packings (the scene's seed 1997 and four more) at floe friction 0.3 (the default)
#: and 0.9, free-slip walls (coast friction 0) and quadratic drag (docs/dem.md), at 5.3 m/s;
#: its label carries the seed so each is its own row of the table
DEM_SEEDS = (1997, 1, 2, 3, 4)
DEM_MU = (0.3, 0.9)
DEM_COLOURS = {0.3: "C1", 0.9: "C8"}
#: the methods whose fields are drawn (the DEM's first packing at each friction)
MAPS = (
    "SPH implicit, 7.5 km",
    "SPH implicit, 15 km",
    "SPH implicit, 5 km",
    "grid Picard, 15 km",
    "grid Picard, 7.5 km",
    "DEM, mu = 0.3, seed 1997",
    "DEM, mu = 0.9, seed 1997",
)
#: (label, overrides): Marquis et al.'s three cases
FORCINGS = (
    ("5.3 m/s, h = 1 m", {}),
    ("7.5 m/s, h = 1 m", {"wind__speed": 7.5}),
    ("7.5 m/s, h = 2 m", {"wind__speed": 7.5, "physics__h_ice": 2.0}),
)
#: quick mode: six hours at twice the spacing (and cells of 15 km), the first forcing only
QUICK = {
    "time__t_end": 21600.0,
    "time__output_interval": 3600.0,
    "ice__spacing": 15000.0,
    "grid__dx": 15000.0,
    "grid__dt_max": 480.0,
}
QUICK_METHODS = ("SPH implicit, 7.5 km", "grid mEVP, 15 km", "grid Picard, 15 km")
#: the shear strength's sweep at 7.5 m/s, h = 1 m (Marquis et al.'s flowing case): the largest e at
#: which each method arches, against Dumont et al. (2009)'s stable bridges for e <= 1.8; the
#: methods of the sweep: the SPH at 7.5 and 15 km and the grid at 15 km
E_SWEEP = (1.8, 1.6, 1.4)
E_METHODS = ("SPH implicit, 7.5 km", "SPH implicit, 15 km", "grid mEVP, 15 km", "grid Picard, 15 km")
E_FORCING = 1


def _methods(quick: bool):
    return [m for m in METHODS if m[0] in QUICK_METHODS] if quick else list(METHODS)


def _forcings(quick: bool):
    return FORCINGS[:1] if quick else FORCINGS


#: the finer SPH and grid only at 5.3 m/s, for the particle and cell size's effect on Marquis et
#: al.'s arch (the 7.5 km mEVP takes hours: 16864 cells, 500 iterations of 2 min steps)
FIRST_FORCING_ONLY = (
    "SPH implicit, 5 km",
    "SPH implicit, 3.75 km",
    "grid mEVP, 7.5 km",
    "grid Picard, 7.5 km",
    "grid Picard, 5 km",
    "grid Picard, 3.75 km",
)


#: the implicit SPH's step at 7.5 m/s: at 900 s Newton does not converge within 100 corrections in
#: the first hour (step 4 or 5, with either linear solver), at 600 s it does (docs/strait.md)
SPH_DT_STRONG = 600.0
#: ... and at 7.5 km with 1 m ice at 7.5 m/s (the e sweep's forcing) 300 s: at 600 s its Newton
#: iteration stopped at step 111 (0.76 d, a residual of 4.6e-4 m/s after 100 corrections)
SPH_DT_STRONG_FINE = 300.0


def _sets(method: str, sets: dict, forcing: dict) -> dict:
    items = {**sets, **forcing}
    if method == "sph" and forcing.get("wind__speed", 5.3) > 5.3:
        thin = forcing.get("physics__h_ice", 1.0) == 1.0
        fine = "ice__spacing" not in sets  # the scene's own 7.5 km
        items["sph__dt"] = SPH_DT_STRONG_FINE if thin and fine else SPH_DT_STRONG
    return items


def table(quick: bool):
    """``(method label, colour, forcing label, case)`` for every run of the figure."""
    out = []
    for label, colour, method, sets in _methods(quick):
        for flabel, forcing in _forcings(quick)[: 1 if label in FIRST_FORCING_ONLY else None]:
            items = _sets(method, sets, forcing)
            if quick:
                items.update({k: v for k, v in QUICK.items() if k not in sets or k == "grid__dx"})
                if method == "sph":
                    items = {k: v for k, v in items.items() if not k.startswith("grid__")}
            out.append((label, colour, flabel, case(SCENE, method, **items)))
    if not quick:
        flabel = FORCINGS[0][0]
        for mu in DEM_MU:
            for seed in DEM_SEEDS:
                sets = {"dem__mu": mu} if mu != 0.3 else {}
                sets |= {} if seed == 1997 else {"ice__seed": seed}
                out.append((_dem_label(mu, seed), DEM_COLOURS[mu], flabel, case(SCENE, "dem", **sets)))
        flabel, forcing = FORCINGS[E_FORCING]
        for label, colour, method, sets in (m for m in METHODS if m[0] in E_METHODS):
            for e in E_SWEEP:
                items = _sets(method, sets, forcing) | {"rheology__e": e}
                out.append((label, colour, _e_label(flabel, e), case(SCENE, method, **items)))
    return out


def _dem_label(mu: float, seed: int) -> str:
    return f"DEM, mu = {mu:g}, seed {seed}"


def _e_label(flabel: str, e: float) -> str:
    return f"{flabel}, e = {e:g}"


def cases(quick: bool):
    return [c for *_, c in table(quick)]


def draw(runs, out_dir, quick: bool) -> Section:
    rows = [(lab, col, flab, c) for lab, col, flab, c in table(quick)]
    have = [r for r in rows if r[3] in runs]
    missing = [f"{lab} at {flab}" for lab, _, flab, c in rows if c not in runs]
    first = _forcings(quick)[0][0]
    shown = [r for r in have if r[2] == first and r[0] in MAPS]
    scene = runs[have[0][3]].result.scene
    gate = next(g for g in scene.gates if g.name == GATE)
    bounds = (-170e3, 170e3, -100e3, 345e3)
    ncol = max(len(shown), len(_forcings(quick)) + (0 if quick else 4))
    fig = plt.figure(figsize=(3.4 * ncol + 1.5, 15), layout="constrained")
    gs = fig.add_gridspec(3, ncol, height_ratios=(1.25, 1.25, 1.0))
    maps, when = [], []
    for _lab, _, _, c in shown:
        run = runs[c]
        r, g = run.result, _gate(run.summary)
        t_form = g.get("t_arch_s") if g.get("arch_regime") == "arch" else g.get("t_peak_s")
        k = nearest_output(r, t_form if t_form is not None else r.t[-1])
        when.append((k, "formation" if g.get("arch_regime") == "arch" else "first-day peak"))
        maps.append([_map(r, bounds, k), _map(r, bounds, -1)])
    top = colour_top([m[2] for pair in maps for m in pair]) if maps else 1.0
    letters = iter("abcdefghijklmnopqrstuvwxyz")
    mesh = None
    for n, ((lab, _, _, c), pair, (k, what)) in enumerate(zip(shown, maps, when)):
        run = runs[c]
        r, g = run.result, _gate(run.summary)
        for row, (field, kk) in enumerate(zip(pair, (k, -1))):
            ax = fig.add_subplot(gs[row, n])
            pos = g.get("arch_at_formation" if row == 0 else "arch_at_end") or {}
            where = pos.get("distance_m") if g.get("arch_regime") == "arch" else None
            stamp = f"{float(r.t[kk]) / 86400:.2f} d"
            title = f"({next(letters)}) {lab}\n{what if row == 0 else 'end'}, {stamp}"
            mesh = arch_panel(ax, r, kk, field, top, gate, where, bounds, ylabel=n == 0, title=title)
            ax.title.set_fontsize(9)
    if mesh is not None:
        fig.colorbar(mesh, ax=fig.axes[:], shrink=0.5, label="speed (m/s)", location="right")
    forcings = _forcings(quick)
    flux_axes = []
    for n, (flab, _) in enumerate(forcings):
        ax = fig.add_subplot(gs[2, n])
        flux_axes.append(ax)
        drawn = False
        labelled = set()
        for lab, col, fl, c in have:
            if fl != flab:
                continue
            run = runs[c]
            s = gates.series(run.result)[GATE]
            peak = _gate(run.summary).get("arch_peak_kg_s")
            dem = lab.startswith("DEM")
            key = lab.rsplit(", seed", 1)[0] + f" ({len(DEM_SEEDS)} packings)" if dem else lab
            ax.semilogy(s["t"] / 86400, np.maximum(np.abs(s["mass_flux"]), 1.0), color=col, lw=0.7 if dem else 1.1,
                        label=None if key in labelled else key)  # fmt: skip
            labelled.add(key)
            if peak:
                ax.axhline(0.01 * peak, color=col, ls=":", lw=0.7)
            drawn = True
        ax.set(
            xlabel="time (days)",
            ylabel="|mass flux through the mouth| (kg/s)" if n == 0 else None,
            ylim=(1.0, 3e7),
            title=f"({next(letters)}) gate flux, {flab}" + ("" if drawn else ": no run cached"),
        )
        ax.title.set_fontsize(9)
        if drawn and n == 0:
            ax.legend(fontsize=7, loc="lower left")
    if not quick:
        k = len(forcings)
        _draw_sizes(fig.add_subplot(gs[2, k : k + 2]), runs, rows, next(letters))
        _draw_e_sweep(fig.add_subplot(gs[2, k + 2 :]), runs, rows, next(letters))
    path = save(fig, out_dir, NAME)
    numbers = []
    for lab, _, flab, c in have:
        run = runs[c]
        g, summary = _gate(run.summary), run.summary
        numbers.append(
            (
                f"{lab}, {flab}: first-day peak {g.get('arch_peak_kg_s') or 0:.3g} kg/s, "
                f"{g.get('mass_through_kg') or 0:.3g} kg through in {float(run.result.t[-1]) / 86400:.3g} d "
                f"(run {summary.get('status')}, {summary.get('wall_time_s') or 0:.0f} s)",
                verdict_text(g),
                _paper(flab),
            )
        )
    what = (
        "Marquis et al.'s idealised Nares Strait from SIMP's source (scenes/data/nares_marquis.toml: "
        "elliptical law at e = 2, free-slip walls, quadratic drag, no Coriolis, compact ice at rest). "
        f"Top rows: speed at {first} at the arch's formation (or the flux's first-day peak where none "
        "forms) and at the end (SPH kernel-averaged with h = Delta, the grid on its cells; blank where "
        "the ice covers less than half the sea), coasts (black), the 1/2 ice edge (red), the gate "
        "(magenta) and the arch's mean position (white dashes). Bottom row: |mass flux| through the "
        "gate on a log axis per forcing, with each run's arch threshold (dotted, 1 % of its first-day "
        "peak): an arch is a whole day below it. Beside them: where the arch sits at the end against "
        "the particle spacing or cell size at 5.3 m/s, each point labelled with the day it last formed; "
        "and arch or flow at 7.5 m/s with 1 m ice by the ellipse's aspect ratio e."
    )
    if missing:
        what += " Not cached, so not drawn: " + "; ".join(missing) + "."
    return Section(NAME, "Marquis et al.'s Nares Strait: arch or flow, method by method", [path], what, numbers)


def _gate(summary: dict) -> dict:
    """The mouth's entry of a run's summary (empty when it has none)."""
    return (summary.get("gates") or {}).get(GATE) or {}


def _spacing_km(label: str) -> float:
    """The particle spacing or cell size of a method's label ("SPH implicit, 7.5 km": 7.5)."""
    return float(label.rsplit(", ", 1)[1].split()[0])


#: where each family's day labels sit beside its points (points): the SPH's arch lies just
#: downstream of the grid's at every size, and the grid's two solvers put it in the same place
_LABEL_OFFSET = {"SPH implicit": (4, -9), "grid Picard": (4, 3), "grid mEVP": (-26, 3)}


def _draw_sizes(ax, runs, rows, letter: str) -> None:
    """Where the arch sits at the end (km upstream of the gate) against the particle spacing or
    cell size, at 5.3 m/s, each point labelled with the day it formed (the last formation)."""
    flabel = FORCINGS[0][0]
    families = {}
    for lab, col, fl, c in rows:
        if fl != flabel or lab.startswith("DEM") or c not in runs:
            continue
        families.setdefault(lab.rsplit(", ", 1)[0], []).append((_spacing_km(lab), col, c))
    for family, points in families.items():
        xs, ys = [], []
        col = next((col for size, col, _ in points if size == 7.5), points[0][1])  # the family's colour
        for size, _, c in sorted(points):
            g = _gate(runs.summary(c))
            where = (g.get("arch_at_end") or {}).get("distance_m") if g.get("arch_regime") == "arch" else None
            if where is None:
                ax.annotate(g.get("arch_regime") or "?", (size, 0.0), fontsize=6, ha="center")
                continue
            xs.append(size)
            ys.append(where / 1e3)
            formed = g.get("t_rearch_s") or g.get("t_arch_s")
            ax.annotate(f"{formed / 86400:.1f} d", (size, where / 1e3), textcoords="offset points",
                        xytext=_LABEL_OFFSET.get(family, (4, 3)), fontsize=6, color=col)  # fmt: skip
        marker = "o" if family.startswith("SPH") else "s"
        ax.plot(xs, ys, marker=marker, ms=4, lw=1.0, color=col, label=family)
    ax.set(xlabel="particle spacing or cell size (km)", ylabel="arch at the end, upstream of the gate (km)",
           xlim=(0.0, 16.5), ylim=(0.0, None))  # fmt: skip
    ax.set_title(f"({letter}) the arch's place by resolution, {flabel}\n(labels: the day it last formed)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")


def _draw_e_sweep(ax, runs, rows, letter: str) -> None:
    """Arch or flow at 7.5 m/s, h = 1 m, by method and e (2 from the forcing's own runs)."""
    flabel = FORCINGS[E_FORCING][0]
    es = (2.0, *E_SWEEP)
    methods = [m[0] for m in METHODS if m[0] in E_METHODS]
    colours = {"arch": "#d6604d", "flow": "#4c9be8", "undecided": "#bbbbbb", None: "#ffffff"}
    for i, lab in enumerate(methods):
        for j, e in enumerate(es):
            want = flabel if e == 2.0 else _e_label(flabel, e)
            c = next((c for la, _, fl, c in rows if la == lab and fl == want), None)
            g = _gate(runs.summary(c)) if c is not None and c in runs else None
            regime = g.get("arch_regime") if g is not None else None
            ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, color=colours.get(regime, "#ffffff"), ec="k"))
            text = "not cached" if g is None else regime
            if regime == "arch" and g.get("t_arch_s") is not None:
                text += f"\nfrom {g['t_arch_s'] / 86400:.1f} d"
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(es)), [f"{e:g}" for e in es])
    ax.set_yticks(range(len(methods)), methods, fontsize=7)
    ax.set(xlim=(-0.5, len(es) - 0.5), ylim=(-0.5, len(methods) - 0.5), xlabel="ellipse's aspect ratio e")
    ax.set_title(f"({letter}) arch or flow at {flabel} by e (red: arch, blue: flow)", fontsize=9)
    ax.grid(False)


def _paper(flab: str) -> str:
    if "e = " in flab:
        return "Dumont et al. (2009): stable bridges for e <= 1.8"
    if flab.startswith("5.3"):
        return "Marquis et al. (2024): the SPH arches upstream of the strait"
    if "2 m" in flab:
        return "Marquis et al. (2024): thicker ice arches at 7.5 m/s"
    return "Marquis et al. (2024): no stable arch at 7.5 m/s with h = 1 m"
