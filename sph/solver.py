"""The SPH method: holds the particle state, validates numerics, calls the compiled loop.

Particles start on the scene's lattice with mass ``m = rho_0 Delta^2`` per unit thickness
(2D density in kg m^-3) and density ``rho_0 = rho * concentration``. The solver keeps them
sorted by cell internally; every output is returned in the initial particle order.
"""

from __future__ import annotations

import contextlib
import math

import numba
import numpy as np

import scenes

from . import elliptical, forcing, implicit, implicit_direct, implicit_operator, kernels, neighbours, stepping
from . import numerics as _numerics
from .numerics import PARALLEL_MIN_PARTICLES, SPHNumerics
from .stepping import Params

SKIN_FRACTION = 0.05  # of the cut-off radius: re-sort when a particle moved half of it

_WHY = {
    stepping.CODE_NAN: "a non-finite position, velocity, density or acceleration",
    stepping.CODE_RHO_MAX: "the density reached rho_max",
    stepping.CODE_CROSSED: "a particle crossed the coast",
    stepping.CODE_SPEED: "a speed above sph.max_speed",
    stepping.CODE_DT_MIN: "the adaptive step fell below sph.auto_dt_min",
    stepping.CODE_GRID: "the particles spread over an unreasonably large area",
    stepping.CODE_SOLVE: "the implicit solve did not converge",
}

#: the elliptical run's rho_max (``Params.rho_max``), in units of rho_0: the ice thickened a
#: thousandfold by convergence stops the run (there is no equation of state to bound it)
ELLIPTICAL_RHO_MAX = 1000.0


def field_setup(scene: scenes.Scene) -> dict:
    """What a scene asks of the field's physics (issue 25), read with today's defaults where the
    scene has no such section: the rheology, the drag, the wind and the ocean as ``Params``
    fields, and the coast boundary's wall friction ``mu``. Raises ``SceneError`` for a coast
    boundary SPH cannot model."""
    phys, wind = scene.physics, scene.wind
    rh = getattr(scene, "rheology", None)
    ell = rh is not None and rh.kind == "elliptical"
    quadratic = getattr(phys, "drag", "linear") == "quadratic"
    vortex = getattr(wind, "kind", "uniform") == "vortex"
    ocean = getattr(scene, "ocean", None)
    ocean_kind = {None: forcing.OCEAN_REST, "rest": forcing.OCEAN_REST, "uniform": forcing.OCEAN_UNIFORM,
                  "gyre": forcing.OCEAN_GYRE}[getattr(ocean, "kind", None)]
    d = dict(
        elliptical=ell, field_forcing=ell or quadratic or vortex or ocean_kind != forcing.OCEAN_REST,
        rho_i=phys.rho, P_star=rh.P_star if ell else 0.0, C_strength=rh.C_strength if ell else 0.0,
        inv_e2=1.0 / rh.e**2 if ell else 0.0, k_t=rh.k_t if ell else 0.0,
        ell_delta_min=rh.delta_min if ell else 0.0, ell_delta_min_x=rh.delta_min if ell else 0.0,
        ell_reg=elliptical.REGULARISATIONS.index(getattr(rh, "regularisation", "max")) if ell else 0,
        dt_visc=math.inf, quadratic=quadratic, C_a=phys.C_a if not quadratic else 0.0,
        C_w=phys.C_w if not quadratic else 0.0,
        rho_a_C_da=phys.rho_a * phys.C_da if quadratic else 0.0,
        rho_w_C_dw=phys.rho_w * phys.C_dw if quadratic else 0.0,
        cos_a=math.cos(phys.alpha), sin_a=math.sin(phys.alpha), wind_vortex=vortex,
        wind_u=0.0 if vortex else wind.U, wind_v=0.0 if vortex else wind.V,
        vortex_peak=0.0, vortex_radius=1.0, vortex_cx=0.0, vortex_cy=0.0, vortex_cu=0.0, vortex_cv=0.0,
        vortex_cos=1.0, vortex_sin=0.0, ocean_kind=ocean_kind, ocean_u=0.0, ocean_v=0.0, gyre_cx=0.0, gyre_cy=0.0,
        gyre_radius=1.0, gyre_speed=0.0, gyre_sign=1.0, tilt=getattr(ocean, "tilt", "geostrophic") == "geostrophic",
    )
    if vortex:
        conv = math.radians(wind.convergence_deg)
        d.update(vortex_peak=wind.speed, vortex_radius=wind.radius, vortex_cx=wind.center[0],
                 vortex_cy=wind.center[1], vortex_cu=wind.center_velocity[0], vortex_cv=wind.center_velocity[1],
                 vortex_cos=math.cos(conv), vortex_sin=math.sin(conv))
    if ocean_kind == forcing.OCEAN_UNIFORM:
        d.update(ocean_u=ocean.u, ocean_v=ocean.v)
    elif ocean_kind == forcing.OCEAN_GYRE:
        d.update(gyre_cx=ocean.center[0], gyre_cy=ocean.center[1], gyre_radius=ocean.radius, gyre_speed=ocean.speed,
                 gyre_sign=1.0 if ocean.sense == "counterclockwise" else -1.0)
    mu = 0.0
    if scene.coast is not None:
        boundary = getattr(scene.coast, "boundary", "friction")
        if boundary == "no_slip":
            raise scenes.SceneError(
                "coast.boundary", boundary,
                'SPH models "friction" (Eq. 26 with coast.mu) and "free_slip" (mu = 0); a no-slip wall would '
                "need wall particles carrying the ice's stress, which this SPH does not have")
        mu = 0.0 if boundary == "free_slip" else scene.coast.mu
    return d | {"mu": mu}


@contextlib.contextmanager
def on_threads(k: int):
    """Run numba's parallel loops on ``k`` threads, then give the caller back its own count.

    A context manager: ``with on_threads(sim.loop_threads): ...`` calls the compiled passes as a
    run of ``sim`` would (the benchmarks time them so).
    """
    before = numba.get_num_threads()
    numba.set_num_threads(k)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def _empty(cols: int) -> np.ndarray:
    return np.zeros((0, cols), dtype=float)


class Simulation:
    """SPH run of a scene (see ``comparisons.methods`` for the interface)."""

    method = "sph"
    #: ``estimate(scene, numerics) -> dict``: what a run will ask of the machine (sph.numerics)
    estimate = staticmethod(_numerics.estimate)

    def __init__(self, scene: scenes.Scene, numerics: dict | None = None):
        self.scene = scene
        self.num = num = SPHNumerics.from_scene(scene, numerics)
        self.threads = num.threads or numba.config.NUMBA_NUM_THREADS
        sites = scene.particle_sites()
        vel = scene.particle_velocities()
        n = self.n = len(sites)
        #: the threads the compiled loop runs on (1 below PARALLEL_MIN_PARTICLES, else ``threads``)
        self.loop_threads = 1 if n < PARALLEL_MIN_PARTICLES else min(self.threads, numba.config.NUMBA_NUM_THREADS)
        phys = scene.physics
        if scene.coast is not None:
            g = scene.coast.geometry
            self.segs, self.arcs, self.verts = (np.ascontiguousarray(g.segments), np.ascontiguousarray(g.arcs),
                                                np.ascontiguousarray(g.vertices))
        else:
            self.segs, self.arcs, self.verts = _empty(6), _empty(6), _empty(4)
        field = field_setup(scene)
        # the paper's uniform air stress; the field's forcing computes its own (sph.forcing)
        tau_x, tau_y = scenes.wind_drag(phys, scene.wind) if not field["field_forcing"] else (0.0, 0.0)
        mu = field.pop("mu")
        rc = num.cutoff * num.h
        real_mass = num.mass * phys.h_ice
        beta_over_m = num.beta_bc / real_mass
        caps = [math.inf]
        if scene.coast is not None and beta_over_m > 0:
            caps.append(0.3 / math.sqrt(beta_over_m))            # wall spring: period / 20
        if phys.C_w > 0:
            caps.append(0.3 * num.rho_0 * phys.h_ice / phys.C_w)  # water drag e-folding
        if phys.f != 0:
            caps.append(0.3 / abs(phys.f))                        # inertial period / 20
        period = scene.domain.periodic_y
        gamma, rho_max = num.gamma, num.rho_max
        if field["elliptical"]:
            # No equation of state: the signal speed of Eq. 29 becomes the strength's wave speed
            # sqrt(P_star / rho_i) (5.5 m/s at the field's P_star), nearly constant up to rho_max.
            rho_max = ELLIPTICAL_RHO_MAX * num.rho_0
            gamma = field["P_star"] / phys.rho * (rho_max - num.rho_0)
            if num.stress != "implicit":
                field["ell_delta_min_x"] = max(num.explicit_delta_min or 0.0, field["ell_delta_min"])
                field["dt_visc"] = _numerics.elliptical_viscous_step(
                    h=num.h, rho_i=phys.rho, P_star=field["P_star"], k_t=field["k_t"], e=scene.rheology.e,
                    delta_min=field["ell_delta_min_x"])
                caps.append(field["dt_visc"])
        self.prm = Params(
            inv_h2=1.0 / num.h**2, cut2=num.cutoff**2, w0=1.0 / (math.pi * num.h**2), h=num.h,
            reach=rc * (1 + SKIN_FRACTION), skin=rc * SKIN_FRACTION, mass=num.mass, gamma=gamma,
            rho_0=num.rho_0, rho_max=rho_max, sin_phi=phys.sin_phi, eta_max=num.eta_max, f=phys.f,
            tau_ax_h=tau_x / phys.h_ice, tau_ay_h=tau_y / phys.h_ice, cw_h=phys.C_w / phys.h_ice,
            cos_b=math.cos(phys.beta), sin_b=math.sin(phys.beta), half_delta=0.5 * num.delta,
            beta_over_m=beta_over_m, mu=mu,
            capped=num.wall_friction == "capped",
            dt_mode={"cfl": stepping.DT_CFL, "fixed": stepping.DT_FIXED, "auto": stepping.DT_AUTO}[num.dt_mode],
            C=num.C, dt_fixed=num.dt_fixed, max_speed=num.max_speed, auto_tol=num.auto_tol,
            C_max=num.auto_C_max, dt_min=num.auto_dt_min, dt_cap=min(caps),
            periodic=period is not None, y0=scene.domain.y0, period=period or 0.0,
            has_walls=scene.coast is not None and (len(self.segs) + len(self.arcs)) > 0,
            has_coriolis=phys.f != 0.0, has_wind=(tau_x != 0.0 or tau_y != 0.0), has_drag=phys.C_w != 0.0,
            implicit_tol=num.implicit_tol, implicit_max_iter=num.implicit_max_iter, krylov_rtol=num.krylov_rtol,
            newton=num.implicit_solver == "newton", **field,
        )
        self.implicit = num.stress == "implicit"
        f64 = lambda: np.zeros(n, dtype=np.float64)  # noqa: E731
        self.x, self.y = sites[:, 0].copy(), sites[:, 1].copy()
        self.u, self.v = vel[:, 0].copy(), vel[:, 1].copy()
        self.ax, self.ay, self.drho = f64(), f64(), f64()
        self.rho = np.full(n, num.rho_0)
        # The elliptical law's state (and the field's forcing's): the volume and the ice area per
        # unit nominal mass, ``vpm = h / rho`` (m^4 kg^-1) and ``apm = A / rho``, so that the mean
        # thickness is ``h = vpm rho`` and the concentration ``A = apm rho`` (docs/sph.md).
        self.vpm, self.apm = self._ice_state(sites)
        self.order = np.arange(n, dtype=np.int64)
        self.x_ref, self.y_ref = f64(), f64()
        self.pcell = np.zeros(n, dtype=np.int64)
        self.cell_start = np.zeros(1, dtype=np.int64)
        self.keys = np.zeros(n, dtype=np.int64)
        self.perm = np.zeros(n, dtype=np.int64)
        self.scratch_f, self.scratch_i = f64(), np.zeros(n, dtype=np.int64)
        self.grid_f, self.grid_i = np.zeros(4), np.zeros(5, dtype=np.int64)
        self.vol, self.p, self.eta, self.sxx, self.syy, self.txy = f64(), f64(), f64(), f64(), f64(), f64()
        # Neighbour lists (sph.neighbours.build_lists): unsigned indices, so the compiled loops
        # need no negative-index wrap-around.
        self.nl_start = np.zeros(n + 1, dtype=np.uint64)
        self.nl = np.zeros(0, dtype=np.uint32)
        self.nl_img = np.zeros(0, dtype=np.int8)
        self.nl_g = np.zeros(0)   # pass 1's kernel gradient factor per entry, read by pass 2
        self.flags = np.zeros(n, dtype=np.int64)
        self.diag = np.array([0.0, 0.0, np.inf, np.inf, 0.0, 0.0, 0.0, 0.0])
        self.idiag = np.zeros(implicit.N_IDIAG)
        if self.implicit:   # the implicit step's work space (sph.implicit)
            nchunk = min(stepping.N_CHUNKS, max(n, 1))
            self.co = np.zeros((implicit_operator.N_CO, n))
            self.vec = np.zeros((implicit.N_VEC, n))
            self.kb = np.zeros((num.krylov_dim + 1, 2, n))
            self.hs = np.zeros((num.krylov_dim + 1, num.krylov_dim + 3))
            self.red = np.zeros((nchunk, max(num.krylov_dim + 2, stepping.N_RED)))  # the last column: sums of squares
        if self.implicit and num.linear_solver == "frozen_lu":
            # What the kept factorisation was made from (sph.implicit_direct.remember): the
            # positions, volumes and linearisation then, its step and its sort; a run restored
            # from a checkpoint makes the same factor again from them.
            self.lu_xyv = np.zeros((3, n))
            self.lu_co = np.zeros((implicit_operator.N_CO, n))
            self.lu_meta = np.array([0.0, -1.0])  # dt (s), the sort it belongs to (-1: none)
        self.frozen_lu = None
        dt0 = self._initial_dt()
        self.st = np.array([0.0, dt0, dt0])   # t, next adaptive dt, last dt
        self.ist = np.zeros(2, dtype=np.int64)  # steps, sorts
        self.status, self.reason = "ok", ""
        if not self.resort():
            raise scenes.SceneError("ice", n, "the initial ice field spans too many cells for the cut-off")
        self.evaluate(dt0)
        self.params = self._resolved_params(dt0)

    # -- set-up helpers -------------------------------------------------------------------
    def _ice_state(self, sites: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(vpm, apm)`` per particle in the initial order (see ``__init__``). Elliptical: the
        initial mean thickness is the scene's floe thickness times the concentration, A the
        concentration. The field's forcing on Mohr-Coulomb ice: the pack of Eq. 2-3's mass ``rho h_ice``,
        ``M = rho_i vpm rho``, and ``A = min(1, rho / rho_i)``. Neither: empty, no kernel reads them
        (16 bytes a particle saved)."""
        scene, rho_0 = self.scene, self.num.rho_0
        conc = scene.ice.concentration
        if self.prm.elliptical:
            if hasattr(scene, "floe_thickness"):
                h0 = np.asarray(scene.floe_thickness(sites[:, 0], sites[:, 1]), dtype=float) * conc
            else:
                h0 = np.full(self.n, scene.physics.h_ice * conc)
            return np.ascontiguousarray(h0 / rho_0), np.full(self.n, conc / rho_0)
        if not self.prm.field_forcing:   # unused: Mohr-Coulomb ice under the paper's forcing
            return np.zeros(0), np.zeros(0)
        rho_i = scene.physics.rho
        return np.full(self.n, scene.physics.h_ice / rho_i), np.full(self.n, 1.0 / rho_i)

    def _initial_dt(self) -> float:
        num, prm = self.num, self.prm
        c0 = math.sqrt(prm.gamma * (prm.rho_max - prm.rho_0)) / (prm.rho_max - prm.rho_0)
        s0 = float(np.max(np.hypot(self.u, self.v))) if self.n else 0.0
        if num.dt_mode == "fixed":
            return num.dt_fixed
        if num.dt_mode == "auto":
            return min(0.01 * num.h / (c0 + s0), self.prm.dt_cap)
        return min(num.C * num.h / (c0 + s0), prm.dt_visc)

    def resort(self) -> bool:
        """Sort the particles by cell at their current positions (``sph.neighbours.resort``);
        False when the grid would be unreasonably large. For set-up, and for tests and benchmarks
        that move particles by hand (then ``evaluate``)."""
        ok, self.cell_start = neighbours.resort(
            self.x, self.y, self.u, self.v, self.ax, self.ay, self.rho, self.drho, self.order, self.x_ref,
            self.y_ref, self.pcell, self.cell_start, self.keys, self.perm, self.scratch_f, self.scratch_i,
            self.grid_f, self.grid_i, self.prm)
        if ok and self.prm.field_forcing:
            neighbours.permute(self.vpm, self.perm, self.scratch_f)
            neighbours.permute(self.apm, self.perm, self.scratch_f)
        return bool(ok)

    def build_lists(self) -> None:
        """Build the neighbour lists from the last sort (a function of the state: the positions
        then, and the grid); for tests and benchmarks that change the state by hand."""
        self.nl, self.nl_img, self.nl_g = neighbours.build_lists(
            self.x_ref, self.y_ref, self.pcell, self.cell_start, self.grid_i, self.prm.reach, self.prm.periodic,
            self.prm.period, self.nl_start, self.nl, self.nl_img, self.nl_g)

    def evaluate(self, dt: float) -> None:
        """Both passes of the explicit step at the current state (``p``, ``eta``, the stresses,
        ``drho``, ``ax``, ``ay``), after rebuilding the lists from the last sort, on
        ``loop_threads`` threads; ``dt`` (s) is the step the wall friction's cap assumes."""
        with on_threads(self.loop_threads):
            self.build_lists()
            self._evaluate_passes(dt)

    def _evaluate_passes(self, dt: float) -> None:
        kernels.evaluate(self.x, self.y, self.u, self.v, self.rho, self.vol, self.vpm, self.apm, self.nl_start,
                         self.nl, self.nl_img, self.nl_g, self.prm, self.segs, self.arcs, dt, float(self.st[0]),
                         self.drho, self.p, self.eta, self.sxx, self.syy, self.txy, self.ax, self.ay)

    def _resolved_params(self, dt0: float) -> dict:
        num = self.num
        d = num.to_dict()
        d.update({
            "n_particles": self.n, "threads": self.threads, "loop_threads": self.loop_threads,
            "rc_m": num.cutoff * num.h,
            "skin_m": self.prm.skin, "dt_initial_s": dt0, "dt_cap_auto_s": self.prm.dt_cap,
            "beta_bc_N_per_m": num.beta_bc, "real_mass_kg": num.mass * self.scene.physics.h_ice,
            "n_dropped_sites": self.scene.n_dropped,
        })
        return d

    # -- the interface ----------------------------------------------------------------------
    @property
    def t(self) -> float:
        return float(self.st[0])

    @property
    def steps(self) -> int:
        return int(self.ist[0])

    def advance(self, t_target: float, max_steps: int) -> bool:
        if self.status != "ok":
            return False
        with on_threads(self.loop_threads):
            taken, code, bad = self._advance(t_target, max_steps)
        if code != stepping.CODE_OK:
            self.status = "unstable"
            self.reason = self._explain(code, bad)
        return self.status == "ok" and self.t >= t_target

    def _advance(self, t_target: float, max_steps: int):
        if self.implicit and self.num.linear_solver in ("direct", "frozen_lu"):
            return implicit_direct.advance(self, float(t_target), int(max_steps))
        if self.implicit:
            taken, code, bad, self.cell_start, self.nl, self.nl_img, self.nl_g = implicit.advance(
                self.st, self.ist, self.x, self.y, self.u, self.v, self.ax, self.ay, self.rho, self.drho,
                self.order, self.x_ref, self.y_ref, self.pcell, self.cell_start, self.keys, self.perm,
                self.scratch_f, self.scratch_i, self.grid_f, self.grid_i, self.nl_start, self.nl, self.nl_img,
                self.nl_g, self.vol, self.vpm, self.apm, self.p, self.eta, self.flags, self.diag, self.idiag,
                self.segs, self.arcs, self.verts, self.prm, self.co, self.vec, self.kb, self.hs, self.red, float(t_target), int(max_steps))
            return taken, code, bad
        taken, code, bad, self.cell_start, self.nl, self.nl_img, self.nl_g = kernels.advance(
            self.st, self.ist, self.x, self.y, self.u, self.v, self.ax, self.ay, self.rho, self.drho,
            self.order, self.x_ref, self.y_ref, self.pcell, self.cell_start, self.keys, self.perm, self.scratch_f,
            self.scratch_i, self.grid_f, self.grid_i, self.nl_start, self.nl, self.nl_img, self.nl_g, self.vol,
            self.vpm, self.apm, self.p, self.eta, self.sxx, self.syy, self.txy, self.flags, self.diag, self.segs,
            self.arcs, self.verts, self.prm, float(t_target), int(max_steps))
        return taken, code, bad

    def _explain(self, code: int, i: int) -> str:
        head = f"step {self.steps}, t = {self.t:.6g} s ({self.t / 3600:.3g} h), dt = {self._last_dt():.4g} s: "
        why = _WHY.get(code, f"code {code}")
        if code in (stepping.CODE_DT_MIN, stepping.CODE_GRID):
            return head + why
        if code == stepping.CODE_SOLVE:   # the step that failed is the next one
            head = (f"step {self.steps + 1}, t = {self.t:.6g} s ({self.t / 3600:.3g} h) to "
                    f"{self.t + self._planned_dt():.6g} s, dt = {self._planned_dt():.4g} s: ")
            retried = ""
            if self.num.linear_solver in ("direct", "frozen_lu"):
                retried = f", the step halved {implicit_direct.RETRY_HALVINGS} times after failing"
            return (head + why + f": largest velocity residual {self.red[0, 0]:.3g} m/s after "
                    f"{self.num.implicit_max_iter} linearisations (sph.implicit_tol = {self.num.implicit_tol:g} m/s, "
                    f"sph.implicit_max_iter = {self.num.implicit_max_iter}{retried})")
        orig = int(self.order[i])
        where = f" (particle {orig} at x = {self.x[i] / 1e3:.4g} km, y = {self.y[i] / 1e3:.4g} km"
        if code == stepping.CODE_RHO_MAX and self.prm.elliptical:
            where += (f", h = {self.vpm[i] * self.rho[i]:.4g} m: thickened {ELLIPTICAL_RHO_MAX:g}-fold by "
                      "convergence")
        elif code == stepping.CODE_RHO_MAX:
            where += f", rho = {self.rho[i]:.6g} >= rho_max = {self.num.rho_max:.6g} kg m^-3"
        elif code == stepping.CODE_SPEED:
            where += f", speed = {math.hypot(self.u[i], self.v[i]):.4g} m/s > {self.num.max_speed:g} m/s"
        elif code == stepping.CODE_CROSSED:
            where += ", centre on the land side"
        return head + why + where + ")"

    def _planned_dt(self) -> float:
        """The step the implicit loop attempted last (``st[1]``, before landing on an output)."""
        return float(self.st[1])

    def _last_dt(self) -> float:
        return float(self.st[2])

    def _to_initial_order(self, a: np.ndarray) -> np.ndarray:
        out = np.empty_like(a)
        out[self.order] = a
        return out

    def fields(self) -> dict:
        y = self.y.copy()
        if self.prm.periodic:
            y = self.prm.y0 + np.mod(y - self.prm.y0, self.prm.period)
        o = self._to_initial_order
        out = {"x": o(self.x), "y": o(y), "u": o(self.u), "v": o(self.v), "rho": o(self.rho),
               "p": o(self.p), "eta": o(self.eta), "area": np.full(self.n, self.num.delta**2)}
        if self.prm.elliptical:
            out.update(self.elliptical_fields())
        return out

    def elliptical_fields(self) -> dict:
        """An elliptical run's own outputs at the current state, in the initial particle order:
        ``h`` (mean thickness, m), ``A``, ``p`` the strength P (N m^-1), ``sigma_I``, ``sigma_II``
        (N m^-1, tension positive), ``shear`` and ``div`` (s^-1), and ``area`` (the particle's
        area m / rho, m^2: ``h area`` is its ice volume, conserved)."""
        prm = self.prm
        d = np.zeros((5, self.n))
        floor = prm.ell_delta_min if self.implicit else prm.ell_delta_min_x
        with on_threads(self.loop_threads):
            kernels.elliptical_fields(self.x, self.y, self.u, self.v, self.rho, self.vpm, self.apm, self.nl_start,
                                      self.nl, self.nl_img, prm, floor, d)
        o = self._to_initial_order
        return {"h": o(self.vpm * self.rho), "A": o(np.minimum(1.0, self.apm * self.rho)), "p": o(d[0]),
                "sigma_I": o(d[1]), "sigma_II": o(d[2]), "shear": o(d[3]), "div": o(d[4]),
                "area": o(self.num.mass / self.rho)}

    _STATE = ("x", "y", "u", "v", "ax", "ay", "rho", "drho", "order", "x_ref", "y_ref", "pcell", "cell_start",
              "grid_f", "grid_i", "p", "eta", "sxx", "syy", "txy", "diag", "idiag", "st", "ist")
    #: the state of a run with the field's forcing or the elliptical law, besides ``_STATE``
    _FIELD_STATE = ("vpm", "apm")

    #: the implicit step's kept factorisation's recipe (``linear_solver = "frozen_lu"``)
    _FROZEN_STATE = ("lu_xyv", "lu_co", "lu_meta")

    def _state_keys(self) -> tuple:
        frozen = self.implicit and self.num.linear_solver == "frozen_lu"
        return (self._STATE + (self._FIELD_STATE if self.prm.field_forcing else ())
                + (self._FROZEN_STATE if frozen else ()))

    def state(self) -> dict:
        return {k: getattr(self, k).copy() for k in self._state_keys()}

    def restore(self, state: dict) -> None:
        for k in self._state_keys():
            if k in self._FROZEN_STATE and k not in state:  # a checkpoint of before the recipe was kept
                self.lu_meta = np.array([0.0, -1.0])
                continue
            a = np.asarray(state[k])
            cur = getattr(self, k)
            if k != "cell_start" and a.shape != cur.shape:
                raise ValueError(f"{k} has shape {a.shape}, expected {cur.shape}")
            setattr(self, k, np.ascontiguousarray(a, dtype=cur.dtype).copy())
        # The neighbour lists are a function of the state: rebuild them as the loop had them; the
        # kept factorisation too, from its recipe, at the next advance (sph.implicit_direct).
        self.build_lists()
        self.frozen_lu = None

    def diagnostics(self) -> dict:
        capped, pressed = self.diag[5], self.diag[6]
        out = {}
        if self.implicit:
            d = self.idiag
            steps = d[implicit.I_STEPS]
            out = {
                "implicit_iterations_mean": float(d[implicit.I_ITER_SUM] / steps) if steps else None,
                "implicit_iterations_max": int(d[implicit.I_ITER_MAX]),
                "implicit_krylov_mean": float(d[implicit.I_KRY_SUM] / steps) if steps else None,
                "implicit_krylov_max": int(d[implicit.I_KRY_MAX]),
                "implicit_residual_max_m_s": float(d[implicit.I_RES_MAX]),
            }
            if self.num.linear_solver in ("direct", "frozen_lu"):
                out["implicit_steps_retried"] = int(d[implicit.I_RETRIES])
        return out | {
            "rho_max_seen": float(self.diag[0]),
            "rho_max_ratio": float(self.diag[0] / self.num.rho_max),
            "rho_compression_max": float(self.diag[0] / self.num.rho_0 - 1.0),
            "speed_max_seen": float(self.diag[1]),
            "min_coast_gap_seen_m": float(self.diag[2]) if self.prm.has_walls and self.diag[2] < 1e299 else None,
            "dt_min_s": float(self.diag[3]) if math.isfinite(self.diag[3]) else None,
            "dt_max_s": float(self.diag[4]),
            "eta_capped_fraction": float(capped / pressed) if pressed else None,
            "sorts": int(self.ist[1]),
            "threads": self.threads,
            "loop_threads": self.loop_threads,   # 1 below PARALLEL_MIN_PARTICLES
        }


def disordered(scene: scenes.Scene, numerics: dict | None = None, seed: int = 0, jitter: float = 0.15,
               speed: float = 0.05) -> Simulation:
    """A simulation of ``scene`` evaluated at a disordered state, for tests and benchmarks.

    Positions jittered by up to ``jitter`` times the spacing, velocities normal with standard
    deviation ``speed`` (m/s), densities 0-3 % above rho_0, so that every branch of the passes
    (pressure, yield) is taken; then re-sorted and both passes evaluated (``Simulation.evaluate``
    with dt = 1 s). ``numerics`` as for ``Simulation``.
    """
    sim = Simulation(scene, numerics)
    rng = np.random.default_rng(seed)
    n = sim.n
    sim.x += rng.uniform(-jitter, jitter, n) * scene.ice.spacing
    sim.y += rng.uniform(-jitter, jitter, n) * scene.ice.spacing
    sim.u[:] = rng.normal(0, speed, n)
    sim.v[:] = rng.normal(0, speed, n)
    sim.rho[:] = sim.num.rho_0 * (1 + rng.uniform(0, 0.03, n))
    if not sim.resort():
        raise scenes.SceneError("ice", n, "the disordered field spans too many cells for the cut-off")
    sim.evaluate(1.0)
    return sim
