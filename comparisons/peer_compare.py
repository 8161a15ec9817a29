"""Our grid against veris (MITgcm's sea-ice dynamics in Python) on one box, side by side.

Both run the scene (``mehlmann_box``: Mehlmann et al. 2021) on the same cells with the same law,
drag, forcing, time step and mEVP iterations: ours as the method ``grid`` with
``grid.solver = "mevp"`` (:func:`grid_overrides`), veris through
:mod:`comparisons.baselines.veris_peer` (:func:`veris_run`, cached beside the method runs in
``<cache>/veris/<scene>/``). Where veris cannot follow our choices our side is set to veris's
(:data:`comparisons.baselines.veris_peer.FIXED`: Delta regularised by the sum; its advection is
MITgcm's superbee-limited scheme, so ours is set to superbee too).

:func:`compare` gives the agreement numbers (SI units): the domain-mean speed and kinetic energy
against time, and at the comparison time (day 2) the pattern correlation of thickness and shear
deformation, the Kolmogorov-Smirnov distance of their distributions and their percentiles;
:func:`write_csv` writes them one quantity a row.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

import scenes

from . import cache, runner
from .baselines import veris_peer
from .cases import fmt
from .sweep import Case

SCENE = "mehlmann_box"
#: veris's own defaults for its mEVP (settings.py:30-37: evpAlpha = evpBeta = 500, nEVPsteps =
#: 400), the issue's 400 iterations, and a 120 s step (Mehlmann et al. 2021's 8 km runs' order)
DT, ALPHA, BETA, ITERATIONS = 120.0, 500.0, 500.0, 400
DX = 8000.0
#: the percentiles of the distributions compared
PERCENTILES = (5, 25, 50, 75, 95)
#: shear below this is counted as none in the log correlation, s^-1 (well below delta_min-scale
#: creep of the rigid cells)
SHEAR_FLOOR = 1e-12


@dataclass(frozen=True)
class Numerics:
    """What both codes share: cell size (m), step (s), mEVP alpha, beta and iterations."""

    dx: float = DX
    dt: float = DT
    alpha: float = ALPHA
    beta: float = BETA
    iterations: int = ITERATIONS
    t_end: float | None = None  # s; the scene's end by default
    output_interval: float | None = None  # s; the scene's by default


def grid_overrides(num: Numerics) -> tuple[str, ...]:
    """Our grid set to veris's cells, step and mEVP (and to what veris cannot change)."""
    sets = {
        "grid.solver": "mevp",
        "grid.dx": num.dx,
        "grid.dt_max": num.dt,
        "grid.mevp_alpha": num.alpha,
        "grid.mevp_beta": num.beta,
        "grid.mevp_iterations": num.iterations,
        "grid.advection": "superbee",
        **veris_peer.FIXED,
    }
    if num.t_end is not None:
        sets["time.t_end"] = num.t_end
    if num.output_interval is not None:
        sets["time.output_interval"] = num.output_interval
    return tuple(sorted(f"{k}={fmt(v)}" for k, v in sets.items()))


def grid_case(num: Numerics = Numerics(), scene: str = SCENE) -> Case:
    return Case(scene, "grid", grid_overrides(num))


def load_scene(num: Numerics = Numerics(), scene: str = SCENE) -> scenes.Scene:
    """The scene as both codes run it (our side's overrides applied: the physics veris shares)."""
    return scenes.load(scene, list(grid_overrides(num)))


def veris_spec(scene: scenes.Scene, num: Numerics) -> dict:
    """veris's set-up (:class:`comparisons.baselines.veris_peer.Box`) for ``scene``: the box is the
    ice region (closed by the scene's coast), cut into cells of ``num.dx``. Refuses what veris
    cannot run as the scene says (naming the field)."""
    r, phys = scene.rheology, scene.physics
    if not r.elliptical:
        raise scenes.SceneError("rheology.kind", r.kind, 'veris has the elliptical law only ("elliptical")')
    if getattr(r, "regularisation", "sum") != "sum":
        raise scenes.SceneError("rheology.regularisation", r.regularisation, 'veris regularises Delta by "sum" only')
    if r.e != 2.0:
        raise scenes.SceneError("rheology.e", r.e, "veris's mEVP holds 1/e^2 = 1/4 as a constant (e = 2)")
    if not phys.quadratic:
        raise scenes.SceneError("physics.drag", phys.drag, 'veris has quadratic drag only ("quadratic")')
    coast = scene.coast
    if coast is None or getattr(coast, "boundary", "friction") != "no_slip":
        boundary = getattr(coast, "boundary", None)
        raise scenes.SceneError("coast.boundary", boundary, 'the veris box is closed, "no_slip"')
    x0, x1, y0, y1 = scene.ice.bounds()
    nx, ny = round((x1 - x0) / num.dx), round((y1 - y0) / num.dx)
    whole = abs(nx * num.dx - (x1 - x0)) <= 1e-6 * num.dx and abs(ny * num.dx - (y1 - y0)) <= 1e-6 * num.dx
    if nx != ny or not whole:
        raise scenes.SceneError(
            "grid.dx", num.dx, f"must cut the square box {x1 - x0:g} x {y1 - y0:g} m into whole cells"
        )
    n = nx
    ic = x0 + (np.arange(n) + 0.5) * num.dx
    jc = y0 + (np.arange(n) + 0.5) * num.dx
    X, Y = np.meshgrid(ic, jc)  # [j, i]
    conc = scene.ice.concentration
    thick = scene.floe_thickness(X, Y) if hasattr(scene, "floe_thickness") else np.full(X.shape, phys.h_ice)
    ocean = getattr(scene, "ocean", None)
    return {
        "n": n,
        "dx": num.dx,
        "x0": x0,
        "y0": y0,
        "dt": num.dt,
        "alpha": num.alpha,
        "beta": num.beta,
        "iterations": int(num.iterations),
        "rho_i": phys.rho,
        "f": phys.f,
        "P_star": r.P_star,
        "C_strength": r.C_strength,
        "e": r.e,
        "k_t": r.k_t,
        "delta_min": r.delta_min,
        "rho_a": phys.rho_a,
        "C_da": phys.C_da,
        "rho_w": phys.rho_w,
        "C_dw": phys.C_dw,
        "alpha_deg": float(np.degrees(phys.alpha)),
        "beta_deg": float(np.degrees(phys.beta)),
        "tilt": getattr(ocean, "tilt", "geostrophic") if ocean is not None else "none",
        "h0": np.broadcast_to(thick * conc, X.shape).copy(),
        "A0": np.full(X.shape, conc),
    }


def output_times(scene: scenes.Scene, dt: float) -> np.ndarray:
    """The scene's output times, which veris reaches in whole steps."""
    times = np.asarray(scene.time.output_times(), float)
    k = np.rint(times / dt)
    if np.any(np.abs(k * dt - times) > 1e-9 * dt):
        raise scenes.SceneError(
            "time.output_interval", scene.time.output_interval, f"must be a multiple of dt = {dt} s"
        )
    return times


def veris_dir(cache_dir: Path, scene: scenes.Scene, num: Numerics, backend: str) -> Path:
    doc = {
        "scene": json.loads(scene.physical_key()),
        "numerics": num.__dict__,
        "backend": backend,
        "veris": veris_peer.version() if veris_peer.available() else None,
        "peer_code": hashlib.sha256(Path(veris_peer.__file__).read_bytes()).hexdigest(),
    }
    key = hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()[:12]
    label = f"dx{fmt(num.dx)}-dt{fmt(num.dt)}-a{fmt(num.alpha)}-b{fmt(num.beta)}-n{num.iterations}-{backend}"
    return Path(cache_dir) / "veris" / scene.name / f"{label}-{key}"


def fastest_backend() -> str:
    """JAX when installed (about an order of magnitude faster per step than numpy on this box:
    docs/rheology.md), numpy else."""
    have = veris_peer.backends()
    return "jax" if "jax" in have else "numpy"


def veris_run(
    num: Numerics = Numerics(),
    *,
    scene: scenes.Scene | None = None,
    backend: str | None = None,
    cache_dir: Path | None = None,
    compute: bool = True,
) -> runner.RunResult | None:
    """veris's run of the scene (as :func:`load_scene` gives it), read from the cache or computed
    (``compute``) and stored: a :class:`comparisons.runner.RunResult` with ``method = "veris"``, its
    ``params`` the spec (without the initial fields) and ``wall_per_step_s``, ``backend`` and
    ``veris_version`` in its diagnostics. None when it is not cached and cannot be computed."""
    scene = load_scene(num) if scene is None else scene
    backend = backend or (fastest_backend() if veris_peer.available() else "numpy")
    cache_dir = cache.default_dir() if cache_dir is None else Path(cache_dir)
    path = veris_dir(cache_dir, scene, num, backend)
    if not (path / "run.json").exists():
        if not compute or not veris_peer.available():
            return None
        spec = veris_spec(scene, num)
        res = veris_peer.run_child(scene.to_dict(), spec, output_times(scene, num.dt), backend)
        tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
        tmp.mkdir(parents=True, exist_ok=True)
        np.savez(tmp / "snapshots.npz", **res["arrays"])
        plain = {k: v for k, v in spec.items() if k not in ("h0", "A0")}
        doc = {"scene": scene.to_dict(), "spec": plain}
        (tmp / "params.json").write_text(json.dumps(doc, indent=1, default=float))
        (tmp / "run.json").write_text(json.dumps(res["info"], indent=1))
        if path.exists():
            shutil.rmtree(path)
        tmp.replace(path)
    return _load_veris(path)


def _load_veris(path: Path) -> runner.RunResult:
    params = json.loads((path / "params.json").read_text())
    info = json.loads((path / "run.json").read_text())
    with np.load(path / "snapshots.npz") as d:
        arrays = {k: d[k] for k in d.files}
    scene = scenes.Scene.from_dict(params["scene"], source=str(path / "params.json"))
    return runner.RunResult.from_outputs(scene, "veris", params["spec"], arrays, info, info)


# -- the comparison ------------------------------------------------------------------------------


def cell_map(result, name: str, k: int, dx: float, x0: float = 0.0, y0: float = 0.0) -> np.ndarray:
    """Field ``name`` at output ``k`` on the ``[j, i]`` array of cells of size ``dx`` from
    ``(x0, y0)``; NaN where the result has no cell."""
    f = result.fields
    i = np.rint((f["x"][k] - x0) / dx - 0.5).astype(int)
    j = np.rint((f["y"][k] - y0) / dx - 0.5).astype(int)
    out = np.full((j.max() + 1, i.max() + 1), np.nan)
    out[j, i] = f[name][k]
    return out


def series(result) -> dict[str, np.ndarray]:
    """Domain-mean speed (m s^-1, over the cells holding ice, weighted by their area) and the
    kinetic energy of the ice (J, sum of m |u|^2 / 2) at every output time."""
    f = result.fields
    speed = np.hypot(f["u"], f["v"])
    ice = f["mass"] > 0
    area = np.broadcast_to(result.area, speed.shape)
    mean = np.array([np.average(s[m], weights=a[m]) if m.any() else np.nan for s, m, a in zip(speed, ice, area)])
    ke = 0.5 * (f["mass"] * speed**2).sum(axis=1)
    return {"t": np.asarray(result.t, float), "mean_speed": mean, "kinetic_energy": ke}


def _at(result, t: float) -> int:
    k = int(np.argmin(np.abs(np.asarray(result.t) - t)))
    if abs(result.t[k] - t) > 1.0:
        raise ValueError(f"{result.method} has no output at t = {t} s (nearest {result.t[k]} s)")
    return k


def field_stats(a: np.ndarray, b: np.ndarray, log: bool = False) -> dict:
    """Agreement of two fields on the same cells: Pearson pattern correlation (of log10 with
    ``log``), Kolmogorov-Smirnov distance of the distributions, the mean of each, the rms
    difference and the percentiles of each."""
    a, b = np.ravel(a), np.ravel(b)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    out = {
        "pattern_correlation": float(np.corrcoef(a, b)[0, 1]),
        "ks_distance": float(stats.ks_2samp(a, b).statistic),
        "mean_ours": float(a.mean()),
        "mean_veris": float(b.mean()),
        "rms_difference": float(np.sqrt(np.mean((a - b) ** 2))),
    }
    if log:
        la, lb = np.log10(np.maximum(a, SHEAR_FLOOR)), np.log10(np.maximum(b, SHEAR_FLOOR))
        out["pattern_correlation_log10"] = float(np.corrcoef(la, lb)[0, 1])
    for q in PERCENTILES:
        out[f"p{q}_ours"] = float(np.percentile(a, q))
        out[f"p{q}_veris"] = float(np.percentile(b, q))
    return out


def compare(ours, veris, t_compare: float | None = None) -> dict:
    """The agreement numbers of two runs of the box (``ours``: the grid, ``veris``), SI units:
    the time series of both (:func:`series`), their relative differences, and at ``t_compare``
    (the last common output by default) the statistics of h and shear (:func:`field_stats`)."""
    so, sv = series(ours), series(veris)
    common = np.intersect1d(np.round(so["t"], 3), np.round(sv["t"], 3))
    ko = [int(np.argmin(np.abs(so["t"] - t))) for t in common]
    kv = [int(np.argmin(np.abs(sv["t"] - t))) for t in common]
    t_compare = float(common[-1]) if t_compare is None else float(t_compare)
    a, b = _at(ours, t_compare), _at(veris, t_compare)
    dx = float(veris.params["dx"])
    x0, y0 = float(veris.params["x0"]), float(veris.params["y0"])
    out = {
        "t_s": common,
        "mean_speed_ours": so["mean_speed"][ko],
        "mean_speed_veris": sv["mean_speed"][kv],
        "kinetic_energy_ours": so["kinetic_energy"][ko],
        "kinetic_energy_veris": sv["kinetic_energy"][kv],
        "t_compare_s": t_compare,
    }
    for name, log in (("h", False), ("shear", True), ("A", False)):
        fo, fv = cell_map(ours, name, a, dx, x0, y0), cell_map(veris, name, b, dx, x0, y0)
        if fo.shape != fv.shape:
            raise ValueError(f"the two runs' cells differ ({fo.shape} against {fv.shape})")
        out[name] = field_stats(fo, fv, log=log)
    ms_o, ms_v = out["mean_speed_ours"], out["mean_speed_veris"]
    ke_o, ke_v = out["kinetic_energy_ours"], out["kinetic_energy_veris"]
    moving = ms_v > 0
    out["mean_speed_max_rel_diff"] = float(np.max(np.abs(ms_o[moving] / ms_v[moving] - 1))) if moving.any() else np.nan
    out["kinetic_energy_max_rel_diff"] = (
        float(np.max(np.abs(ke_o[moving] / ke_v[moving] - 1))) if moving.any() else np.nan
    )
    out["mean_speed_at_compare_ours"] = float(ms_o[-1])
    out["mean_speed_at_compare_veris"] = float(ms_v[-1])
    return out


#: the unit of each quantity written by :func:`write_csv`
UNITS = {
    "h": "m",
    "shear": "s^-1",
    "A": "1",
    "mean_speed": "m s^-1",
    "kinetic_energy": "J",
}


def rows(numbers: dict) -> list[tuple[str, str, float, str]]:
    """``(quantity, statistic, value, unit)`` rows of :func:`compare`'s numbers: the scalars, each
    field's statistics, and the time series one row per output time."""
    out = []
    for name in ("h", "shear", "A"):
        for stat, value in numbers[name].items():
            dimensionless = stat in ("pattern_correlation", "pattern_correlation_log10", "ks_distance")
            unit = "1" if dimensionless else UNITS[name]
            out.append((name, stat, value, unit))
    for key in ("mean_speed_max_rel_diff", "kinetic_energy_max_rel_diff"):
        out.append((key.rsplit("_max", 1)[0], "max_rel_diff", numbers[key], "1"))
    out.append(("mean_speed", "at_compare_ours", numbers["mean_speed_at_compare_ours"], "m s^-1"))
    out.append(("mean_speed", "at_compare_veris", numbers["mean_speed_at_compare_veris"], "m s^-1"))
    out.append(("t_compare", "value", numbers["t_compare_s"], "s"))
    for k, t in enumerate(numbers["t_s"]):
        for q in ("mean_speed", "kinetic_energy"):
            for who in ("ours", "veris"):
                out.append((q, f"{who}_t{t:.0f}s", float(numbers[f"{q}_{who}"][k]), UNITS[q]))
    return out


def write_csv(numbers: dict, path: Path, meta: dict | None = None) -> Path:
    """The numbers of :func:`compare` as CSV (``quantity,statistic,value,unit``; SI units), with
    ``meta`` (e.g. the veris version, the numerics) as leading ``# key: value`` lines."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        for k, v in (meta or {}).items():
            fh.write(f"# {k}: {v}\n")
        w = csv.writer(fh)
        w.writerow(("quantity", "statistic", "value", "unit"))
        for row in rows(numbers):
            w.writerow((row[0], row[1], repr(float(row[2])), row[3]))
    tmp.replace(path)
    return path
