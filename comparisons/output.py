"""The common output format of every method, written atomically.

A run folder holds

``params.json``   the resolved scene, the method, its resolved numerics and the code versions
                  (``code_version``: what computed the run; ``summary_code_version``: what derived
                  its summary and tables, :mod:`comparisons.version`);
``summary.json``  the summary (the same JSON ``--json`` prints);
``run.json``      status, reason, steps, wall time and the method's diagnostics;
``snapshots.npz`` ``t`` (T,) and ``x, y, u, v`` (T, N), plus ``rho, p`` (SPH), ``p, r, omega``
                  (floes), ``rho, p, mass`` (grid cells), SI units; column j is always the same
                  particle (or cell), in the initial order;
``probes.csv``    ``t, probe, u, v, p, coverage`` when the scene has probes;
``gates.csv``     ``t_s, gate, area_flux_m2_s, mass_flux_kg_s`` when the scene has gates: the ice
                  crossing each gate towards the left of a -> b, ice-covered area (m^2 s^-1) and
                  mass (kg s^-1) per second (:mod:`comparisons.gates`);
``edges.csv``     ``t, ring, x, y``: the ice-edge outline at every output (open domains);
``snapshots.nc``, ``snapshots.pvd`` and ``vtk/`` when asked for (:mod:`comparisons.formats`;
                  ``snapshots.npz`` is then optional).

The folder is written under a temporary name beside the target and renamed into place, so
a reader never sees half of it; an existing run folder is replaced only once the new one is
complete, and a folder that is not a run folder is never touched.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path

import numpy as np

import scenes

from . import edges as edge_mod
from . import gates as gate_mod
from . import probes as probe_mod
from .formats import write_netcdf, write_vtk
from .version import summary_code_version

RUN_MARKERS = ("params.json", "summary.json", "run.json", "snapshots.npz", "snapshots.nc", "checkpoint.npz")


def check_out_dir(path: Path) -> None:
    """Refuse an output folder that exists, is not empty and is not a run folder."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise scenes.SceneError("--out", str(path), "exists and is not a folder")
    if path.is_dir() and any(path.iterdir()) and not any((path / m).exists() for m in RUN_MARKERS):
        raise scenes.SceneError(
            "--out",
            str(path),
            "is a folder that holds other files; give a new folder or an earlier run's folder",
        )


#: The files of a run folder derived from its outputs (:func:`write_derived`).
DERIVED = ("summary.json", "probes.csv", "gates.csv", "edges.csv")


def params_document(result, code_version: str) -> dict:
    return {
        "scene": result.scene.to_dict(methods=(result.method,)),
        "scene_source": result.scene.source,
        "method": result.method,
        "numerics": result.params,
        "code_version": code_version,
        "summary_code_version": summary_code_version(),
    }


def write_derived(result, summary: dict, folder: Path) -> list[Path]:
    """Write ``summary`` and the probe, gate and edge tables of ``result`` into ``folder``; the
    files written, of :data:`DERIVED`."""
    folder = Path(folder)
    dump_json(folder / "summary.json", summary)
    written = [folder / "summary.json"]
    if result.scene.probes and len(result.t):
        written.append(folder / "probes.csv")
        write_probes_csv(written[-1], probe_mod.series(result))
    if result.scene.gates and len(result.t):
        written.append(folder / "gates.csv")
        write_gates_csv(written[-1], gate_mod.series(result))
    if result.scene.domain.periodic_y is None and len(result.t):
        written.append(folder / "edges.csv")
        write_edges_csv(written[-1], result)
    return written


def write_run(result, summary: dict, out_dir: Path, code_version: str, formats=("npz",)) -> Path:
    """Write the run folder; ``formats`` of :data:`comparisons.formats.FORMATS` choose the snapshot
    files; ``code_version`` is that of the code that computed ``result``."""
    out_dir = Path(out_dir)
    check_out_dir(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_dir.parent / f".{out_dir.name}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        params = params_document(result, code_version)
        dump_json(tmp / "params.json", params)
        dump_json(
            tmp / "run.json",
            {
                "status": result.status,
                "reason": result.reason,
                "steps": result.steps,
                "wall_time_s": result.wall_time_s,
                "t_end_s": result.t_end_s,
                "diagnostics": result.diagnostics,
            },
        )
        if "npz" in formats:
            arrays = {"t": np.asarray(result.t, dtype=float)}
            arrays.update({k: np.asarray(v, dtype=float) for k, v in result.fields.items()})
            arrays["area"] = np.asarray(result.area, dtype=float)
            np.savez(tmp / "snapshots.npz", **arrays)
        if "netcdf" in formats and len(result.t):
            write_netcdf(tmp / "snapshots.nc", result, params)
        if "vtk" in formats and len(result.t):
            write_vtk(tmp, result)
        write_derived(result, summary, tmp)
        _replace_dir(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir


def _replace_dir(new: Path, target: Path) -> None:
    old = target.parent / f".{target.name}.old-{os.getpid()}"
    if target.exists():
        target.rename(old)
    new.rename(target)
    if old.exists():
        shutil.rmtree(old, ignore_errors=True)


def dump_json(path: Path, obj) -> None:
    path.write_text(json.dumps(obj, indent=2, sort_keys=False, default=_json_default) + "\n")


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def write_probes_csv(path: Path, series: dict) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "probe", "u", "v", "p", "coverage"])
        for name, data in series.items():
            for i in range(len(data["t"])):
                w.writerow(
                    [repr(float(data["t"][i])), name] + [repr(float(data[k][i])) for k in ("u", "v", "p", "coverage")]
                )


def write_gates_csv(path: Path, series: dict) -> None:
    """``t_s, gate, area_flux_m2_s, mass_flux_kg_s``: one row per gate and output (SI units)."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "gate", "area_flux_m2_s", "mass_flux_kg_s"])
        for name, data in series.items():
            for i in range(len(data["t"])):
                w.writerow(
                    [
                        repr(float(data["t"][i])),
                        name,
                        repr(float(data["area_flux"][i])),
                        repr(float(data["mass_flux"][i])),
                    ]
                )


def write_edges_csv(path: Path, result) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "ring", "x", "y"])
        for k in range(len(result.t)):
            for ring_id, ring in enumerate(edge_mod.outline(result, k).rings):
                for x, y in ring:
                    w.writerow([repr(float(result.t[k])), ring_id, repr(float(x)), repr(float(y))])
