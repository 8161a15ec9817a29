"""The jammed corner's speed against accuracy: the study behind the ``corner_speed_vs_accuracy``
figure and the bench's implicit speed-up, apart from both so that neither imports the other.

The jammed state after four days: the probe's mean v over its last day (day 3-4) and the mean
speed in the box "jammed" (100 < x < 135 km, 150 < y < 298 km) at the end. The reference for each
eta_max is the explicit scheme at fixed steps below Eq. 34 (dt < Delta^2 rho / eta_max), halved
at least twice, extrapolated to dt = 0 (``converged``); a run's error is the larger relative
error of the two metrics against it, and the speed-up the wall time of the cheapest explicit run
within ``TOLERANCE`` over that of the cheapest implicit run within it. ``runs`` below is anything
with ``summary(case) -> dict`` and ``case in runs`` (the figures' ``Runs``, a cache table).
"""

from __future__ import annotations

from . import metrics
from .cases import CORNER, case

FOUR_DAYS = 4 * 86400.0
TOLERANCE = 0.15  # the accuracy asked of the jammed state: within 15 % of the reference
#: per eta_max: the explicit fixed steps (s, below Eq. 34: 3.65 s at 1e10 and 0.365 s at 1e11 for
#: the corner's Delta = 7.1 km and rho_0 = 723 kg m^-3), the explicit Courant numbers, the
#: implicit Courant numbers
FULL = {
    1e10: {"dt": (3.6, 1.8, 0.9, 0.45), "C": (0.1, 0.025), "implicit": (0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 4.0)},
    1e11: {"dt": (0.36, 0.18, 0.09), "C": (0.1, 0.025), "implicit": (0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 4.0)},
}
# --quick: the coarse corner (Delta = 14.2 km, Eq. 34 at 14.6 s for 1e10) over one day
QUICK = {1e10: {"dt": (12.0, 6.0, 3.0), "C": (0.1,), "implicit": (0.5, 1.0, 2.0)}}


#: The bench's jam (``broken-ice bench``, :func:`comparisons.bench.sph.bench_jam_speedup`): the
#: coarse corner of the quick plan at eta_max = 1e11 over two days, short enough to compute with
#: its own reference in minutes. Eq. 34 is at 1.46 s there, so the explicit steps start just below it.
BENCH = "bench"
BENCH_PLAN = {1e11: {"dt": (1.44, 0.72, 0.36), "C": (0.1,), "implicit": (0.5, 1.0, 2.0, 4.0)}}
BENCH_DAYS = 2.0


def plan(quick) -> dict:
    """The plan of a mode: False (the figure, four days), True (its quick version), :data:`BENCH`."""
    return BENCH_PLAN if quick == BENCH else QUICK if quick else FULL


def _days(quick) -> dict:
    if quick == BENCH:
        return {"time__t_end": BENCH_DAYS * 86400.0}
    return {} if quick else {"time__t_end": FOUR_DAYS}


def explicit_dt_case(quick, eta, dt):
    return case(CORNER, quick=quick, sph__eta_max=eta, sph__dt=dt, **_days(quick))


def explicit_C_case(quick, eta, C):
    return case(CORNER, quick=quick, sph__eta_max=eta, sph__C=C, **_days(quick))


def implicit_case(quick, eta, C):
    return case(CORNER, quick=quick, sph__eta_max=eta, sph__C=C, sph__stress="implicit", **_days(quick))


def cases(quick):
    out = []
    for eta, p in plan(quick).items():
        out += [explicit_dt_case(quick, eta, dt) for dt in p["dt"]]
        out += [explicit_C_case(quick, eta, C) for C in p["C"]]
        out += [implicit_case(quick, eta, C) for C in p["implicit"]]
    return out


def converged(values) -> tuple[float, float, float | None]:
    """The dt -> 0 limit of a sequence at steps halved each time: ``(limit, uncertainty, ratio)``.

    Richardson extrapolation from the last three values with the observed ratio of successive
    differences ``r = (f2 - f3) / (f1 - f2)`` (the error then falls as dt^p with 2^-p = r): the
    limit ``f3 - (f2 - f3) r / (1 - r)``, and as its uncertainty the distance from the finest
    value. Where the sequence does not converge geometrically (r outside (0, 0.9)) the finest value
    is the limit and the last change the uncertainty.
    """
    f = [float(v) for v in values]
    if len(f) < 3:
        return f[-1], abs(f[-1] - f[-2]) if len(f) > 1 else float("nan"), None
    f1, f2, f3 = f[-3:]
    if f1 == f2:
        return f3, abs(f3 - f2), None
    r = (f2 - f3) / (f1 - f2)
    if not geometric(r):
        return f3, abs(f3 - f2), r
    limit = f3 - (f2 - f3) * r / (1.0 - r)
    return limit, abs(limit - f3), r


def geometric(ratio) -> bool:
    """Whether a sequence's ratio of successive differences (``converged``) is one it extrapolates."""
    return ratio is not None and 0.0 < ratio < 0.9


def extrapolated(ref) -> bool:
    """Whether a :func:`reference` is extrapolated (either metric's sequence geometric), rather
    than the finest run itself."""
    return geometric(ref["probe_ratio"]) or geometric(ref["box_ratio"])


def _state(summary) -> tuple[float, float]:
    js = metrics.jammed_state(summary)
    return js["probe_v_last_day"], js["box_speed"]


def reference(runs, quick, eta) -> dict:
    """The converged reference of one eta_max (see ``converged``) and the explicit sequence."""
    seq = [runs.summary(explicit_dt_case(quick, eta, dt)) for dt in plan(quick)[eta]["dt"]]
    ok = all(s.get("status") == "ok" for s in seq)
    probe = [_state(s)[0] for s in seq]
    box = [_state(s)[1] for s in seq]
    pl, pu, pr = converged(probe)
    bl, bu, br = converged(box)
    return {
        "ok": ok,
        "probe": pl,
        "probe_unc": pu,
        "probe_ratio": pr,
        "box": bl,
        "box_unc": bu,
        "box_ratio": br,
        "probe_seq": probe,
        "box_seq": box,
    }


def missing_reference(runs, quick, eta) -> list[float]:
    """The steps (s) of the explicit reference sequence of ``eta`` whose runs ``runs`` lacks."""
    return [dt for dt in plan(quick)[eta]["dt"] if explicit_dt_case(quick, eta, dt) not in runs]


def error(summary, ref) -> float:
    """The larger relative error of the probe's last-day v and of the jammed box's speed."""
    if summary.get("status") != "ok":
        return float("nan")
    probe, box = _state(summary)
    return max(abs(probe - ref["probe"]) / abs(ref["probe"]), abs(box - ref["box"]) / abs(ref["box"]))


def cheapest_within(runs, cs, ref, tol=TOLERANCE):
    """The run of ``cs`` with the least wall time whose error is below ``tol``: (case, wall) or (None, nan)."""
    best = (None, float("nan"))
    for c in cs:
        s = runs.summary(c)
        e = error(s, ref)
        wall = float(s.get("wall_time_s") or float("nan"))
        if e == e and e < tol and not (best[1] <= wall):
            best = (c, wall)
    return best


def halving_change(runs, quick, eta, C: float = 0.1) -> dict | None:
    """The relative change of the probe and box metrics of the implicit run at ``C`` when its step
    is halved (C / 2), or None when either run is missing or the plan lacks them."""
    a, b = implicit_case(quick, eta, C), implicit_case(quick, eta, C / 2)
    if C / 2 not in plan(quick)[eta]["implicit"] or a not in runs or b not in runs:
        return None
    (pa, ba), (pb, bb) = _state(runs.summary(a)), _state(runs.summary(b))
    return {"C": C, "probe": abs(pb - pa) / abs(pa), "box": abs(bb - ba) / abs(ba)}


def speedups(runs, quick) -> dict:
    """Per eta_max: the wall time of the cheapest explicit run within 15 % of the reference over
    that of the cheapest implicit run within 15 % (``sph_implicit_corner_speedup``)."""
    out = {}
    for eta, p in plan(quick).items():
        if missing_reference(runs, quick, eta):
            continue
        ref = reference(runs, quick, eta)
        exp = [explicit_dt_case(quick, eta, dt) for dt in p["dt"]] + [explicit_C_case(quick, eta, C) for C in p["C"]]
        imp = [implicit_case(quick, eta, C) for C in p["implicit"]]
        exp, imp = [c for c in exp if c in runs], [c for c in imp if c in runs]
        ce, we = cheapest_within(runs, exp, ref)
        ci, wi = cheapest_within(runs, imp, ref)
        out[eta] = {
            "explicit": ce,
            "explicit_wall_s": we,
            "implicit": ci,
            "implicit_wall_s": wi,
            "speedup": we / wi if ce is not None and ci is not None else None,
        }
    return out
