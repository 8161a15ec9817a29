"""The grid method's numerics: the ``[grid]`` section of a scene, validated and resolved.

Keys (defaults in brackets):

* ``dx`` [the scene's ice.spacing Delta]: cell size, m. Cells are square and aligned with the
  lower-left corner of the initial ice field, so a coast along x or y at a whole number of
  cells from it (both shipped coasts) runs along cell faces exactly.
* ``C`` [0.5]: advective Courant number: the step is at most ``C dx / max |u|`` over faces.
* ``dt_max`` [3600 s]: the largest step, for accuracy in time (the spin-up from rest takes
  ``rho h / (C_w cos b)``, 25 min, the inertial period is 12 h). Nothing else bounds the step:
  sound (Eq. 9), viscosity (Eq. 34), water drag and Coriolis are all implicit.
* ``eta_max`` [1e11 kg m^-1 s^-1], ``gamma`` [8e4 Pa], ``rho_max_over_rho0`` [1.1]: the SPH's
  Eq. 8 cap and Eq. 9 constants, same defaults (``sph/numerics.py`` says why).
* ``advection`` ["mc"]: the density's flux-form advection: ``"upwind"`` (first order), ``"mc"``
  or ``"superbee"`` (second order, flux-limited with the monotonised-central or superbee
  limiter).
* ``coast_bc`` ["coulomb"]: ``"coulomb"``, the tangential stress at the coast is ``mu`` times
  the normal stress against the sliding (the SPH walls' Eq. 26, ``mu = coast.mu``), or
  ``"no_slip"``, the usual Eulerian wall (tangential velocity zero at the coast).
* ``tol`` [1e-5 m/s], ``max_iter`` [60]: the nonlinear iteration of a step has converged when
  no face velocity changed by more than ``tol``; a step that has not after ``max_iter`` iterations
  is halved and solved again (``grid.solver``: at most 10 times, then the run stops as
  unstable), so every step taken converged. 1e-5 m/s is 1e-4 of the free drift; docs/grid.md
  shows what 1e-6 changes.
* ``margin`` ["auto"]: open sea kept around the initial ice, m; "auto" is 1.25 times the
  free-drift distance over t_end plus six cells, and in a scene of several coasts the box also
  reaches as far as the coasts do on each side the free drift points out of (downwind): pack
  squeezed into a channel is driven faster than free drift (the strait's channel took it to the
  edge of a free-drift box: docs/grid.md), and the coasts bound where channelled ice can go. A single coast is not followed (the shipped ones run on far beyond the ice, 1000 km for the
  corner). A margin below the free-drift distance plus three cells is refused: ice could reach
  the box edge. ``box`` [none]: ``[x0, x1, y0, y1]`` instead (m), checked
  the same way (a side may stop short where land fills the rest).
* ``max_speed`` [5 m/s]: faster ice stops the run as unstable.
* ``threads`` [0: all cores]: the threads of the mEVP kernel (``grid.mevp.solve``, the
  elliptical law), whose rows of cells run in parallel with the same bits on any count; grids
  of fewer than ``PARALLEL_MIN_CELLS`` cells run it on one (three thread barriers an iteration
  cost more than the rows save there, and far more when other processes hold the cores). Every
  other kernel is serial and SuperLU runs on one thread, so no result depends on it.
* ``solver`` ["picard"]: the step's nonlinear solve, ``"picard"`` (``grid.implicit``: sparse LU
  solves, the step halved until it converges) or ``"mevp"`` (the modified EVP of Bouillon et al.
  2013 and Kimmritz et al. 2015, ``grid.mevp``: a fixed number of explicit pseudo-time
  iterations, one compiled kernel per step), for both laws. ``mevp_alpha`` [300] in [1, 1e8] and
  ``mevp_beta`` [300] in (0, 1e8]: CICE's ``arlx``, ``brlx`` for its revised EVP
  (ice_init.F90:422-424); ``mevp_iterations`` [500]: more than alpha, as Kimmritz et al. ask
  (veris: 400 at alpha = beta = 500). Set-up warns when ``alpha beta`` is below Kimmritz et al.'s
  ``gamma = c zeta_max dt / (m dx^2)`` (``MEVP_C_GRID``; the elliptical law's, from the scene).

Choices and why (docs/grid.md has the measurements):

* Arakawa C grid: u on the west/east faces, v on the south/north faces, rho, P and the normal
  stresses at cell centres, the shear stress at corners. Normal velocity zero at the coast and
  the flux-form mass advection are native to faces, and a C grid has no checkerboard pressure
  mode (a B grid, like the SPH lattice, does: the centred gradient of P at its nodes does not
  see ``(-1)^(i+j)``; see docs/sph.md on the SPH's odd-even columns).
* Momentum advection dropped, as in CICE and the MITgcm sea-ice package: ``(v.grad)v / (f v)``
  is the Rossby number ``U / (f L)``, 0.01 for the 0.17 m/s free drift over 100 km.
* Fully implicit (backward Euler) step: ``grid.implicit``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from scenes import Scene, SceneError, free_drift_velocity
from scenes.errors import check_keys, choice, integer, number

#: grids with fewer cells run the mEVP kernel on one thread (docs/grid.md, the cost of mehlmann_box)
PARALLEL_MIN_CELLS = 2048

KEYS = (
    "dx",
    "C",
    "dt_max",
    "eta_max",
    "gamma",
    "rho_max_over_rho0",
    "advection",
    "coast_bc",
    "tol",
    "max_iter",
    "margin",
    "box",
    "max_speed",
    "threads",
    "solver",
    "mevp_alpha",
    "mevp_beta",
    "mevp_iterations",
)
ADVECTION = ("upwind", "mc", "superbee")
COAST_BC = ("coulomb", "no_slip")
SOLVERS = ("picard", "mevp")
#: mEVP's defaults: alpha = beta = 300 are CICE's for its revised (Bouillon et al. 2013) EVP
#: (``arlx``, ``brlx``, ice_init.F90:422-424); 500 iterations, more than alpha as Kimmritz et al.
#: (2015) ask (the iteration's memory is ``(1 - 1/alpha)^p``; veris takes 400 at alpha = 500)
MEVP_ALPHA, MEVP_BETA, MEVP_ITERATIONS = 300.0, 300.0, 500
#: the constant c of Kimmritz et al.'s (2015) bound ``gamma = c zeta dt / (m dx^2)`` on our C
#: grid: the spectral radius of ``dt M^-1`` times the discrete viscous operator at zeta_max,
#: times ``m dx^2 / (zeta_max dt)`` (measured on the Picard rows: docs/grid.md)
MEVP_C_GRID = 9.9
MARGIN_FACTOR = 1.25
#: cells added to the free-drift distance: the edge's numerical spread and the box-edge check
MARGIN_CELLS = 3


@dataclass(frozen=True)
class GridNumerics:
    """Resolved grid numerics (SI units).

    Attributes
    ----------
    dx : float
        Cell size, m.
    x0, y0 : float
        Lower-left corner of the box, m.
    nx, ny : int
        Cells in x and y (in y the period, when the scene is periodic).
    periodic : bool
        Periodic in y.
    free_drift_speed : float
        Speed of the pack's free drift (rho = rho_0), m s^-1, which sizes the box.
    """

    dx: float
    C: float
    dt_max: float
    eta_max: float
    gamma: float
    rho_0: float
    rho_max: float
    advection: str
    coast_bc: str
    mu: float
    tol: float
    max_iter: int
    margin: float
    x0: float
    y0: float
    nx: int
    ny: int
    periodic: bool
    free_drift_speed: float
    max_speed: float
    threads: int
    solver: str = "picard"
    mevp_alpha: float = MEVP_ALPHA
    mevp_beta: float = MEVP_BETA
    mevp_iterations: int = MEVP_ITERATIONS

    @classmethod
    def from_scene(cls, scene: Scene, table: Mapping | None = None) -> GridNumerics:
        table = scene.numerics("grid") if table is None else dict(table)
        check_keys(table, set(KEYS), "grid")
        dx = number(table.get("dx", scene.ice.spacing), "grid.dx", lo=0, lo_open=True, hi=1e7, unit="m")
        rho_0 = scene.rho_pack
        if paper_forcing(scene):
            mass = rho_0 * scene.physics.h_ice
            ufd, vfd = free_drift_velocity(scene.physics, scene.wind, mass_per_area=mass)
            speed = math.hypot(ufd, vfd) if math.isfinite(ufd) else 0.0
        else:
            ufd = vfd = math.nan
            speed = _drift_bound(scene)
        speed = max(speed, _initial_speed(scene))
        reach = speed * scene.time.t_end
        x0, x1, y0, y1 = scene.ice.bounds()
        if "margin" in table and "box" in table:
            raise SceneError("grid.box", table["box"], "give grid.margin or grid.box, not both")
        margin = table.get("margin", "auto")
        need = reach + MARGIN_CELLS * dx
        if margin == "auto":
            margin = MARGIN_FACTOR * reach + 2 * MARGIN_CELLS * dx
        else:
            margin = number(margin, "grid.margin", lo=0, unit="m")
            if margin < need:
                raise SceneError(
                    "grid.margin",
                    margin,
                    f"must be at least the free-drift distance over time.t_end plus {MARGIN_CELLS} cells, "
                    f"{need:.6g} m ({speed:.4g} m/s for {scene.time.t_end:g} s, dx = {dx:g} m), "
                    "or ice could reach the box edge",
                )
        periodic = scene.domain.periodic_y is not None
        # The lattice is anchored at the ice's lower-left corner (in y at domain.y0 when periodic).
        ax, ay = x0, (scene.domain.y0 if periodic else y0)
        if "box" in table:
            bx0, bx1, by0, by1 = _box(table["box"])
            _check_box(scene, (bx0, bx1, by0, by1), (x0 - need, x1 + need, y0 - need, y1 + need), need, speed)
        else:
            bx0, bx1, by0, by1 = x0 - margin, x1 + margin, y0 - margin, y1 + margin
            if table.get("margin", "auto") == "auto" and len(scene.coasts) > 1 and math.isfinite(ufd):
                bx0, bx1, by0, by1 = _downwind_coasts(scene, (bx0, bx1, by0, by1), (ufd, vfd))
        if "box" not in table:
            bx0, bx1, by0, by1 = _basin(scene, (bx0, bx1, by0, by1))
        i_lo = math.floor((bx0 - ax) / dx + 1e-9)
        i_hi = math.ceil((bx1 - ax) / dx - 1e-9)
        nx = i_hi - i_lo
        if periodic:
            period = scene.domain.periodic_y
            ny = round(period / dx)
            if ny < 1 or abs(ny * dx - period) > 1e-9 * period:
                raise SceneError(
                    "grid.dx",
                    dx,
                    f"must divide the period domain.periodic_y = {period:g} m into a whole number of cells",
                )
            gy0 = ay
        else:
            j_lo = math.floor((by0 - ay) / dx + 1e-9)
            j_hi = math.ceil((by1 - ay) / dx - 1e-9)
            ny = j_hi - j_lo
            gy0 = ay + j_lo * dx
        if nx * ny > 4_000_000:
            raise SceneError(
                "grid.dx",
                dx,
                f"gives {nx} x {ny} cells; more than 4e6 (use a larger grid.dx or a smaller box)",
            )
        mu = scene.coast.mu if scene.coast is not None else 0.0
        # The scene's coast law (``coast.boundary``): "friction" is today's Coulomb wall (or
        # grid.coast_bc's no-slip), "no_slip" the no-slip wall, "free_slip" the C grid's wall
        # without tangential stress (for the Coulomb law's kernels: mu = 0)
        boundary = coast_boundary(scene)
        coast_bc = choice(table.get("coast_bc", "coulomb"), "grid.coast_bc", COAST_BC)
        if boundary != "friction":
            if "coast_bc" in table and coast_bc != ("no_slip" if boundary == "no_slip" else "coulomb"):
                raise SceneError(
                    "grid.coast_bc",
                    table["coast_bc"],
                    f"contradicts coast.boundary = {boundary!r} (leave grid.coast_bc out: the scene's law is used)",
                )
            coast_bc = "no_slip" if boundary == "no_slip" else "coulomb"
            if boundary == "free_slip":
                mu = 0.0
        return cls(
            dx=dx,
            C=number(table.get("C", 0.5), "grid.C", lo=0, lo_open=True, hi=1.0),
            dt_max=number(table.get("dt_max", 3600.0), "grid.dt_max", lo=0, lo_open=True, hi=1e6, unit="s"),
            eta_max=number(
                table.get("eta_max", 1e11), "grid.eta_max", lo=0, lo_open=True, hi=1e20, unit="kg m^-1 s^-1"
            ),
            gamma=number(table.get("gamma", 8.0e4), "grid.gamma", lo=0, lo_open=True, hi=1e12, unit="Pa"),
            rho_0=rho_0,
            rho_max=number(table.get("rho_max_over_rho0", 1.1), "grid.rho_max_over_rho0", lo=1.0, lo_open=True, hi=10.0)
            * rho_0,
            advection=choice(table.get("advection", "mc"), "grid.advection", ADVECTION),
            coast_bc=coast_bc,
            mu=mu,
            tol=number(table.get("tol", 1e-5), "grid.tol", lo=0, lo_open=True, hi=1.0, unit="m s^-1"),
            max_iter=integer(table.get("max_iter", 60), "grid.max_iter", lo=1, hi=100_000),
            margin=float(margin),
            x0=ax + i_lo * dx,
            y0=gy0,
            nx=nx,
            ny=ny,
            periodic=periodic,
            free_drift_speed=speed,
            max_speed=number(table.get("max_speed", 5.0), "grid.max_speed", lo=0, lo_open=True, hi=1e4, unit="m s^-1"),
            threads=integer(table.get("threads", 0), "grid.threads", lo=0, hi=1024),
            solver=choice(table.get("solver", "picard"), "grid.solver", SOLVERS),
            mevp_alpha=number(table.get("mevp_alpha", MEVP_ALPHA), "grid.mevp_alpha", lo=1.0, hi=1e8),
            mevp_beta=number(table.get("mevp_beta", MEVP_BETA), "grid.mevp_beta", lo=0, lo_open=True, hi=1e8),
            mevp_iterations=integer(
                table.get("mevp_iterations", MEVP_ITERATIONS), "grid.mevp_iterations", lo=1, hi=1_000_000
            ),
        )

    def to_dict(self) -> dict:
        return asdict(self)


#: Peak RSS per cell of the box, B, rounded up from the largest straight coast measured (SuperLU's
#: factors grow faster than the cells; docs/grid.md, "Where the code's numbers come from").
BYTES_PER_CELL = 7000.0
#: Wall time per ice cell and per step of the planned size (``min(dt_max, C dx / free drift)``),
#: s, from the jammed corner, whose steps the controller halves (docs/grid.md, same section): the
#: cost is the sparse LU of the ice's faces, about 20 per step, and the empty cells of the box cost
#: nearly nothing, so the ice cells and the planned steps are what it scales with.
SECONDS_PER_ICE_CELL_STEP = 6.0e-3
#: mEVP's wall time per cell of the box and per iteration, s: its loops visit every cell, so the
#: box's cells times the iterations price a step (measured on mehlmann_box and rounded up for the
#: shared machine: docs/grid.md, "Where the code's numbers come from")
SECONDS_PER_CELL_ITERATION = 6e-8
#: more cells than this and GridNumerics refuses the box
MAX_CELLS = 4_000_000
#: fields recorded per cell at each output (``Simulation.fields``: x y u v rho p eta mass area)
FIELDS = 9


def estimate(scene: Scene, numerics: Mapping | None = None) -> dict:
    """What a grid run of ``scene`` asks of the machine, for ``comparisons.budget``, before any
    array is built: the cells of the box (every one is held and recorded), their memory, the
    steps of the planned size to ``time.t_end`` and their wall time, which follows the ice cells
    (their faces are the unknowns of each step's sparse solves).

    A lower bound of the cells, the ice's own bounding box, is counted first, so a slip such as
    ``grid.dx = 7.1`` (metres for kilometres) is estimated without resolving the box."""
    table = scene.numerics("grid") if numerics is None else dict(numerics)
    dx = number(table.get("dx", scene.ice.spacing), "grid.dx", lo=0, lo_open=True, hi=1e7, unit="m")
    x0, x1, y0, y1 = scene.ice.bounds()
    cells = math.ceil((x1 - x0) / dx) * math.ceil((y1 - y0) / dx)
    dt = number(table.get("dt_max", 3600.0), "grid.dt_max", lo=0, lo_open=True, hi=1e6, unit="s")
    if cells <= MAX_CELLS:
        num = GridNumerics.from_scene(scene, table)
        cells = num.nx * num.ny
        if num.free_drift_speed > 0:
            dt = min(num.dt_max, num.C * num.dx / num.free_drift_speed)
    ice_cells = max(1, math.ceil(scene.ice.area() / (dx * dx)))
    steps = math.ceil(scene.time.t_end / dt)
    if table.get("solver", "picard") == "mevp":
        iterations = integer(table.get("mevp_iterations", MEVP_ITERATIONS), "grid.mevp_iterations", lo=1, hi=1_000_000)
        seconds = steps * cells * iterations * SECONDS_PER_CELL_ITERATION
    else:
        seconds = steps * min(ice_cells, cells) * SECONDS_PER_ICE_CELL_STEP
    return {
        "count": cells,
        "what": "cells",
        "bytes": cells * BYTES_PER_CELL,
        "steps": float(steps),
        "seconds": seconds,
        "lengths": {"grid.dx": dx},
        "fields": FIELDS,
    }


def paper_forcing(scene: Scene) -> bool:
    """Whether the scene is forced as the paper's are: linear drag, a uniform wind, water at rest."""
    ocean = getattr(scene, "ocean", None)
    return (
        not getattr(scene.physics, "quadratic", False)
        and getattr(scene.wind, "uniform", True)
        and (ocean is None or ocean.at_rest)
    )


def _drift_bound(scene: Scene) -> float:
    """A bound of the free drift under the field's forcing (quadratic drag, a wind field, a
    current), m/s, for the box: the drift without Coriolis (which only turns and slows it) under
    the strongest wind, ``sqrt(rho_a C_da / (rho_w C_dw)) |U_a|`` or ``C_a |U_a| / C_w``, plus
    the fastest current over the ice."""
    phys, wind = scene.physics, scene.wind
    if getattr(phys, "quadratic", False):
        speed = math.sqrt(phys.rho_a * phys.C_da / (phys.rho_w * phys.C_dw)) * wind.speed
    else:
        speed = phys.C_a * wind.speed / phys.C_w
    ocean = getattr(scene, "ocean", None)
    if ocean is not None and not ocean.at_rest:
        speed += ocean.max_speed(scene.ice.bounds())
    return speed


def _basin(scene: Scene, box) -> tuple[float, float, float, float]:
    """The box cut to a closed coast's extent when the coast encloses the sea (a basin: land
    all round it), so the box holds no land ring of the free-drift margin."""
    coast = scene.coast
    if coast is None or len(scene.coasts) != 1 or not getattr(coast, "closed", False):
        return box
    pts = np.asarray(coast.points, dtype=float)
    x0, x1 = float(pts[:, 0].min()), float(pts[:, 0].max())
    y0, y1 = float(pts[:, 1].min()), float(pts[:, 1].max())
    d = 0.01 * max(x1 - x0, y1 - y0)
    px = np.array([x0 - d, x1 + d, x0 - d, x1 + d])
    py = np.array([y0 - d, y0 - d, y1 + d, y1 + d])
    if np.any(coast.geometry.signed_distance(px, py) > 0):
        return box  # sea outside the coast: an island
    bx0, bx1, by0, by1 = box
    return max(bx0, x0), min(bx1, x1), max(by0, y0), min(by1, y1)


def coast_boundary(scene: Scene) -> str:
    """The scene's coast law, ``coast.boundary``: "friction" (today's, the default), "no_slip"
    or "free_slip"; "friction" for a scene without a coast or from before the key."""
    if scene.coast is None:
        return "friction"
    return getattr(scene.coast, "boundary", "friction")


def _downwind_coasts(scene: Scene, box, drift) -> tuple[float, float, float, float]:
    """``box`` grown, on each side the free drift ``drift`` (m/s) points out of, to the coasts'
    extent there (a channel's end): where several coasts channel the pack, it can outrun free drift."""
    pts = np.array([p for c in scene.coasts for p in c.points], dtype=float)
    bx0, bx1, by0, by1 = box
    u, v = drift
    if u < 0:
        bx0 = min(bx0, float(pts[:, 0].min()))
    if u > 0:
        bx1 = max(bx1, float(pts[:, 0].max()))
    if v < 0:
        by0 = min(by0, float(pts[:, 1].min()))
    if v > 0:
        by1 = max(by1, float(pts[:, 1].max()))
    return bx0, bx1, by0, by1


def _initial_speed(scene: Scene) -> float:
    vel = scene.particle_velocities()
    return float(np.max(np.hypot(vel[:, 0], vel[:, 1]))) if len(vel) else 0.0


def _box(value) -> tuple[float, float, float, float]:
    if not isinstance(value, list) or len(value) != 4:
        raise SceneError("grid.box", value, "must be [x0, x1, y0, y1] in m")
    vals = [number(v, f"grid.box[{k}]", unit="m") for k, v in enumerate(value)]
    if not (vals[1] > vals[0] and vals[3] > vals[2]):
        raise SceneError("grid.box", value, "must be [x0, x1, y0, y1] with x1 > x0 and y1 > y0 (m)")
    return tuple(vals)


def _check_box(scene: Scene, box, need, reach: float, speed: float) -> None:
    """Refuse a box that leaves sea within the free-drift distance of the ice outside it."""
    bx0, bx1, by0, by1 = box
    nx0, nx1, ny0, ny1 = need
    if scene.domain.periodic_y is not None:
        by0, by1, ny0, ny1 = ny0, ny1, ny0, ny1  # y is the period, not the box
    step = max(scene.ice.spacing / 4, 1.0)
    strips = [(nx0, bx0, ny0, ny1), (bx1, nx1, ny0, ny1), (nx0, nx1, ny0, by0), (nx0, nx1, by1, ny1)]
    for xa, xb, ya, yb in strips:
        if xb <= xa or yb <= ya:
            continue
        gx, gy = np.meshgrid(np.arange(xa, xb + step, step), np.arange(ya, yb + step, step))
        sea = np.ones(gx.shape, dtype=bool)
        if scene.coast is not None:
            sea = scene.coast.geometry.signed_distance(gx.ravel(), gy.ravel()).reshape(gx.shape) > 0
        if sea.any():
            k = np.argmax(sea.ravel())
            raise SceneError(
                "grid.box",
                list(box),
                f"too small: sea at ({gx.ravel()[k]:.6g}, {gy.ravel()[k]:.6g}) m lies within the "
                f"free-drift distance {reach:.6g} m ({speed:.4g} m/s over time.t_end) of the ice "
                f"but outside the box; it must contain [{nx0:.6g}, {nx1:.6g}] x [{ny0:.6g}, {ny1:.6g}] m "
                "where that is sea",
            )
