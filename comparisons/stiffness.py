"""The DEM's contact-stiffness study: the plan of runs behind the ``dem_stiffness_convergence``
figure, and the numbers read from them, apart from the figure so that docs and the bench can
read them too.

K1 at ``FACTORS`` times the paper's 2.5e5 N/m (``dem.K1``; the tangential stiffness
``KT0 = K1 / 3`` and the unloading spring ``K2 = K1 / e^2`` follow it, and the automatic step the
contact period, ``dt ~ K1^(-1/2)``), each on ``SEEDS`` packings (``ice.seed``):

- the straight coast to the DEM's own end time (12 days, ``time.t_end_dem``), scored by the
  interior along-coast speed over the last quarter of the run (``v_mean_late``) against Eq. 41;
- the corner coast over 9.5 days, scored by the ice edge (the area inside the 1/2-coverage
  contour, the reach of the tongue north of the convex corner, and the symmetric mean distance
  to the SPH edge at the end) and the probe series against SPH's (shipped, C = 0.1);
- pymunk on the same floes as the rigid limit, on the shipped seed (``PYMUNK_SEEDS``): the corner
  (175 s a run on a quiet machine, 530 s on the loaded one of the study; the study's budget of
  about 40 minutes of one core did not hold three) and the straight coast (its five periodic
  copies cost about a minute a day) over ``PYMUNK_STRAIGHT_DAYS``.

``runs`` below is anything with ``summary(case)``, ``case in runs`` and ``runs[case].result``
(the figures' ``Runs``).
"""

from __future__ import annotations

import math

import numpy as np

from dem.numerics import PAPER_K1

from . import edges, metrics, probes
from .cases import CORNER, STRAIGHT, case

FACTORS = (1.0, 3.0, 10.0, 30.0, 100.0)
SEEDS = (1997, 1, 2)
PYMUNK_SEEDS = (1997,)
#: (scene, factor, seed) left out: the corner at 100x on seed 2 (500 s on the loaded machine of
#: the study, past its budget); the 30-100x step of the corner has two seeds
LEFT_OUT = {(CORNER, 100.0, 2)}
#: the convergence asked of the DEM: less than this change per factor of 3 in K1
TOLERANCE = 0.02
#: the straight coast's pymunk run (its 5 copies take about a minute a day): five days, outputs
#: every 2 h, scored over its last quarter like the DEM
PYMUNK_STRAIGHT_DAYS = 5.0
#: the convex corner's y (m): the tongue's reach is the edge's largest y past it
CONVEX_CORNER_Y = 298200.0
# --quick: two stiffnesses of the shipped seed on the coarse, short scenes (a smoke test)
QUICK_FACTORS = (1.0, 10.0)
QUICK_SEEDS = (1997,)


def factors(quick: bool) -> tuple[float, ...]:
    return QUICK_FACTORS if quick else FACTORS


def seeds(quick: bool) -> tuple[int, ...]:
    return QUICK_SEEDS if quick else SEEDS


def _seed(seed: int) -> dict:
    return {} if seed == 1997 else {"ice__seed": seed}  # the shipped seed shares the shipped runs' names


def straight_case(quick: bool, factor: float, seed: int = 1997):
    return case(STRAIGHT, "dem", quick=quick, dem__K1=factor * PAPER_K1, **_seed(seed))


def corner_case(quick: bool, factor: float, seed: int = 1997):
    return case(CORNER, "dem", quick=quick, dem__K1=factor * PAPER_K1, **_seed(seed))


#: the straight coast at 100x on a coast sampled four times finer (dips of 2 m between its
#: particles instead of 32 m): do the floes roll on the particle coast? (docs/dem.md)
FINE_COAST_SPACING = 125.0


def fine_coast_case(quick: bool):
    fine = {"dem__coast_particle_spacing": FINE_COAST_SPACING}
    return case(STRAIGHT, "dem", quick=quick, dem__K1=100.0 * PAPER_K1, **fine)


def auto_case(quick: bool, scene: str):
    """The shipped DEM run (``dem.K1 = "auto"``, the default; seed 1997): the rule's own point."""
    return case(scene, "dem", quick=quick)


def pymunk_straight_case(quick: bool):
    days = {} if quick else {"time__t_end": PYMUNK_STRAIGHT_DAYS * 86400.0, "time__output_interval": 7200.0}
    return case(STRAIGHT, "pymunk", quick=quick, **days)


def pymunk_corner_case(quick: bool, seed: int = 1997):
    return case(CORNER, "pymunk", quick=quick, **_seed(seed))


def sph_corner_case(quick: bool):
    """The shipped SPH corner (C = 0.1), the figures' (``corner_common.sph``)."""
    return case(CORNER, "sph", quick=quick, sph__C=0.1)


def cases(quick: bool):
    """Every run of the study, cheapest first."""
    out = [sph_corner_case(quick)]
    out += [straight_case(quick, f, s) for s in seeds(quick) for f in factors(quick)]
    out += [corner_case(quick, f, s) for s in seeds(quick) for f in factors(quick)
            if (CORNER, f, s) not in LEFT_OUT]  # fmt: skip
    out += [pymunk_corner_case(quick, s) for s in PYMUNK_SEEDS]
    out.append(pymunk_straight_case(quick))
    out += [auto_case(quick, STRAIGHT), auto_case(quick, CORNER)]
    return out if quick else out + [fine_coast_case(quick)]


# -- the numbers -----------------------------------------------------------------------------------


def probe_difference(ra, rb) -> float:
    """Mean over the common outputs of the velocity difference |v_a - v_b| at the first probe, m/s."""
    sa, sb = probes.series(ra), probes.series(rb)
    name = next(iter(sa))
    n = min(len(ra.t), len(rb.t))
    d = np.hypot(sa[name]["u"][:n] - sb[name]["u"][:n], sa[name]["v"][:n] - sb[name]["v"][:n])
    return float(np.nanmean(d)) if np.isfinite(d).any() else float("nan")


def _get(summary: dict, key: str) -> float:
    v = summary.get(key)
    return float("nan") if v is None else float(v)


#: the straight coast's long mean starts here, s: the pack has compacted after about a day
COMPACTED_S = 2 * 86400.0


def long_mean_speed(result, start: float = COMPACTED_S) -> float:
    """Mean over the outputs from ``start`` to the end of the interior along-coast speed (the
    summary's ``v_mean`` at each output), m/s: a longer average of a stick-slip pack than the
    last quarter."""
    ks = np.flatnonzero(result.t >= start - 1e-9)
    if not len(ks):
        return float("nan")
    v = [np.mean(metrics.along_speed(result, k)[metrics.straight_coast_frame(result, k)[2]]) for k in ks]
    return float(np.mean(v))


def straight_row(runs, c) -> dict:
    s = runs.summary(c)
    v, va = _get(s, "v_mean_late"), _get(s, "v_analytic")
    v_long = long_mean_speed(runs[c].result) if s.get("status") == "ok" else float("nan")
    return {
        "ok": s.get("status") == "ok",
        "v": v,
        "v_std": _get(s, "v_late_std"),
        "v_vs_eq41": v / va - 1.0 if va == va and va else float("nan"),
        "v_long_vs_eq41": v_long / va - 1.0 if va == va and va else float("nan"),
        "max_overlap": _get(s, "max_overlap_ratio"),
        "mean_overlap": _get(s, "mean_overlap_ratio_now"),
        "wall": _get(s, "wall_time_s"),
        "dt": _get(s, "dt_s"),
        "steady": s.get("steady"),
    }


def corner_row(runs, c, sph_result) -> dict:
    s = runs.summary(c)
    run = runs[c]
    return {
        "ok": s.get("status") == "ok",
        "edge_area": _get(s, "edge_area_m2"),
        "tongue": _get(s, "edge_max_y_m") - CONVEX_CORNER_Y,
        "edge_to_sph": edges.edge_distance(run.result, sph_result),
        "probe_to_sph": probe_difference(run.result, sph_result),
        "max_overlap": _get(s, "max_overlap_ratio"),
        "mean_overlap": _get(s, "mean_overlap_ratio_now"),
        "wall": _get(s, "wall_time_s"),
        "dt": _get(s, "dt_s"),
    }


def table(runs, quick: bool) -> dict:
    """Per scene, per factor: the rows of every seed (:func:`straight_row`, :func:`corner_row`),
    and the rigid limit's row (pymunk)."""
    sph = runs[sph_corner_case(quick)].result
    out = {"straight": {}, "corner": {}}
    for f in factors(quick):
        out["straight"][f] = [straight_row(runs, straight_case(quick, f, s)) for s in seeds(quick)]
        out["corner"][f] = [
            corner_row(runs, corner_case(quick, f, s), sph) for s in seeds(quick) if (CORNER, f, s) not in LEFT_OUT
        ]
    out["pymunk_straight"] = [straight_row(runs, pymunk_straight_case(quick))]
    out["auto_straight"] = [straight_row(runs, auto_case(quick, STRAIGHT))]
    out["fine_coast"] = [] if quick else [straight_row(runs, fine_coast_case(quick))]
    out["auto_corner"] = [corner_row(runs, auto_case(quick, CORNER), sph)]
    out["auto_K1"] = {
        k: runs[auto_case(quick, s)].result.params["K1"] for k, s in (("straight", STRAIGHT), ("corner", CORNER))
    }
    out["pymunk_corner"] = [corner_row(runs, pymunk_corner_case(quick, s), sph) for s in PYMUNK_SEEDS]
    return out


def spread(rows, key: str) -> tuple[float, float]:
    """Mean and standard deviation over seeds (the runs that ended ``ok``) of ``key``."""
    vals = np.array([r[key] for r in rows if r["ok"] and r[key] == r[key]], dtype=float)
    if not len(vals):
        return float("nan"), float("nan")
    return float(vals.mean()), float(vals.std(ddof=1)) if len(vals) > 1 else 0.0


def changes(tab: dict, scene: str, key: str) -> list[dict]:
    """From each factor to the next: the relative change of the seeds' mean of ``key`` and its
    standard error (from the seeds' spread), both per factor of 3 (the plan's factors alternate
    between ratios of 3 and 10/3, so a change is scaled by ``log 3 / log ratio``)."""
    fs = sorted(tab[scene])
    out = []
    for a, b in zip(fs, fs[1:]):
        (ma, sa), (mb, sb) = spread(tab[scene][a], key), spread(tab[scene][b], key)
        n = max(1, min(sum(r["ok"] for r in tab[scene][a]), sum(r["ok"] for r in tab[scene][b])))
        scale = math.log(3.0) / math.log(b / a) / abs(ma) if ma else float("nan")
        out.append({"from": a, "to": b, "change": abs(mb - ma) * scale,
                    "sem": math.sqrt((sa * sa + sb * sb) / n) * scale})  # fmt: skip
    return out


#: the convergence scalars: the straight coast's speed (last quarter), the corner's edge area and tongue
KEYS = (("straight", "v"), ("corner", "edge_area"), ("corner", "tongue"))


def converged_factor(tab: dict, keys=KEYS, noise: bool = False, upto: float = math.inf):
    """The smallest factor from which every step up (to ``upto``) changes each of ``keys`` by less
    than ``TOLERANCE`` per factor of 3 (with ``noise``: or by less than twice its standard error, a
    change the seeds' spread cannot tell from none), or None."""
    fs = [f for f in sorted(tab["straight"]) if f <= upto]
    for f in fs[:-1]:
        steps = [c for scene, key in keys for c in changes(tab, scene, key)]
        steps = [c for c in steps if c["from"] >= f and c["to"] <= upto]
        if all(c["change"] < TOLERANCE or (noise and c["change"] < 2 * c["sem"]) for c in steps):
            return f
    return None
