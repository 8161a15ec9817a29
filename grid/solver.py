"""The grid method: holds the cell and face state, chooses the step, calls the implicit solve.

The outputs follow the common contract (``comparisons.methods``): the sea cells of the box are
the "particles", in a fixed order (row-major over (i, j) in the box), with x, y their centres,
u, v the face velocities averaged to the centre, rho, p (Eq. 9 of rho), eta (Eq. 8, the last
iterate's), ``mass = rho h_ice dx^2`` (kg) and ``area = dx^2``; rho = u = v = p = 0 where a cell
holds no ice. Land cells hold no ice by construction and are not output.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

import scenes

from . import forcing, implicit, kernels, mevp, numerics
from . import mesh as mesh_mod
from . import numerics as numerics_mod
from .advection import SCHEMES
from .kernels import CONC_MIN, Params
from .numerics import GridNumerics

#: ice denser than this fraction of rho_0 within EDGE_CELLS of the box edge stops the run
EDGE_CONC = 1e-3
EDGE_CELLS = 2
#: how many times a step is halved (its nonlinear solve did not converge or failed, or its solution
#: would empty a cell below zero) before the run stops as unstable: 3600 s / 2^10 = 3.5 s
MAX_HALVINGS = 10
#: after a step whose solve took at most this fraction of ``grid.max_iter``, the next may be twice
#: as long (up to the advective limit and ``grid.dt_max``); a halved step's successors keep its size
#: until then, so a stiff spell is not retried at the step that failed every time
GROW_BELOW = 1.0 / 3.0
LAG_FACES = True

D_RHO, D_SPEED, D_ITER_MAX, D_CHANGE, D_DT_MIN, D_DT_MAX, D_GAP, D_UNKNOWNS, D_REMOVED = range(9)
#: ist: steps, iterations of the steps taken, iterations of the attempts halved, halvings (all
#: reasons), halvings because the nonlinear solve did not converge
I_STEPS, I_ITER, I_ITER_LOST, I_HALVINGS, I_UNCONVERGED = range(5)


def is_elliptical(scene: scenes.Scene) -> bool:
    """Whether the scene asks for the elliptical law (``[rheology] kind``; Mohr-Coulomb else)."""
    r = getattr(scene, "rheology", None)
    return r is not None and r.kind == "elliptical"


class Simulation:
    """Eulerian finite-difference viscous-plastic run of a scene (see ``comparisons.methods``)."""

    method = "grid"
    #: what a run of a scene asks of the machine, before anything is built (``comparisons.budget``)
    estimate = staticmethod(numerics.estimate)
    #: the subclass that runs a scene with the elliptical law (``grid.solver_elliptical`` sets it)
    elliptical_class = None

    def __new__(cls, scene: scenes.Scene, numerics: dict | None = None):
        if cls is Simulation and is_elliptical(scene):
            cls = Simulation.elliptical_class
        return super().__new__(cls)

    def __init__(self, scene: scenes.Scene, numerics: dict | None = None):
        self.scene = scene
        # a resolved GridNumerics is taken as it is (a test's hand-made lattice: the one-cell channel)
        if isinstance(numerics, GridNumerics):
            self.num = num = numerics
        else:
            self.num = num = GridNumerics.from_scene(scene, numerics)
        self.mesh = m = mesh_mod.build(scene, num)
        phys = scene.physics
        if numerics_mod.paper_forcing(scene):
            c = forcing.coefficients(phys, scene.wind)
        elif is_elliptical(scene):  # its forcing is on the faces (grid.solver_elliptical)
            c = {"tau_ax": 0.0, "tau_ay": 0.0, "f": phys.f, "cw_cos": 0.0, "cw_sin": 0.0}
        else:
            quadratic = getattr(phys, "quadratic", False)
            raise scenes.SceneError(
                "physics.drag" if quadratic else "wind.kind",
                phys.drag if quadratic else getattr(scene.wind, "kind", None),
                "the grid's Mohr-Coulomb law runs the paper's forcing (linear drag, a uniform wind, water at "
                'rest); quadratic drag, wind fields and currents run with [rheology] kind = "elliptical"',
            )
        self.prm = Params(
            dx=num.dx,
            h=phys.h_ice,
            rho_0=num.rho_0,
            rho_max=num.rho_max,
            gamma=num.gamma,
            sin_phi=phys.sin_phi,
            eta_max=num.eta_max,
            f=c["f"],
            tau_ax=c["tau_ax"],
            tau_ay=c["tau_ay"],
            cw_cos=c["cw_cos"],
            cw_sin=c["cw_sin"],
            mu=num.mu,
            coulomb=num.coast_bc == "coulomb",
            scheme=SCHEMES[num.advection],
            periodic=num.periodic,
            nx=m.nx,
            ny=m.ny,
        )
        self.rho, self.u, self.v, self.dropped = mesh_mod.initial_ice(scene, m, num.rho_0)
        self.eta = np.zeros_like(self.rho)
        self.st = np.array([0.0, 0.0, num.dt_max])  # t, last dt, the step controller's next step
        self.ist = np.zeros(5, dtype=np.int64)  # see I_STEPS ...
        self.diag = np.array([float(self.rho.max()), 0.0, 0.0, 0.0, np.inf, 0.0, np.inf, 0.0, 0.0])
        self.mass0 = float(self.rho.sum())
        self.status, self.reason = "ok", ""
        self.work = implicit.Work(m)
        self._u_new, self._v_new = np.zeros_like(self.u), np.zeros_like(self.v)
        self._rho_new = np.zeros_like(self.rho)
        self._cells = np.flatnonzero(m.sea.ravel())
        self.n = int(self._cells.size)
        self.diag[D_GAP] = self._ice_gap(self.rho)
        self.params = self._resolved_params()
        if num.solver == "mevp" and not is_elliptical(scene):
            self._mevp_start()

    def _resolved_params(self) -> dict:
        d = self.num.to_dict()
        m = self.mesh
        d.update(
            {
                "lattice": {
                    "x0": m.x0,
                    "y0": m.y0,
                    "dx": m.dx,
                    "nx": m.nx,
                    "ny": m.ny,
                    "periodic": m.periodic,
                },
                "n_cells": self.n,
                "n_cells_box": m.nx * m.ny,
                "grid": "Arakawa C",
                "momentum_advection": False,
                "solver": "backward Euler; Picard (eta) + Newton (P) + Anderson(3); SuperLU; "
                "a step halved until its iteration converges",
                "mass_dropped_on_land_kg_per_m": self.dropped,
            }
        )
        return d

    # -- the interface ----------------------------------------------------------------------
    @property
    def t(self) -> float:
        return float(self.st[0])

    @property
    def steps(self) -> int:
        return int(self.ist[0])

    def advance(self, t_target: float, max_steps: int) -> bool:
        taken = 0
        while self.status == "ok" and taken < max_steps and self.t < t_target:
            self._step(t_target)
            taken += 1
        return self.status == "ok" and self.t >= t_target

    def _planned_dt(self) -> float:
        s = kernels.max_speed(self.u, self.v)
        dt = self.num.dt_max
        if s > 0:
            dt = min(dt, self.num.C * self.num.dx / s)
        return dt

    def _step(self, t_target: float) -> None:
        """One step, its size set by advection (``grid.C``), ``grid.dt_max`` and the controller.

        A step is taken only when its nonlinear solve converged (``grid.tol``) and its density
        update stays non-negative; otherwise it is halved and solved again from the same state,
        up to ``MAX_HALVINGS`` times, after which the run stops as unstable with the step, time,
        dt and the last iteration's largest velocity change. The jammed corner at dt = 1 h needs
        this: its Picard iteration does not converge there and does at a few hundred seconds
        (docs/grid.md, "The implicit step")."""
        num, prm, m = self.num, self.prm, self.mesh
        t = self.t
        dt = min(self._planned_dt(), self.st[2])
        for attempt in range(MAX_HALVINGS + 1):
            landing = t + dt >= t_target - 1e-9 * dt
            dt_try = t_target - t if landing else dt
            if num.solver == "mevp":
                rep = self._mevp_step(dt_try)
            else:
                rep = implicit.solve_step(
                    m,
                    prm,
                    self.work,
                    self.rho,
                    self.u,
                    self.v,
                    dt_try,
                    num.tol,
                    num.max_iter,
                    self._u_new,
                    self._v_new,
                )
            why = self._rejected(rep, dt_try)
            if why is None:
                break
            if attempt == MAX_HALVINGS:
                return self._fail(dt_try, why + f", even after {MAX_HALVINGS} halvings of the step")
            self.ist[I_ITER_LOST] += rep.iterations
            self.ist[I_HALVINGS] += 1
            if rep.ok and not rep.converged:
                self.ist[I_UNCONVERGED] += 1
            dt = 0.5 * dt_try
        # the controller: a halved step's size is kept, an easy step's doubled (not after a step
        # cut short to land on an output time: its ease says nothing about the planned size); an
        # mEVP step, its iterations fixed, counts as easy (it is halved only for the advection)
        if attempt > 0:
            self.st[2] = dt
        elif (num.solver == "mevp" or rep.iterations <= GROW_BELOW * num.max_iter) and dt_try >= (1.0 - 1e-9) * dt:
            self.st[2] = min(max(self.st[2], 2.0 * dt), num.dt_max)
        dt = dt_try
        # commit
        self.rho, self._rho_new = self._rho_new, self.rho
        self.u, self._u_new = self._u_new, self.u
        self.v, self._v_new = self._v_new, self.v
        self.eta[:] = self.work.eta
        if num.solver == "mevp":
            self.sxx[:], self.syy[:], self.tau[:] = self._mevp_stress
        # Mass below the threshold that makes a face an unknown is round-off, carried into open
        # water by round-off velocities; left there it crosses the threshold at a step that
        # round-off decides, differently on the two sides of a symmetric field, which then
        # solve different faces (docs/grid.md, "Mirror symmetry"). It is removed, and counted.
        below = self.rho <= CONC_MIN * num.rho_0
        self.diag[D_REMOVED] += float(self.rho[below].sum())
        self.rho[below] = 0.0
        self.st[0] = t_target if landing else t + dt
        self.st[1] = dt
        self.ist[I_STEPS] += 1
        self.ist[I_ITER] += rep.iterations
        d = self.diag
        rho_hi = float(self.rho.max())
        speed = kernels.max_speed(self.u, self.v)
        d[D_RHO] = max(d[D_RHO], rho_hi)
        d[D_SPEED] = max(d[D_SPEED], speed)
        d[D_ITER_MAX] = max(d[D_ITER_MAX], rep.iterations)
        d[D_CHANGE] = max(d[D_CHANGE], rep.last_change if rep.iterations else 0.0)
        if not landing:
            d[D_DT_MIN] = min(d[D_DT_MIN], dt)
            d[D_DT_MAX] = max(d[D_DT_MAX], dt)
        d[D_GAP] = min(d[D_GAP], self._ice_gap(self.rho))
        d[D_UNKNOWNS] = max(d[D_UNKNOWNS], rep.n_unknowns)
        self._check(dt, rho_hi, speed)

    def _mevp_start(self) -> None:
        """The relaxed stresses of mEVP for the Mohr-Coulomb law (``grid.mevp``), carried from step
        to step, and what its set-up states."""
        m = self.mesh
        self.sxx = np.zeros((m.nx, m.ny))
        self.syy = np.zeros((m.nx, m.ny))
        self.tau = np.zeros((m.nx + 1, m.ctype.shape[1]))
        self._STATE = Simulation._STATE + ("sxx", "syy", "tau")
        self.mevp_residual = math.nan
        # Kimmritz et al.'s bound with Eq. 8's largest viscosity: the stress per unit thickness
        # times h over the mass rho h, so h cancels
        num = self.num
        self.mevp_gamma = numerics.MEVP_C_GRID * num.eta_max * num.dt_max / (num.rho_0 * m.dx * m.dx)
        if num.mevp_alpha * num.mevp_beta < self.mevp_gamma:
            warnings.warn(
                f"grid.mevp_alpha * grid.mevp_beta = {num.mevp_alpha * num.mevp_beta:.4g} is below Kimmritz "
                f"et al.'s gamma = {self.mevp_gamma:.4g} (eta_max, dt = grid.dt_max, dx, rho_0): mEVP may not "
                "converge in its iterations (docs/grid.md)",
                stacklevel=3,
            )
        self.params["solver"] = (
            f"backward Euler; mEVP (alpha {self.num.mevp_alpha:g}, beta {self.num.mevp_beta:g}, "
            f"{self.num.mevp_iterations} iterations) about the Picard step's stress (Eq. 9 of the continuity "
            "update, Eq. 8, the coast's coefficient)"
        )

    def _mevp_step(self, dt: float):
        """One step's velocities by mEVP into ``_u_new, _v_new``, as a ``StepReport``."""
        m, prm, w, num = self.mesh, self.prm, self.work, self.num
        n = kernels.number_unknowns(self.rho, m.uwater, m.vwater, prm, w.uid, w.vid)
        self._u_new[:] = self.u * (w.uid >= 0)
        self._v_new[:] = self.v * (w.vid >= 0)
        sxx, syy, tau = self.sxx.copy(), self.syy.copy(), self.tau.copy()
        change = mevp.solve_mohr_coulomb(
            self.rho,
            m.sea,
            m.uwater,
            m.vwater,
            m.ctype,
            m.cnx,
            m.cny,
            w.uid,
            w.vid,
            self.u,
            self.v,
            self._u_new,
            self._v_new,
            prm,
            dt,
            num.mevp_alpha,
            num.mevp_beta,
            num.mevp_iterations,
            sxx,
            syy,
            tau,
            w.p,
            w.slope,
            w.d,
            w.eta,
            w.exy,
            w.exy_ok,
            w.kz,
            w.ru,
            w.rv,
            w.rho_k,
            LAG_FACES,
        )
        self._mevp_stress = (sxx, syy, tau)
        self.mevp_residual = change
        if not math.isfinite(change):
            return implicit.StepReport(
                num.mevp_iterations, False, change, n, ok=False, reason="mEVP gave non-finite velocities"
            )
        return implicit.StepReport(num.mevp_iterations, True, change, n)

    def _rejected(self, rep, dt: float) -> str | None:
        """Why the solution of a step cannot be taken (None: it can; then ``_rho_new`` holds the
        density it gives)."""
        num, prm, m = self.num, self.prm, self.mesh
        if not rep.ok:
            return rep.reason
        if not rep.converged:
            return (
                f"the implicit solve did not converge: largest velocity change {rep.last_change:.3g} m/s in "
                f"its last iteration, after {rep.iterations} (grid.tol = {num.tol:g} m/s, "
                f"grid.max_iter = {num.max_iter})"
            )
        courant = kernels.outflow_courant(self._u_new, self._v_new, m.sea, dt, prm)
        if courant > 1.0:
            return f"the density would go negative (outflow Courant number {courant:.3g})"
        kernels.face_densities(self.rho, m.sea, self._u_new, self._v_new, dt, prm, self.work.ru, self.work.rv)
        kernels.continuity(
            self.rho, m.sea, self.work.ru, self.work.rv, self._u_new, self._v_new, dt, prm, self._rho_new
        )
        if self._rho_new.min() < 0.0:
            return f"the density would go negative (outflow Courant number {courant:.3g})"
        return None

    def _ice_gap(self, rho) -> float:
        """Smallest signed coast distance of a cell centre holding ice, m (inf without a coast)."""
        has = rho > CONC_MIN * self.num.rho_0
        return float(self.mesh.dist[has].min()) if has.any() else math.inf

    def _check(self, dt: float, rho_hi: float, speed: float) -> None:
        if not (np.all(np.isfinite(self.u)) and np.all(np.isfinite(self.v)) and np.all(np.isfinite(self.rho))):
            return self._fail(dt, "a non-finite velocity or density")
        if rho_hi >= self.num.rho_max:
            i, j = np.unravel_index(np.argmax(self.rho), self.rho.shape)
            return self._fail(
                dt,
                f"the density reached rho_max (cell {i}, {j} at {self._where(i, j)}, "
                f"rho = {rho_hi:.6g} >= {self.num.rho_max:.6g} kg m^-3)",
            )
        if speed > self.num.max_speed:
            return self._fail(dt, f"a speed above grid.max_speed ({speed:.4g} m/s > {self.num.max_speed:g} m/s)")
        if np.any(self.rho[self.mesh.sea == 0] != 0.0):
            return self._fail(dt, "ice on a land cell")
        k = EDGE_CELLS
        ring = np.ones_like(self.rho, dtype=bool)
        ring[k:-k, :] = False
        if not self.mesh.periodic:
            ring[:, :k] = True
            ring[:, -k:] = True
            ring[:k, :] = ring[-k:, :] = True
        else:
            ring[:k, :] = ring[-k:, :] = True
        edge = ring & (self.rho > EDGE_CONC * self.num.rho_0)
        if edge.any():
            i, j = np.argwhere(edge)[0]
            return self._fail(
                dt,
                f"ice reached the edge of the domain box at {self._where(i, j)}; enlarge grid.margin or grid.box",
            )

    def _where(self, i, j) -> str:
        m = self.mesh
        return f"x = {(m.x0 + (i + 0.5) * m.dx) / 1e3:.4g} km, y = {(m.y0 + (j + 0.5) * m.dx) / 1e3:.4g} km"

    def _fail(self, dt: float, why: str) -> None:
        self.status = "unstable"
        self.reason = f"step {self.steps}, t = {self.t:.6g} s ({self.t / 3600:.3g} h), dt = {dt:.4g} s: " + why

    def fields(self) -> dict:
        m = self.mesh
        uc, vc, p = np.zeros_like(self.rho), np.zeros_like(self.rho), np.zeros_like(self.rho)
        ru, rv = np.zeros_like(self.u), np.zeros_like(self.v)
        kernels.face_densities(self.rho, m.sea, self.u, self.v, 0.0, self.prm, ru, rv)
        kernels.cell_velocities(self.u, self.v, self.rho, ru, rv, self.prm, uc, vc)
        kernels.pressures(self.rho, self.prm, p)
        x, y = m.centres()
        sel = self._cells
        take = lambda a: np.ascontiguousarray(a.ravel()[sel])  # noqa: E731
        return {
            "x": take(x),
            "y": take(y),
            "u": take(uc),
            "v": take(vc),
            "rho": take(self.rho),
            "p": take(p),
            "eta": take(self.eta),
            "mass": take(self.rho) * self.scene.physics.h_ice * m.dx * m.dx,
            "area": np.full(self.n, m.dx * m.dx),
        }

    _STATE = ("rho", "u", "v", "eta", "st", "ist", "diag")

    def state(self) -> dict:
        return {k: getattr(self, k).copy() for k in self._STATE}

    def restore(self, state: dict) -> None:
        for k in self._STATE:
            a = np.asarray(state[k])
            cur = getattr(self, k)
            if a.shape != cur.shape:
                raise ValueError(f"{k} has shape {a.shape}, expected {cur.shape}")
            setattr(self, k, np.ascontiguousarray(a, dtype=cur.dtype).copy())

    def diagnostics(self) -> dict:
        d, steps = self.diag, max(self.steps, 1)
        mass = float(self.rho.sum())
        out = {
            "rho_max_seen": float(d[D_RHO]),
            "rho_max_ratio": float(d[D_RHO] / self.num.rho_max),
            "rho_compression_max": float(d[D_RHO] / self.num.rho_0 - 1.0),
            "speed_max_seen": float(d[D_SPEED]),
            "min_coast_gap_seen_m": float(d[D_GAP])
            if self.scene.coast is not None and math.isfinite(d[D_GAP])
            else None,
            "dt_min_s": float(d[D_DT_MIN]) if math.isfinite(d[D_DT_MIN]) else None,
            "dt_max_s": float(d[D_DT_MAX]),
            # every step taken converged (the controller halves those that do not): the iterations
            # of the steps taken, those spent on attempts that were halved, and the halvings
            "iterations": int(self.ist[I_ITER]),
            "iterations_per_step": float(self.ist[I_ITER] / steps),
            "iterations_max": int(d[D_ITER_MAX]),
            "iterations_halved_attempts": int(self.ist[I_ITER_LOST]),
            "halvings": int(self.ist[I_HALVINGS]),
            "halvings_unconverged": int(self.ist[I_UNCONVERGED]),
            "last_change_max_m_per_s": float(d[D_CHANGE]),
            "unknowns_max": int(d[D_UNKNOWNS]),
            "mass_kg": mass * self.scene.physics.h_ice * self.mesh.dx**2,
            # what the transport conserves: the mass now and the round-off mass removed below the
            # face threshold (see _step), which is reported apart, against the initial mass
            "mass_rel_change": (mass + float(d[D_REMOVED]) - self.mass0) / self.mass0 if self.mass0 else 0.0,
            "mass_removed_kg": float(d[D_REMOVED]) * self.scene.physics.h_ice * self.mesh.dx**2,
            "mass_removed_rel": float(d[D_REMOVED]) / self.mass0 if self.mass0 else 0.0,
            "threads": 1,
        }
        if self.num.solver == "mevp":
            out["solver"] = "mevp"
            out["mevp_iterations"] = self.num.mevp_iterations
            out["mevp_residual_last_m_per_s"] = float(self.mevp_residual)
            out["mevp_gamma"] = float(self.mevp_gamma)
        return out
