"""Summary numbers of a run, computed from its output-time fields alone.

Every number here can be recomputed from ``snapshots.npz`` (and ``params.json``): nothing
reads solver internals except the few statistics a method reports over all its steps
(``diagnostics``, e.g. the largest density seen at any step, not only at output times).

Which metrics apply is decided by the scene's shape, not its name:

* straight coast: periodic in y with a coast of one straight segment. Profiles at the last
  output against Eqs. 39 and 41 (see :func:`straight_coast`);
* coast with corners: probe series, ice edge and corner statistics (:func:`corner_coast`);
* no coast: free drift against the analytic balance (:func:`free_drift`);
* explicit floes: the coefficient of restitution of the encounter (:func:`restitution`).

Every summary says whether the run ended steady (:func:`steadiness`).
"""

from __future__ import annotations

import math

import numpy as np

import analytic
import scenes

from . import edges as edge_mod
from . import gates as gate_mod
from . import probes as probe_mod
from .gates import free_drift_velocity  # the scene's free drift, beside the gates' free-drift flux
from .results import MOVING_SPEED, is_grid


def summarize(result) -> dict:
    """The summary JSON of a run (see the module docstring)."""
    scene: scenes.Scene = result.scene
    out = {
        "scene": scene.name,
        "method": result.method,
        "status": result.status,
        "reason": result.reason,
        "steps": result.steps,
        "t_end_s": result.t_end_s,
        "dt_s": (result.t_end_s / result.steps) if result.steps else None,
        "wall_time_s": result.wall_time_s,
        "n_particles": result.n,
        "n_outputs": int(len(result.t)),
    }
    diag = dict(result.diagnostics)
    out.update(diag)
    if not result.fields or len(result.t) == 0:
        return _clean(out)
    nan_inside = any(not np.all(np.isfinite(result.fields[k])) for k in ("x", "y", "u", "v"))
    out["finite"] = not nan_inside
    if nan_inside and result.status == "ok":
        # A method must never call a run with NaN inside "ok"; say so loudly if one does.
        out["status"] = "unstable"
        out["reason"] = (out["reason"] + "; " if out["reason"] else "") + "non-finite values in the outputs"
    out.update(energy(result))
    if scene.coast is not None:
        gaps = coast_gaps(result)
        out["min_coast_gap_m"] = float(np.nanmin(gaps)) if gaps.size else None
    if is_straight_coast(scene):
        out.update(straight_coast(result))
    elif scene.ice.floes:
        out.update(restitution(result))
    elif scene.coast is None:
        out.update(free_drift(result))
    else:
        out.update(corner_coast(result))
    if scene.probes:
        out["probes"] = probe_summary(result)
    if scene.boxes:
        out["boxes"] = box_summary(result)
    if scene.gates:
        out["gates"] = gate_mod.gate_summary(result)
    out["moving_fraction"] = moving_fraction(result)
    out.update(steadiness(result))
    return _clean(out)


def is_straight_coast(scene: scenes.Scene) -> bool:
    g = scene.coast.geometry if scene.coast is not None else None
    return bool(g is not None and scene.domain.periodic_y is not None and len(g.segments) == 1)


def coast_gaps(result) -> np.ndarray:
    """Signed distance of every particle centre from the coast at every output, m."""
    g = result.scene.coast.geometry
    x, y = result.fields["x"], result.fields["y"]
    gaps = g.signed_distance(x.ravel(), y.ravel()).reshape(x.shape)
    if is_grid(result):  # grid cells: only those holding ice
        gaps = np.where(result.fields["rho"] > 0, gaps, np.nan)
    return gaps


def energy(result) -> dict:
    """Kinetic energy of the ice over the outputs, against that of the whole field in free drift.

    Particle masses are ``rho * c * h_ice * area`` (area: the sea a particle stands for) with c
    the concentration the method represents: the scene's for SPH (``m = rho_0 h Delta^2``), the
    achieved packing for floes (``m = rho h pi r^2``). Floes drift freely as single floes (the
    balance per unit floe area does not depend on concentration), the SPH continuum with its
    pack density. A ratio ``ke_max_over_free_drift`` well below 1 says the motion stayed
    bounded by what the wind can drive.
    """
    scene = result.scene
    floes = "r" in result.fields
    mass = probe_mod.particle_masses(result)
    if is_grid(result):  # grid cells: each holds its own amount of ice
        mass = result.fields["mass"]
    ke = 0.5 * np.sum(mass * (result.fields["u"] ** 2 + result.fields["v"] ** 2), axis=1)
    finite = ke[np.isfinite(ke)]
    if not getattr(scene.wind, "uniform", True):  # a vortex (mehlmann_box) has no one free drift
        return {
            "ke_max_J": float(finite.max()) if finite.size else None,
            "ke_final_J": float(ke[-1]) if np.isfinite(ke[-1]) else None,
            "ke_max_over_free_drift": None,
        }
    u_fd, v_fd = free_drift_velocity(scene, 1.0 if floes else scene.ice.concentration)
    ke_fd = 0.5 * (mass[0].sum() if mass.ndim == 2 else mass.sum()) * (u_fd * u_fd + v_fd * v_fd)
    finite = ke[np.isfinite(ke)]
    return {
        "ke_max_J": float(finite.max()) if finite.size else None,
        "ke_final_J": float(ke[-1]) if np.isfinite(ke[-1]) else None,
        "ke_max_over_free_drift": float(finite.max() / ke_fd) if finite.size and ke_fd > 0 else None,
    }


# -- straight coast --------------------------------------------------------------------


def straight_coast_frame(result, k: int = -1):
    """Distance from the current free edge, x-column index and mask of interior particles.

    The coast is the single segment; x is measured across it, from the free edge (the
    outermost particle edge, ``min(x) - Delta/2``, or ``min(x - r)`` for floes) towards the
    coast. Columns are Delta-wide strips counted from the coast. Interior particles are more
    than h = Delta from both the free edge and the coast.
    """
    scene = result.scene
    seg = scene.coast.geometry.segments[0]
    nx, ny = -seg[4], -seg[5]  # unit vector towards the land
    delta = scene.ice.spacing
    x = result.fields["x"][k] * nx + result.fields["y"][k] * ny
    wall = seg[0] * nx + seg[1] * ny
    radius = result.fields["r"][k] if "r" in result.fields else np.full_like(x, delta / 2)
    edge = float(np.min(x - radius)) if not is_grid(result) else _grid_edge(result, x, k)
    dist_edge = x - edge
    dist_wall = wall - x
    column = np.floor(dist_wall / delta).astype(int)
    interior = (dist_edge > delta) & (dist_wall > delta)
    return dist_edge, column, interior, wall - edge


def _grid_edge(result, x: np.ndarray, k: int) -> float:
    """The free edge of a grid run across a straight coast: where the concentration, averaged
    along the coast, first reaches 1/2 going from the open sea towards the coast (linear between
    cell centres), m in the frame of ``straight_coast_frame``."""
    conc = result.fields["rho"][k] / result.params["rho_0"]
    dx = result.params["lattice"]["dx"]
    key = np.rint(x / dx * 2).astype(np.int64)  # cell centres across the coast
    cols = np.unique(key)
    xs = np.array([x[key == c].mean() for c in cols])
    cs = np.array([conc[key == c].mean() for c in cols])
    above = np.nonzero(cs >= 0.5)[0]
    if not above.size:
        return float("nan")
    i = above[0]
    if i == 0:
        return float(xs[0] - dx / 2)
    return float(xs[i - 1] + (0.5 - cs[i - 1]) / (cs[i] - cs[i - 1]) * (xs[i] - xs[i - 1]))


def along_speed(result, k: int = -1) -> np.ndarray:
    seg = result.scene.coast.geometry.segments[0]
    tx, ty = seg[5], -seg[4]  # along the coast, land on the right of the motion
    return result.fields["u"][k] * tx + result.fields["v"][k] * ty


def straight_coast(result) -> dict:
    """Profiles at the last output against Eqs. 39 and 41.

    ``v_mean``: mean along-coast speed of interior particles (``v_mean_late``: its mean over the
    outputs of the last quarter of the run, with ``v_late_std``); ``v_dispersion``: mean over
    x-columns of the standard deviation of that speed within the column, over
    ``v_analytic``; ``p_slope``: least-squares slope of pressure against x over interior
    particles; ``p_wall``: that fit at the coast; ``p_rel_error``: largest relative deviation
    of an interior column's mean pressure from Eq. 39 at the column's mean x.
    """
    scene = result.scene
    sol = analytic.solve(
        scene.physics,
        scene.wind,
        width=_initial_width(scene),
        concentration=scene.ice.concentration,
        coast_normal_deg=_coast_normal_deg(scene),
    )
    dist, column, interior, width_now = straight_coast_frame(result)
    v = along_speed(result)
    out = {
        "v_analytic": sol.v,
        "p_wall_analytic": sol.p_wall,
        "p_slope_analytic": sol.dpdx,
        "analytic_applicable": sol.applicable,
    }
    if not np.any(interior):
        return out
    v_mean = float(np.mean(v[interior]))
    # Discrete floes stick and slip: a mean over the last quarter of the run steadies the number.
    late = np.nonzero(result.t >= 0.75 * result.t[-1])[0]
    v_late = [float(np.mean(along_speed(result, k)[straight_coast_frame(result, k)[2]])) for k in late]
    stds = [np.std(v[column == c]) for c in np.unique(column) if np.sum(column == c) > 1]
    out.update(
        {
            "v_mean": v_mean,
            "v_rel_error": abs(v_mean - sol.v) / abs(sol.v) if sol.v else None,
            "v_dispersion": float(np.mean(stds)) / abs(sol.v) if stds and sol.v else None,
            "v_mean_late": float(np.mean(v_late)),
            "v_rel_error_late": abs(float(np.mean(v_late)) - sol.v) / abs(sol.v) if sol.v else None,
            "v_late_std": float(np.std(v_late)),
            "u_mean": float(np.mean(_cross_speed(result)[interior])),
            "width_m": float(width_now),
        }
    )
    if "p" in result.fields:
        p = result.fields["p"][-1]
        slope, intercept = np.polyfit(dist[interior], p[interior], 1)
        col_err = []
        for c in np.unique(column[interior]):
            sel = interior & (column == c)
            expect = sol.dpdx * dist[sel].mean()
            if expect > 0:
                col_err.append(abs(p[sel].mean() - expect) / expect)
        out.update(
            {
                "p_slope": float(slope),
                "p_slope_rel_error": abs(slope - sol.dpdx) / abs(sol.dpdx) if sol.dpdx else None,
                "p_wall": float(intercept + slope * width_now),
                "p_rel_error": float(max(col_err)) if col_err else None,
                "p_odd_even": odd_even_amplitude(p, column, interior),
            }
        )
    if "rho" in result.fields and "rho_max" in result.params:
        out.setdefault("rho_max_ratio", float(np.nanmax(result.fields["rho"])) / result.params["rho_max"])
    return out


def odd_even_amplitude(p: np.ndarray, column: np.ndarray, interior: np.ndarray) -> float | None:
    """Amplitude of an alternating (odd-even) pattern in interior column-mean pressures, Pa.

    The column means are detrended with a straight line, then projected on (-1)^column;
    zero for a smooth profile.
    """
    cols = np.unique(column[interior])
    if len(cols) < 4:
        return None
    means = np.array([p[interior & (column == c)].mean() for c in cols])
    resid = means - np.polyval(np.polyfit(cols, means, 1), cols)
    sign = (-1.0) ** cols
    return float(abs(np.dot(resid, sign)) / len(cols))


def _cross_speed(result) -> np.ndarray:
    seg = result.scene.coast.geometry.segments[0]
    return -(result.fields["u"][-1] * seg[4] + result.fields["v"][-1] * seg[5])


def _initial_width(scene: scenes.Scene) -> float:
    seg = scene.coast.geometry.segments[0]
    nx, ny = -seg[4], -seg[5]
    sites = scene.particle_sites()
    x = sites[:, 0] * nx + sites[:, 1] * ny
    wall = seg[0] * nx + seg[1] * ny
    if scene.ice.floes:
        r = np.array([f.diameter / 2 for f in scene.ice.floes])
        return float(wall - np.min(x - r))
    return float(wall - (np.min(x) - scene.ice.spacing / 2))


def _coast_normal_deg(scene: scenes.Scene) -> float:
    seg = scene.coast.geometry.segments[0]
    return math.degrees(math.atan2(-seg[5], -seg[4]))


# -- free drift and collisions -----------------------------------------------------------


def free_drift(result) -> dict:
    scene = result.scene
    u_fd, v_fd = free_drift_velocity(scene, 1.0)
    if is_grid(result):  # grid cells: the mass-weighted mean over the ice
        w = ice_weights(result, -1)
        u = float(np.dot(w, result.fields["u"][-1]) / w.sum())
        v = float(np.dot(w, result.fields["v"][-1]) / w.sum())
    else:
        u = float(np.mean(result.fields["u"][-1]))
        v = float(np.mean(result.fields["v"][-1]))
    speed = math.hypot(u_fd, v_fd)
    return {
        "u_mean": u,
        "v_mean": v,
        "free_drift_u": u_fd,
        "free_drift_v": v_fd,
        "drift_rel_error": math.hypot(u - u_fd, v - v_fd) / speed if speed else None,
    }


def restitution(result) -> dict:
    """Coefficient of restitution of two floes from the first and last outputs.

    Relative normal velocity along the line of centres at t = 0, after and before:
    ``e = -(v2 - v1)_after . n / (v2 - v1)_before . n``.
    """
    if result.n != 2:
        return {}
    x, y, u, v = (result.fields[k] for k in ("x", "y", "u", "v"))
    n = np.array([x[0, 1] - x[0, 0], y[0, 1] - y[0, 0]])
    n /= np.linalg.norm(n)
    before = (u[0, 1] - u[0, 0]) * n[0] + (v[0, 1] - v[0, 0]) * n[1]
    after = (u[-1, 1] - u[-1, 0]) * n[0] + (v[-1, 1] - v[-1, 0]) * n[1]
    return {
        "restitution": float(-after / before) if before else None,
        "approach_speed": float(-before),
        "separation_speed": float(after),
    }


# -- corner coast ------------------------------------------------------------------------


def corner_coast(result, last_s: float = 86400.0) -> dict:
    """Ice-edge metrics at the last output and corner statistics over the last day."""
    out = {}
    outline = edge_mod.outline(result, -1)
    out["edge_area_m2"] = outline.area
    out["edge_max_x_m"] = outline.max_x
    out["edge_max_y_m"] = outline.max_y
    out["edge_min_x_m"] = outline.min_x
    out["edge_min_y_m"] = outline.min_y
    out["corners"] = corner_stats(result, last_s)
    return out


def corner_vertices(scene: scenes.Scene) -> list[tuple[float, float]]:
    return scene.coast.corner_points()


def corner_stats(result, last_s: float = 86400.0) -> list[dict]:
    """Speed and pressure statistics of particles within 2 Delta of each corner vertex.

    Pooled over particles and outputs in the last ``last_s`` seconds: the standard
    deviation measures the fluctuations the paper attributes to sharp corners.
    """
    scene = result.scene
    delta = scene.ice.spacing
    sel_t = result.t >= result.t[-1] - last_s - 1e-9
    x, y = result.fields["x"][sel_t], result.fields["y"][sel_t]
    speed = np.hypot(result.fields["u"][sel_t], result.fields["v"][sel_t])
    p = result.fields["p"][sel_t] if "p" in result.fields else None
    out = []
    for vx, vy in corner_vertices(scene):
        near = np.hypot(x - vx, y - vy) < 2 * delta
        if is_grid(result):  # grid cells: only those holding ice
            near &= result.fields["rho"][sel_t] > 0
        item = {"vertex_m": [vx, vy], "n_samples": int(near.sum())}
        if near.any():
            item["speed_mean"] = float(speed[near].mean())
            item["speed_std"] = float(speed[near].std())
            if p is not None:
                item["p_mean"] = float(p[near].mean())
                item["p_std"] = float(p[near].std())
        out.append(item)
    return out


STEADY_WINDOW = 0.25  # the last quarter of the run
STEADY_TOLERANCE = 0.02  # of the mean ice speed over the window
STEADY_SPEED_FLOOR = 0.01  # m/s: below this mean speed the tolerance is 2e-4 m/s
STEADY_MIN_OUTPUTS = 3


def mean_velocity(result, k: int) -> tuple[float, float]:
    """Mean (u, v) of the ice at output ``k``, weighted by :func:`ice_weights`, m/s."""
    w = ice_weights(result, k)
    total = w.sum()
    if total <= 0:
        return math.nan, math.nan
    return (float(np.dot(w, result.fields["u"][k]) / total), float(np.dot(w, result.fields["v"][k]) / total))


def steadiness(result) -> dict:
    """Whether the run ended in a steady state, from the drift of the ice's mean velocity.

    Over the outputs of the last quarter of the run (``t >= 0.75 t_end``), the mean velocity of
    the ice (:func:`mean_velocity`) at each output; its drift, ``steady_drift_m_s``, is the
    largest departure of either component from its own mean over those outputs. The run is
    ``steady`` when that drift is at most 2 % of the mean ice speed over the window (but at least
    2 % of 0.01 m/s, so a pack at rest is judged by 0.2 mm/s): a trend and a swing count alike,
    so a pack still compacting (a cross-coast mean speed decaying) and one in stick-slip
    episodes are both not steady. ``steady`` is None, and ``steady_reason`` says why, with fewer
    than three outputs in the window (a run shorter than eight output intervals) or with no ice or
    non-finite fields in it; ``steady_reason`` is None when ``steady`` is decided.
    ``steady_speed_m_s`` is the window's mean ice speed.
    """
    t = np.asarray(result.t, dtype=float)

    def undecided(reason: str) -> dict:
        return {"steady": None, "steady_drift_m_s": None, "steady_speed_m_s": None, "steady_reason": reason}

    if len(t) == 0:
        return undecided("the run has no outputs")
    start = (1.0 - STEADY_WINDOW) * t[-1]
    window = np.nonzero(t >= start - 1e-9 * max(t[-1], 1.0))[0]
    if len(window) < STEADY_MIN_OUTPUTS:
        return undecided(
            f"{len(window)} output(s) in the last quarter of the run (t >= {start:g} s), "
            f"{STEADY_MIN_OUTPUTS} needed: time.t_end of at least 8 time.output_interval"
        )
    mean = np.array([mean_velocity(result, k) for k in window])
    speeds = []
    for k in window:
        w = ice_weights(result, k)
        if w.sum() > 0:
            speeds.append(float(np.dot(w, np.hypot(result.fields["u"][k], result.fields["v"][k])) / w.sum()))
    if not speeds:
        return undecided("no ice in the last quarter of the run")
    if not np.all(np.isfinite(mean)) or not np.all(np.isfinite(speeds)):
        return undecided("the velocities of the last quarter of the run are not finite")
    drift = float(np.max(np.abs(mean - mean.mean(axis=0))))
    speed = float(np.mean(speeds))
    return {
        "steady": bool(drift <= STEADY_TOLERANCE * max(speed, STEADY_SPEED_FLOOR)),
        "steady_drift_m_s": drift,
        "steady_speed_m_s": speed,
        "steady_reason": None,
    }


def ice_weights(result, k: int = -1) -> np.ndarray:
    """Weight of each particle in means over the ice at output ``k``: its mass where the method
    reports one (``mass``: grid cells hold different amounts of ice), else 1 (SPH particles
    have equal masses; floes count one each); zero where there is no ice (``rho`` = 0)."""
    if is_grid(result):
        return np.asarray(result.fields["mass"][k], dtype=float)
    w = np.ones(result.fields["x"].shape[1])
    if "rho" in result.fields:
        w = np.where(result.fields["rho"][k] > 0, w, 0.0)
    return w


def moving_fraction(result, k: int = -1, speed: float = MOVING_SPEED) -> float | None:
    """Fraction of the ice (by :func:`ice_weights`) faster than ``speed`` at output ``k``."""
    w = ice_weights(result, k)
    s = np.hypot(result.fields["u"][k], result.fields["v"][k])
    return float(np.sum(w * (s > speed)) / w.sum()) if w.sum() > 0 else None


def box_means(result, box, k: int = -1) -> dict:
    """Mean u, v and speed (m/s) of the ice whose centres lie in ``box`` at output ``k``,
    weighted by :func:`ice_weights`; ``n`` counts the particles (cells, floes) inside."""
    x, y = result.fields["x"][k], result.fields["y"][k]
    w = ice_weights(result, k) * box.contains(x, y)
    n = int(np.count_nonzero(w))
    if n == 0:
        return {"n": 0}
    u, v = result.fields["u"][k], result.fields["v"][k]
    total = w.sum()
    return {
        "n": n,
        "u_mean": float(np.dot(w, u) / total),
        "v_mean": float(np.dot(w, v) / total),
        "speed_mean": float(np.dot(w, np.hypot(u, v)) / total),
    }


def box_summary(result, k: int = -1) -> dict:
    """:func:`box_means` of every box of the scene at output ``k`` (the last by default)."""
    return {b.name: box_means(result, b, k) for b in result.scene.boxes}


def jammed_state(summary: dict, box: str = "jammed") -> dict:
    """The jammed-state metrics of a corner-coast summary: the first probe's mean v over
    the run's last whole day (``probe_v_last_day``, m/s; day 3-4 of a four-day run), the mean
    speed in ``box`` at the end (``box_speed``, m/s) and the fraction of the ice faster than
    1 cm/s (``moving_fraction``). NaN where the summary lacks them."""
    nan = float("nan")
    probes = summary.get("probes") or {}
    days = next(iter(probes.values()), {}).get("v_day_means") or [] if probes else []
    b = (summary.get("boxes") or {}).get(box) or {}
    last = days[-1] if days else None
    return {
        "probe_v_last_day": nan if last is None else float(last),
        "box_speed": float(b["speed_mean"]) if b.get("speed_mean") is not None else nan,
        "moving_fraction": float(summary["moving_fraction"]) if summary.get("moving_fraction") is not None else nan,
    }


def day_means(t: np.ndarray, values: np.ndarray) -> list[float | None]:
    """Means of ``values`` over each whole day ``[d, d + 1)`` days of the outputs ``t`` (s), the
    last day closed at its end; None where no output of the day has a value."""
    days = int(np.floor(t[-1] / 86400.0 + 1e-9)) if len(t) else 0
    out = []
    for d in range(days):
        sel = (t >= d * 86400.0 - 1e-6) & (t <= (d + 1) * 86400.0 + 1e-6) & np.isfinite(values)
        out.append(float(np.mean(values[sel])) if sel.any() else None)
    return out


def probe_summary(result, last_s: float = 86400.0) -> dict:
    """For each probe: mean u, v and p over the last day of its time series."""
    series = probe_mod.series(result)
    sel = result.t >= result.t[-1] - last_s - 1e-9
    out = {}
    for name, data in series.items():
        u, v, p = data["u"][sel], data["v"][sel], data["p"][sel]
        covered = np.isfinite(u)
        out[name] = {
            "u_mean_last_day": float(np.mean(u[covered])) if covered.any() else None,
            "v_mean_last_day": float(np.mean(v[covered])) if covered.any() else None,
            "p_mean_last_day": float(np.nanmean(p[covered]))
            if covered.any() and np.isfinite(p[covered]).any()
            else None,
            "covered_fraction": float(np.mean(np.isfinite(data["u"]))),
            "peak_speed": float(np.nanmax(np.hypot(data["u"], data["v"]))) if np.isfinite(data["u"]).any() else None,
            # Day d is the mean over the outputs from d to d + 1 days (both ends included).
            "u_day_means": day_means(data["t"], data["u"]),
            "v_day_means": day_means(data["t"], data["v"]),
        }
    return out


def _clean(obj):
    """JSON-safe: numpy scalars to Python, NaN and inf to None."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj
