"""SIMP, Marquis et al.'s SPH sea-ice code (Fortran 2018 with OpenMP; github.com/McGill-sea-ice/SIMP),
as a peer of our SPH: it is given one of our scenes, built with gfortran and run by its own
routines, and its particle outputs are read back into our run format (SI units, one column per
particle of our initial field), so that the same metrics and figures read both.

Nothing of SIMP is vendored: the user points at a checkout (``path``, or the environment variable
``BROKEN_ICE_SIMP``); the comparison was written against commit :data:`COMMIT` (its source was read
at that commit, docs/strait.md). SIMP is configured in its Fortran modules, not by an input file,
so :func:`write_sources` copies ``fortran/src`` into a build directory and patches the copies
there (never the user's checkout):

- ``modules/globals.f90``: ``resolution`` (our ``ice.spacing``), ``integration_time``,
  ``save_step`` (our output interval), ``print_step``, ``int_stat``, ``boundary_friction``;
- ``modules/data_variables.f90``: ``P_star``, ``c_eos``, ``T_star = k_t P_star``,
  ``S_star = (P_star + T_star) / (2 e)`` (SIMP derives ``e`` and ``k_t`` from these), ``delta_min``,
  ``rho_ice``, ``rho_air``, ``rho_water``, ``c_wind``, ``c_water``;
- ``modules/domain.f90``: the ice mask, one 1 per lattice site of our scene (``map_resolution =
  spacing``, so SIMP's ``res_ratio`` is 1 and its particles are our sites exactly);
- ``modules/boundary_domain.f90``: the land mask on the same lattice (``map_factor = 1``), a cell
  land when its centre is on our coast's land side (the cells past an open coast's ends are
  water); SIMP puts its one layer of boundary particles on every edge between a land and a water
  cell, so a coast must run along cell edges, half a spacing from the sites (checked);
- ``ext_force/wind_forcing.f90``, ``ext_force/water_drag.f90``: the uniform wind and current;
- ``in_out/initialize.f90``: the initial concentration and mean thickness;
- ``simp.f90``: the output folder.

What SIMP cannot say, and is refused (:class:`SimpError`, naming the field): the Coriolis term
(SIMP has none: ``physics.f`` must be 0), turning angles, linear drag, the Mohr-Coulomb law (its
``rheology = 2`` is marked unmaintained in its README), a regularisation other than ``"max"``,
a vortex wind or a gyre, coasts other than ``"free_slip"`` (SIMP's walls there are a normal
repulsion only, ``bfa = 1`` with ``boundary_friction`` off), an initial velocity, a thickness
perturbation and explicit floes. Where SIMP differs and we do not refuse (docs/rheology.md): its
drag is component-wise, ``(U_x - u) |U_x - u|``, with the wind relative to the ice; its walls are
Monaghan's (2009) boundary particles; its numerics are its own (Wendland C6 kernel, ``h = 3
sqrt(m / rho)``, predictor-corrector, ``dt = rho_ice h^2 delta_min / P*``).

The outputs (``particle_momentum.csv``: x, y in km, u, v in cm/s; ``particle_state.csv``: mass,
pressure, hsml, A, h, strain rates, stresses; ``particle_other.csv``: the time in hours) are
appended every ``save_step`` from SIMP's first step on, each stamped with the time before its
last step (one step, about 0.03 s, early). The initial state, which is our scene's, is
prepended at t = 0.
"""

from __future__ import annotations

import math
import os
import re
import resource
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import scenes
from comparisons import runner

#: the environment variable that names a SIMP checkout
ENV = "BROKEN_ICE_SIMP"
#: the SIMP commit the patches were written against (github.com/McGill-sea-ice/SIMP)
COMMIT = "c19f6b5e0a08bc35324be7464aded37c9919ad18"
#: gfortran's flags: SIMP's Makefile builds with -g and no optimisation; a peer is timed at -O3
FFLAGS = ("-O3", "-fopenmp", "-ffree-line-length-none")
#: the modules in the order they use each other (SIMP's Makefile's order fails on tree_module)
MODULES = (
    "globals",
    "data_variables",
    "domain",
    "boundary_domain",
    "mpi_variables",
    "tree_module",
    "interfaces",
)
#: the source folders besides modules/
FOLDERS = ("ext_force", "in_out", "int_force", "integration", "neighbor", "phy_quantities", "sph")
#: SIMP's output folder under its run directory (simp.f90 puts it below $PWD/fortran/data/)
OUTPUT = "broken_ice"


class SimpError(RuntimeError):
    """SIMP cannot run: no checkout, no gfortran, a scene it cannot express, or a failed build."""


def checkout(path: str | os.PathLike | None = None) -> Path:
    """The SIMP checkout: ``path``, else ``$BROKEN_ICE_SIMP``; it must hold ``fortran/src``."""
    given = path if path is not None else os.environ.get(ENV)
    if not given:
        raise SimpError(
            f"no SIMP checkout: pass its path or set {ENV} (git clone https://github.com/McGill-sea-ice/SIMP)"
        )
    root = Path(given).expanduser()
    if not (root / "fortran" / "src" / "modules" / "globals.f90").is_file():
        raise SimpError(f"{root} is not a SIMP checkout: fortran/src/modules/globals.f90 is missing")
    return root


def gfortran() -> str:
    """The Fortran compiler: ``$FC`` if set, else ``gfortran`` on the PATH."""
    fc = os.environ.get("FC") or "gfortran"
    found = shutil.which(fc)
    if found is None:
        raise SimpError(f"no Fortran compiler: {fc!r} is not on the PATH (apt-get install gfortran)")
    return found


def available(path: str | os.PathLike | None = None) -> bool:
    """Whether a SIMP checkout (``path`` or ``$BROKEN_ICE_SIMP``) and gfortran are both there."""
    try:
        checkout(path)
        gfortran()
    except SimpError:
        return False
    return True


def commit_of(path: str | os.PathLike | None = None) -> str | None:
    """The checkout's git commit, or None when it is not a git work tree."""
    root = checkout(path)
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.stdout.strip() or None


# -- what SIMP is told ---------------------------------------------------------------------------


@dataclass
class Settings:
    """SIMP's parameters for one scene, in its own names and units (SI)."""

    resolution: float
    x_mingeom: float
    y_maxgeom: float
    map: np.ndarray  # (x cells, y cells), 1 = an ice particle; y index 0 at the top
    bx_mingeom: float
    by_maxgeom: float
    bmap: np.ndarray  # (x cells, y cells), 1 = water; same spacing
    constants: dict = field(default_factory=dict)  # data_variables.f90's names
    wind: tuple = (0.0, 0.0)
    current: tuple = (0.0, 0.0)
    A0: float = 1.0
    h0: float = 1.0

    def to_dict(self) -> dict:
        """The plain parameters (the masks as their shapes and counts)."""
        return {
            "resolution": self.resolution,
            "x_mingeom": self.x_mingeom,
            "y_maxgeom": self.y_maxgeom,
            "map_shape": list(self.map.shape),
            "n_particles": int(self.map.sum()),
            "bx_mingeom": self.bx_mingeom,
            "by_maxgeom": self.by_maxgeom,
            "bmap_shape": list(self.bmap.shape),
            **self.constants,
            "wind": list(self.wind),
            "current": list(self.current),
            "A0": self.A0,
            "h0": self.h0,
        }


def _refuse(field_name: str, value, allowed: str) -> None:
    raise SimpError(f"SIMP cannot run {field_name} = {value!r}: {allowed}")


def settings(scene: scenes.Scene) -> Settings:
    """SIMP's parameters for ``scene``; :class:`SimpError` naming the field SIMP cannot express."""
    ph, rh, ice = scene.physics, scene.rheology, scene.ice
    if ph.f != 0.0:
        _refuse("physics.f", ph.f, "SIMP has no Coriolis term (0 only)")
    if ph.alpha_deg != 0.0 or ph.beta_deg != 0.0:
        _refuse(
            "physics.alpha_deg, beta_deg",
            (ph.alpha_deg, ph.beta_deg),
            "SIMP's drag has no turning angles (0 only)",
        )
    if ph.drag != "quadratic":
        _refuse("physics.drag", ph.drag, 'SIMP\'s drag is quadratic ("quadratic" only)')
    if rh.kind != "elliptical":
        _refuse("rheology.kind", rh.kind, '"elliptical" only (SIMP\'s Mohr-Coulomb option is unmaintained)')
    if rh.regularisation != "max":
        _refuse("rheology.regularisation", rh.regularisation, 'SIMP takes max(Delta, delta_min) ("max" only)')
    if not scene.wind.uniform:
        _refuse("wind.kind", scene.wind.kind, 'SIMP\'s wind is uniform ("uniform" only)')
    if scene.ocean.kind == "gyre":
        _refuse("ocean.kind", "gyre", 'SIMP\'s current is uniform ("rest" or "uniform")')
    if ice.floes:
        _refuse("ice.floes", f"{len(ice.floes)} floes", "SIMP places particles on a lattice (a region only)")
    if any(v != 0.0 for v in ice.velocity):
        _refuse("ice.velocity", list(ice.velocity), "SIMP starts at rest ([0, 0] only)")
    if ice.thickness_amplitude != 0.0:
        _refuse("ice.thickness_amplitude", ice.thickness_amplitude, "SIMP starts uniform (0 only)")
    if scene.domain.periodic_y is not None:
        _refuse("domain.periodic_y", scene.domain.periodic_y, "SIMP's domain is not periodic")
    coasts = scene.coasts
    for c in coasts:
        if c.boundary != "free_slip":
            _refuse("coast.boundary", c.boundary, 'SIMP\'s walls push normally only ("free_slip" only)')

    d = ice.spacing
    sites = scene.particle_sites()
    if scene.n_dropped:
        _refuse(
            "ice.region",
            f"{scene.n_dropped} sites dropped by the coast",
            "SIMP keeps every site of its mask: the region must stay Delta/2 off the coast",
        )
    x0, y1 = float(sites[:, 0].min()), float(sites[:, 1].max())
    ix = np.rint((sites[:, 0] - x0) / d).astype(int)
    iy = np.rint((y1 - sites[:, 1]) / d).astype(int)
    grid = np.zeros((ix.max() + 1, iy.max() + 1), dtype=int)
    grid[ix, iy] = 1

    # The land mask on the same lattice over the coasts' extent (as SIMP's own mask ends where its
    # walls do), one cell wider on a side that a wall runs along with its land outside, to hold
    # the land behind it (a wall along the side with its land inside, as nares_marquis's land's
    # end at y = -90 km, needs no row beyond it).
    verts = np.vstack([sites] + [np.asarray(c.points, dtype=float) for c in coasts])
    segs = [(a, b, c) for c in coasts for a, b in _segments(c)]

    def along(axis: int, value: float, outward: float) -> bool:
        for a, b, c in segs:
            if a[axis] == b[axis] and abs(a[axis] - value) < 1e-6 * d:
                mid = 0.5 * (np.asarray(a, dtype=float) + np.asarray(b, dtype=float))
                mid[axis] += outward * 0.5 * d
                if _land(c, mid[:1], mid[1:]).any():
                    return True
        return False

    xmin, ymin = verts.min(axis=0)
    xmax, ymax = verts.max(axis=0)
    k_w = math.floor((xmin - x0) / d + 0.5 + 1e-9) - along(0, xmin, -1.0)
    k_e = math.ceil((xmax - x0) / d - 0.5 - 1e-9) + along(0, xmax, 1.0)
    k_n = math.ceil((ymax - y1) / d - 0.5 - 1e-9) + along(1, ymax, 1.0)
    k_s = math.ceil((y1 - ymin) / d - 0.5 - 1e-9) + along(1, ymin, -1.0)
    lo_x, hi_y = x0 + k_w * d, y1 + k_n * d
    cx = lo_x + np.arange(k_e - k_w + 1) * d
    cy = hi_y - np.arange(k_n + k_s + 1) * d
    gx, gy = np.meshgrid(cx, cy, indexing="ij")
    water = np.ones(gx.shape, dtype=bool)
    for c in coasts:
        water &= ~_land(c, gx.ravel(), gy.ravel()).reshape(gx.shape)
    for c in coasts:
        _check_on_edges(c, lo_x, hi_y, d)

    U_a, V_a = (scene.wind.U, scene.wind.V) if scene.wind.speed else (0.0, 0.0)
    U_w, V_w = (scene.ocean.u, scene.ocean.v) if scene.ocean.kind == "uniform" else (0.0, 0.0)
    constants = {
        "P_star": rh.P_star,
        "c_eos": rh.C_strength,
        "T_star": rh.k_t * rh.P_star,
        "S_star": (1 + rh.k_t) * rh.P_star / (2 * rh.e),
        "delta_min": rh.delta_min,
        "rho_ice": ph.rho,
        "rho_air": ph.rho_a,
        "rho_water": ph.rho_w,
        "c_wind": ph.C_da,
        "c_water": ph.C_dw,
    }
    return Settings(
        resolution=d,
        x_mingeom=x0,
        y_maxgeom=y1,
        map=grid,
        bx_mingeom=lo_x,
        by_maxgeom=hi_y,
        bmap=water.astype(int),
        constants=constants,
        wind=(U_a, V_a),
        current=(U_w, V_w),
        A0=ice.concentration,
        h0=ice.concentration * ph.h_ice,
    )


def _land(coast, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Cell centres on the coast's land side, as the scene's own coast geometry tells it: the mask
    spans the coasts' extent only (one row or column more where a wall runs along a side with its
    land outside), so no cell lies past an open end, and SIMP puts no wall across one."""
    return coast.geometry.signed_distance(x, y) < 0


def _segments(coast) -> list:
    """The coast's segments as pairs of vertices (a closed coast's last joins its first)."""
    pts = [tuple(map(float, p)) for p in coast.points]
    return list(zip(pts[:-1], pts[1:])) + ([(pts[-1], pts[0])] if coast.closed else [])


def _check_on_edges(coast, lo_x: float, hi_y: float, d: float) -> None:
    """SIMP's walls run along its cells' edges: every coast segment axis-aligned on an edge."""
    for (ax, ay), (bx, by) in _segments(coast):
        fx = (ax - lo_x) / d - 0.5
        fy = (hi_y - ay) / d - 0.5
        vertical, horizontal = ax == bx, ay == by
        on = (vertical and abs(fx - round(fx)) < 1e-6) or (horizontal and abs(fy - round(fy)) < 1e-6)
        if not on:
            _refuse(
                "coast.points",
                [[ax, ay], [bx, by]],
                "SIMP's walls follow its mask's cell edges: segments along x or y, half a spacing from the sites",
            )


# -- the patched sources -------------------------------------------------------------------------


def _set(text: str, name: str, value: str, source: str) -> str:
    """Replace the value of Fortran parameter ``name`` (one ``name = value`` ending in ``, &``, a
    closing parenthesis or the end of the line); refuse a source where it is not found once."""
    pattern = re.compile(rf"(?im)(\b{re.escape(name)}\s*=\s*)(.+?)(\s*,\s*&|\s*\)\s*$|\s*$)")
    found = pattern.findall(text)
    if len(found) != 1:
        raise SimpError(f"{source}: {name} = ... found {len(found)} times, expected once (SIMP {COMMIT[:7]})")
    return pattern.sub(lambda m: m.group(1) + value + m.group(3), text, count=1)


def _f(v: float) -> str:
    """A Fortran double-precision literal."""
    return repr(float(v)).replace("e", "D") if "e" in repr(float(v)) else f"{float(v)!r}D0"


def _mask(name: str, arr: np.ndarray, nx: str, ny: str) -> str:
    """``name`` as a Fortran parameter array (column-major: x fastest, one y row a line)."""
    rows = [",".join(str(int(v)) for v in arr[:, j]) for j in range(arr.shape[1])]
    body = ", &\n    ".join(rows)
    return (
        f"    INTEGER, dimension({nx}, {ny}) :: {name}\n"
        f"    parameter ( {name} = reshape((/ &\n    {body} &\n    /), (/{nx},{ny}/)))\n"
    )


def _limits(x_min: float, y_max: float, nx: int, ny: int, d: float, prefix: str = "") -> str:
    """The ``parameter`` line of a mask's cell-centre limits (SIMP's ``x_maxgeom`` ... names)."""
    p = prefix
    return (
        f"    parameter ( {p}x_maxgeom = {_f(x_min + (nx - 1) * d)}, {p}x_mingeom = {_f(x_min)}, &\n"
        f"                {p}y_maxgeom = {_f(y_max)}, {p}y_mingeom = {_f(y_max - (ny - 1) * d)}, &\n"
    )


def _domain_f90(s: Settings) -> str:
    nx, ny = s.map.shape
    return (
        "! Written by broken-ice's simp_peer: the ice mask of one scene, a cell per lattice site.\n"
        "module domain\n    implicit none\n"
        "    double precision x_maxgeom, x_mingeom, y_maxgeom, y_mingeom, map_resolution\n"
        + _limits(s.x_mingeom, s.y_maxgeom, nx, ny, s.resolution)
        + f"                map_resolution = {_f(s.resolution)})\n"
        f"    INTEGER :: x_numcell, y_numcell\n    parameter ( x_numcell = {nx}, y_numcell = {ny})\n"
        + _mask("map", s.map, "x_numcell", "y_numcell")
        + "end module domain\n"
    )


def _boundary_domain_f90(s: Settings) -> str:
    nx, ny = s.bmap.shape
    return (
        "! Written by broken-ice's simp_peer: the land mask of one scene on the ice's lattice.\n"
        "module boundary_domain\n    use domain\n    implicit none\n"
        f"    INTEGER :: bx_numcell, by_numcell, map_factor\n"
        f"    parameter ( bx_numcell = {nx}, by_numcell = {ny}, map_factor = 1)\n"
        "    double precision bx_maxgeom, bx_mingeom, by_maxgeom, by_mingeom, bmap_resolution\n"
        + _limits(s.bx_mingeom, s.by_maxgeom, nx, ny, s.resolution, "b")
        + f"                bmap_resolution = {_f(s.resolution)})\n"
        + _mask("bmap", s.bmap, "bx_numcell", "by_numcell")
        + "end module boundary_domain\n"
    )


def write_sources(
    root: Path,
    build: Path,
    s: Settings | None,
    *,
    t_end: float,
    save_step: float,
    print_step: int = 1,
    int_stat: bool = False,
) -> Path:
    """Copy ``root/fortran/src`` to ``build/src`` and patch it: the scene's settings ``s`` (None:
    SIMP's own shipped experiment, only its run time, output and print steps changed)."""
    src = build / "src"
    if src.exists():
        shutil.rmtree(src)
    shutil.copytree(root / "fortran" / "src", src, ignore=shutil.ignore_patterns("*.mod", "*.o"))

    def patch(rel: str, changes: dict[str, str]) -> None:
        p = src / rel
        text = p.read_text()
        for name, value in changes.items():
            text = _set(text, name, value, rel)
        p.write_text(text)

    g = {
        "integration_time": _f(t_end),
        "save_step": _f(save_step),
        "print_step": str(int(print_step)),
        "int_stat": ".TRUE." if int_stat else ".FALSE.",
    }
    if s is not None:
        g |= {"resolution": _f(s.resolution), "boundary_friction": ".FALSE."}
        n = int(s.map.sum())
        g |= {"maxn": str(max(80000, n)), "maxnb": str(max(5000, 4 * int(s.bmap.size)))}
    patch("modules/globals.f90", g)
    # the state at the end is always an output (SIMP saves only every save_step)
    ti = src / "integration" / "time_integration.f90"
    text, k = re.subn(
        r"(?m)^(\s*)ENDDO(\s*\n\s*!Print message of the time integration end)",
        r"\1ENDDO\n\1call output\2",
        ti.read_text(),
        count=1,
    )
    if k != 1:
        raise SimpError(f"integration/time_integration.f90: the end of the time loop not found (SIMP {COMMIT[:7]})")
    ti.write_text(text)
    main = src / "simp.f90"
    main.write_text(re.sub(r"(?m)^(\s*output_folder\s*=\s*)'[^']*'", rf"\1'{OUTPUT}'", main.read_text(), count=1))
    if s is None:
        return src
    patch("modules/data_variables.f90", {k: _f(v) for k, v in s.constants.items()})
    (src / "modules" / "domain.f90").write_text(_domain_f90(s))
    (src / "modules" / "boundary_domain.f90").write_text(_boundary_domain_f90(s))
    patch("ext_force/wind_forcing.f90", {"wind_field(1)": _f(s.wind[0]), "wind_field(2)": _f(s.wind[1])})
    patch(
        "ext_force/water_drag.f90",
        {"current_field(1)": _f(s.current[0]), "current_field(2)": _f(s.current[1])},
    )
    patch("in_out/initialize.f90", {"A(:ntotal)": _f(s.A0), "h(:ntotal)": _f(s.h0)})
    return src


def build(src: Path, build_dir: Path) -> Path:
    """Compile the patched sources with gfortran (:data:`FFLAGS`); the executable's path."""
    fc = gfortran()
    obj = build_dir / "obj"
    obj.mkdir(parents=True, exist_ok=True)
    cmds = [
        [fc, *FFLAGS, f"-J{obj}", "-c", str(src / "modules" / f"{m}.f90"), "-o", str(obj / f"{m}.o")] for m in MODULES
    ]
    others = sorted(f for folder in FOLDERS for f in (src / folder).glob("*.f90")) + [src / "simp.f90"]
    cmds += [[fc, *FFLAGS, f"-I{obj}", "-c", str(f), "-o", str(obj / f"{f.stem}.o")] for f in others]
    exe = build_dir / "simp.out"
    cmds.append(
        [
            fc,
            *FFLAGS,
            "-o",
            str(exe),
            *(str(obj / f"{m}.o") for m in MODULES),
            *(str(obj / f"{f.stem}.o") for f in others),
        ]
    )
    for cmd in cmds:
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise SimpError(f"gfortran failed on {Path(cmd[-3]).name}: {r.stderr.strip()[-2000:]}")
    return exe


# -- running it ----------------------------------------------------------------------------------


_LOG = re.compile(
    r"Current iteration number =\s*(\d+)\s+Current time \[h\] =\s*([-\d.Ee+]+)\s+"
    r"Current time step length \[s\] =\s*([-\d.Ee+]+)"
)


def parse_log(text: str) -> np.ndarray:
    """SIMP's progress lines as rows (iteration, time s, dt s), from its standard output."""
    rows = [(int(i), float(t) * 3600.0, float(dt)) for i, t, dt in _LOG.findall(text)]
    return np.array(rows, dtype=float).reshape(-1, 3)


@dataclass
class Execution:
    """One SIMP run: its run directory, log, wall and CPU times, and the progress it printed."""

    run_dir: Path
    log: str
    wall_s: float
    cpu_s: float
    returncode: int
    progress: np.ndarray  # (iteration, t s, dt s) rows
    threads: int
    build_s: float = 0.0

    t_end_s: float | None = None  # the time the run reached, when known from its last output

    @property
    def steps(self) -> int:
        """Steps taken: the last printed iteration's, plus those since at its step (exact when
        SIMP prints every step)."""
        if not len(self.progress):
            return 0
        it, t, dt = self.progress[-1]
        extra = round((self.t_end_s - t) / dt) if self.t_end_s is not None and dt > 0 else 1
        return int(it) + max(int(extra), 1)


def execute(exe: Path, run_dir: Path, *, threads: int = 1, nice: int = 10, timeout_s: float | None = None) -> Execution:
    """Run SIMP's executable in ``run_dir`` (it writes below ``$PWD/fortran/data``), on
    ``threads`` OpenMP threads at ``nice``; its wall and CPU time (user + system)."""
    (run_dir / "fortran" / "data").mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PWD=str(run_dir), OMP_NUM_THREADS=str(int(threads)))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    cmd = (["nice", "-n", str(int(nice))] if nice else []) + [str(exe)]
    with open(run_dir / "simp.log", "w") as log:
        try:
            r = subprocess.run(cmd, cwd=run_dir, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=timeout_s)
            code = r.returncode
        except subprocess.TimeoutExpired:
            code = -9
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    text = (run_dir / "simp.log").read_text(errors="replace")
    return Execution(run_dir, text, wall, cpu, code, parse_log(text), int(threads))


def read_outputs(out_dir: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """SIMP's appended outputs as (times s, {name: (outputs, particles)}) in SI units, SIMP's
    particle order: x, y (m), u, v (m s^-1), particle_mass (kg; not ``mass``, which names a grid
    cell's in our results), p_r (its replacement pressure, N m^-1),
    hsml (m), A, h (m), e11, e12, e22 (s^-1), s11, s12, s22 (N m^-1)."""
    other = np.loadtxt(out_dir / "particle_other.csv", delimiter=",", ndmin=2)
    t = other[:, 2] * 3600.0
    n = int(other[0, 0])
    mom = np.loadtxt(out_dir / "particle_momentum.csv", delimiter=",", ndmin=2)
    state = np.loadtxt(out_dir / "particle_state.csv", delimiter=",", ndmin=2)
    k = min(len(t), len(mom) // n, len(state) // n)
    mom = mom[: k * n].reshape(k, n, -1)
    state = state[: k * n].reshape(k, n, -1)
    f = {"x": mom[..., 1] * 1e3, "y": mom[..., 2] * 1e3, "u": mom[..., 3] / 100.0, "v": mom[..., 4] / 100.0}
    names = ("particle_mass", "p_r", "hsml", "A", "h", "e11", "e12", "e22", "s11", "s12", "s22")
    f |= {name: state[..., 1 + i] for i, name in enumerate(names)}
    return t[:k], f


def to_result(scene: scenes.Scene, s: Settings, t: np.ndarray, raw: dict, ex: Execution, commit: str | None):
    """SIMP's outputs as a :class:`comparisons.runner.RunResult` of ``scene`` (``method = "simp"``):
    columns in our initial particle order, the initial state prepended at t = 0, ``p`` the
    strength ``P* h exp(-C (1 - A))`` (SIMP's own replacement pressure is ``p_r``), ``rho`` the
    areal mass over the floe thickness as ours, ``area`` m / (rho_ice h)."""
    sites = scene.particle_sites()
    d = s.resolution
    key = {(int(round((x - s.x_mingeom) / d)), int(round((s.y_maxgeom - y) / d))): j for j, (x, y) in enumerate(sites)}
    # SIMP numbers the mask's cells y row by y row from the top, x fastest (initialize.f90:495-516)
    rows, cols = np.nonzero(s.map.T)
    simp_cells = list(zip(cols, rows))
    order = np.array([key[c] for c in simp_cells])  # SIMP's particle i is our particle order[i]
    inv = np.empty_like(order)
    inv[order] = np.arange(len(order))
    rh, ph = scene.rheology, scene.physics
    n = len(sites)
    m0 = ph.rho * s.h0 * d * d
    init = {
        "x": sites[:, 0],
        "y": sites[:, 1],
        "u": np.zeros(n),
        "v": np.zeros(n),
        "particle_mass": np.full(n, m0),
        "p_r": np.zeros(n),
        "hsml": np.full(n, 3.0 * d),
        "A": np.full(n, s.A0),
        "h": np.full(n, s.h0),
    }
    fields = {}
    for name, arr in raw.items():
        ours = arr[:, inv]
        first = init.get(name, np.zeros(n))
        fields[name] = np.vstack([first[None, :], ours])
    fields["p"] = rh.P_star * fields["h"] * np.exp(-rh.C_strength * (1.0 - fields["A"]))
    area = fields["particle_mass"] / (ph.rho * fields["h"])
    fields["rho"] = fields["particle_mass"] / area / ph.h_ice
    tt = np.concatenate([[0.0], t])
    ok = ex.returncode == 0 and np.all(np.isfinite(fields["x"]))
    reason = "" if ok else f"SIMP exited with status {ex.returncode}" + ("" if ex.returncode else ": non-finite output")
    params = {
        "peer": "simp",
        "commit": commit,
        "fflags": list(FFLAGS),
        "threads": ex.threads,
        **s.to_dict(),
    }
    diag = {
        "cpu_time_s": ex.cpu_s,
        "build_time_s": ex.build_s,
        "dt_first_s": float(ex.progress[0, 2]) if ex.steps else None,
        "dt_last_s": float(ex.progress[-1, 2]) if ex.steps else None,
        "progress": ex.progress.tolist(),
    }
    return runner.RunResult(
        scene=scene,
        method="simp",
        params=params,
        t=tt,
        fields=fields,
        area=area[0],
        status="ok" if ok else "failed",
        reason=reason,
        steps=ex.steps,
        wall_time_s=ex.wall_s,
        diagnostics=diag,
    )


def run(
    scene: scenes.Scene,
    t_end: float | None = None,
    *,
    path: str | os.PathLike | None = None,
    output_interval: float | None = None,
    threads: int = 1,
    nice: int = 10,
    work_dir: Path | None = None,
    timeout_s: float | None = None,
    keep: bool = False,
):
    """SIMP's run of ``scene`` to ``t_end`` (s; the scene's end by default), built from the checkout
    at ``path`` (or ``$BROKEN_ICE_SIMP``) in a temporary directory, outputs every
    ``output_interval`` (the scene's by default): a :class:`comparisons.runner.RunResult`."""
    root = checkout(path)
    gfortran()
    s = settings(scene)
    t_end = float(scene.time.t_end if t_end is None else t_end)
    save = float(scene.time.output_interval if output_interval is None else output_interval)
    tmp = Path(tempfile.mkdtemp(prefix="simp-", dir=work_dir))
    try:
        t0 = time.perf_counter()
        # SIMP prints three lines a printed step: every step for short runs, about 20000 in all
        dt0 = (
            s.constants["rho_ice"]
            * (3 * s.resolution) ** 2
            * s.constants["delta_min"]
            / (s.constants["P_star"] + s.constants["T_star"])
        )
        every = max(1, int(t_end / dt0 / 20000))
        src = write_sources(root, tmp, s, t_end=t_end, save_step=save, print_step=every)
        exe = build(src, tmp)
        build_s = time.perf_counter() - t0
        ex = execute(exe, tmp / "run", threads=threads, nice=nice, timeout_s=timeout_s)
        ex.build_s = build_s
        out = tmp / "run" / "fortran" / "data" / OUTPUT
        if not (out / "particle_other.csv").exists() or (out / "particle_other.csv").stat().st_size == 0:
            raise SimpError(f"SIMP wrote no output (exit status {ex.returncode}): {ex.log.strip()[-1500:]}")
        t, raw = read_outputs(out)
        ex.t_end_s = float(t[-1])
        return to_result(scene, s, t, raw, ex, commit_of(root))
    finally:
        if not keep:
            shutil.rmtree(tmp, ignore_errors=True)


def shipped(
    t_end: float,
    *,
    path: str | os.PathLike | None = None,
    threads: int = 1,
    nice: int = 10,
    print_step: int = 100,
    int_stat: bool = True,
    save_step: float = 3600.0,
    work_dir: Path | None = None,
    timeout_s: float | None = None,
) -> Execution:
    """SIMP's own shipped experiment (the arch of simp.f90), unchanged but for its run time
    ``t_end`` (s), its print step and ``int_stat`` (SIMP ships it on: interaction statistics
    printed every step) and its output interval ``save_step`` (s; SIMP's 1 h by default), for
    measuring its cost. Its outputs are left in the returned run_dir's
    parent, a temporary directory the caller removes."""
    root = checkout(path)
    tmp = Path(tempfile.mkdtemp(prefix="simp-shipped-", dir=work_dir))
    t0 = time.perf_counter()
    src = write_sources(root, tmp, None, t_end=t_end, save_step=save_step, print_step=print_step, int_stat=int_stat)
    exe = build(src, tmp)
    build_s = time.perf_counter() - t0
    ex = execute(exe, tmp / "run", threads=threads, nice=nice, timeout_s=timeout_s)
    ex.build_s = build_s
    return ex
