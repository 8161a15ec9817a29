"""Run outputs in the formats the field opens: netCDF for xarray users, VTK for ParaView.

``broken-ice run --out DIR --format npz,netcdf,vtk`` (npz is the default and the cache's own
format) writes, beside ``params.json`` and ``summary.json``:

``snapshots.nc`` (``netcdf``, optional extra ``[io]``)
    netCDF-4 written by xarray: dimensions ``(time, particle)``; every field of
    ``snapshots.npz`` with its ``units`` and ``long_name`` (UDUNITS spellings, CF standard names
    where CF has one: ``sea_ice_x_velocity``, ``sea_ice_y_velocity``); ``area`` on ``particle``;
    the resolved scene and numerics as global attributes, flattened (``physics_rho``,
    ``sph_C``, ...), and whole, as JSON in ``parameters_json``. ``Conventions = "CF-1.10"``.
    Time is ``units = "s"`` since the start of the run: a run has no calendar date, so CF's
    ``seconds since <date>`` form would invent one (and make xarray decode it into datetimes).
``snapshots.pvd`` and ``vtk/`` (``vtk``, the same extra)
    A ParaView collection: one VTK XML unstructured-grid file per output time
    (``vtk/snapshots_0000.vtu``, ...) with the particles as points carrying ``radius``,
    ``speed``, ``pressure``, ``density`` and ``velocity``, and the coast as a polyline
    (``vtk/coast.vtu``, part 1 of every time). ``.vtu`` rather than ``.vtp``: meshio, which
    writes them, reads and writes VTK's unstructured grids but not its poly data, and a file
    a Python reader cannot open back is hard to test. ``radius`` is a floe's radius, or half
    the spacing for SPH particles (the disks the figures draw); ``density`` is SPH's pack
    density, or the ice density ``rho`` for floes, which have none of their own.

:func:`open_run` returns a run folder as an ``xarray.Dataset`` whichever of ``snapshots.nc``
and ``snapshots.npz`` it holds: the numbers of both are the same.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

import scenes

FORMATS = ("npz", "netcdf", "vtk")
EXTRA = "pip install 'broken-ice[io]'"

#: name -> (units, long_name, CF standard_name or None)
VARIABLES = {
    "x": ("m", "x (east) position of the particle centre", None),
    "y": ("m", "y (north) position of the particle centre", None),
    "u": ("m s-1", "x (east) velocity of the ice", "sea_ice_x_velocity"),
    "v": ("m s-1", "y (north) velocity of the ice", "sea_ice_y_velocity"),
    "rho": ("kg m-3", "SPH density of the pack (ice density times concentration at rest)", None),
    "p": ("Pa", "pressure of the pack: SPH's Eq. 9, or a floe's contact pressure", None),
    "eta": ("kg m-1 s-1", "bulk viscosity of the Mohr-Coulomb rheology, Eq. 8", None),
    "r": ("m", "floe radius", None),
    "omega": ("s-1", "floe angular velocity, counter-clockwise", None),
    "mass": ("kg", "ice mass the item holds", None),
    "area": ("m2", "sea area the particle stands for", None),
}


def parse(text: str) -> tuple[str, ...]:
    """``"npz,netcdf"`` to ``("npz", "netcdf")``, refusing unknown names."""
    names = tuple(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))
    bad = [n for n in names if n not in FORMATS]
    if bad or not names:
        raise scenes.SceneError("--format", text, "must be a comma-separated list of " + ", ".join(FORMATS))
    return names


def require(formats) -> None:
    """Refuse, before a run starts, a format whose optional libraries are not installed."""
    need = {"netcdf": ("xarray", "netCDF4"), "vtk": ("meshio",)}
    for f in formats:
        for module in need.get(f, ()):
            try:
                __import__(module)
            except ImportError:
                raise scenes.SceneError(
                    "--format", f, f"needs the optional extra [io] ({module} is missing): {EXTRA}"
                ) from None


# -- the dataset -------------------------------------------------------------------------------


def dataset(t, fields: dict, area, params: dict):
    """The run as an ``xarray.Dataset`` (see the module docstring).

    Parameters
    ----------
    t : array (T,)
        Output times, s.
    fields : dict of arrays (T, N)
        Per-particle fields, SI units.
    area : array (N,)
        Sea area per particle, m^2.
    params : dict
        The ``params.json`` document (scene, method, numerics, code version).
    """
    import xarray as xr  # the optional extra [io]: only when writing or reading netCDF

    n = int(np.asarray(area).shape[0])
    data = {}
    for name, values in fields.items():
        data[name] = (("time", "particle"), np.asarray(values, dtype=float), _attrs(name))
    data["area"] = (("particle",), np.asarray(area, dtype=float), _attrs("area"))
    coords = {
        "time": (
            "time",
            np.asarray(t, dtype=float),
            {
                "units": "s",
                "long_name": "simulated time since the start of the run",
                "standard_name": "time",
                "axis": "T",
            },
        ),
        "particle": (
            "particle",
            np.arange(n),
            {"units": "1", "long_name": "particle (SPH) or floe index, in the order of the initial field"},
        ),
    }
    method = params.get("method", "")
    attrs = {
        "Conventions": "CF-1.10",
        "title": f"broken-ice run of {params.get('scene', {}).get('scene', {}).get('name', '')} by {method}",
        "source": f"broken-ice {params.get('code_version', '')}",
        "method": method,
        "parameters_json": json.dumps(params, sort_keys=True, default=str),
    }
    attrs.update(flat_parameters(params))
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _attrs(name: str) -> dict:
    units, long_name, standard = VARIABLES.get(name, ("1", name, None))
    out = {"units": units, "long_name": long_name}
    if standard:
        out["standard_name"] = standard
    return out


def flat_parameters(params: dict) -> dict:
    """The resolved scene and numerics as netCDF attributes: ``<section>_<key>`` for the scene's
    sections and ``<method>_<key>`` for the numerics; numbers, strings and lists of numbers kept,
    anything else (lists of tables, None) as JSON text."""
    out = {}
    scene = params.get("scene", {})
    for section, table in scene.items():
        if isinstance(table, dict):
            for key, value in table.items():
                out[f"{section}_{key}"] = _attr_value(value)
        else:
            out[section] = _attr_value(table)
    for key, value in (params.get("numerics") or {}).items():
        out[f"{params.get('method', 'numerics')}_{key}"] = _attr_value(value)
    return out


def _attr_value(value):
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (int, float, str)) and not (isinstance(value, float) and not math.isfinite(value)):
        return value
    if (
        isinstance(value, (list, tuple))
        and value
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        return np.asarray(value, dtype=float)
    return json.dumps(value, default=str)


def write_netcdf(path: Path, result, params: dict) -> None:
    ds = dataset(result.t, result.fields, result.area, params)
    ds.to_netcdf(path, engine="netcdf4", format="NETCDF4")


def open_run(path) -> xarray.Dataset:  # noqa: F821
    """A run folder (``broken-ice run --out DIR`` or a cache entry) as an ``xarray.Dataset``:
    ``snapshots.nc`` when the folder holds it, else ``snapshots.npz`` and ``params.json``,
    arranged the same way (see :func:`dataset`)."""
    path = Path(path)
    try:
        import xarray as xr  # the optional extra [io] (see dataset)
    except ImportError:
        raise scenes.SceneError("open_run", str(path), f"needs the optional extra [io]: {EXTRA}") from None
    if (path / "snapshots.nc").exists():
        with xr.open_dataset(path / "snapshots.nc", engine="netcdf4") as ds:
            return ds.load()
    if not (path / "snapshots.npz").exists():
        raise scenes.SceneError("open_run", str(path), "holds neither snapshots.nc nor snapshots.npz")
    params = json.loads((path / "params.json").read_text())
    with np.load(path / "snapshots.npz", allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    t, area = arrays.pop("t"), arrays.pop("area")
    return dataset(t, arrays, area, params)


# -- VTK for ParaView ----------------------------------------------------------------------------


def write_vtk(out_dir: Path, result) -> None:
    """``snapshots.pvd`` and ``vtk/*.vtu`` (see the module docstring)."""
    import meshio  # the optional extra [io]: only when writing VTK

    out_dir = Path(out_dir)
    vtk = out_dir / "vtk"
    vtk.mkdir(parents=True, exist_ok=True)
    f = result.fields
    n = result.n
    scene = result.scene
    radius = f["r"] if "r" in f else np.full((len(result.t), n), scene.ice.spacing / 2)
    density = f["rho"] if "rho" in f else np.full((len(result.t), n), scene.physics.rho)
    pressure = f["p"] if "p" in f else np.full((len(result.t), n), np.nan)
    entries = []
    width = max(4, len(str(len(result.t) - 1)))
    cells = [("vertex", np.arange(n, dtype=np.int64)[:, None])]
    for k, t in enumerate(result.t):
        points = np.column_stack([f["x"][k], f["y"][k], np.zeros(n)])
        u, v = f["u"][k], f["v"][k]
        data = {
            "radius": radius[k],
            "speed": np.hypot(u, v),
            "pressure": pressure[k],
            "density": density[k],
            "velocity": np.column_stack([u, v, np.zeros(n)]),
        }
        name = f"snapshots_{k:0{width}d}.vtu"
        meshio.write(vtk / name, meshio.Mesh(points, cells, point_data=data), file_format="vtu", binary=True)
        entries.append((float(t), 0, f"vtk/{name}"))
    if scene.coast is not None:
        line = scene.coast.geometry.sample(scene.ice.spacing / 8)
        pts = np.column_stack([line, np.zeros(len(line))])
        seg = np.column_stack([np.arange(len(line) - 1), np.arange(1, len(line))]).astype(np.int64)
        meshio.write(vtk / "coast.vtu", meshio.Mesh(pts, [("line", seg)]), file_format="vtu", binary=True)
        entries += [(float(t), 1, "vtk/coast.vtu") for t in result.t]
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    lines += [
        f'    <DataSet timestep={quoteattr(repr(t))} group="" part="{part}" file={quoteattr(name)}/>'
        for t, part, name in sorted(entries, key=lambda e: (e[0], e[1]))
    ]
    lines += ["  </Collection>", "</VTKFile>", ""]
    (out_dir / "snapshots.pvd").write_text("\n".join(lines))


def read_pvd(path: Path) -> list[tuple[float, int, Path]]:
    """The (time, part, file) entries of a ``.pvd`` collection, files resolved beside it."""
    path = Path(path)
    root = ET.parse(path).getroot()
    return [
        (float(d.get("timestep")), int(d.get("part", 0)), path.parent / d.get("file")) for d in root.iter("DataSet")
    ]
