"""The grid with the elliptical law (``rheology.kind = "elliptical"``): the state h, A on cells,
the step by Picard (``grid.solver = "picard"``, the sparse solves of ``grid.implicit``) or mEVP
(``"mevp"``, ``grid.mevp``), and the outputs.

``grid.Simulation`` hands a scene with the elliptical law to :class:`EllipticalSimulation` (a
subclass, so the common interface is the same). Each step: the forcing on the faces at the
step's end time (the wind ``scene.wind.velocity(x, y, t)``, the current ``scene.ocean.velocity``),
the momentum solve with h, A of the step's start, then h and A moved by the flux-form advection
of ``grid.kernels`` with the step's velocities (both conserved), A capped at 1 (what convergence
pushes beyond ridges into h, which keeps the volume, as CICE and MITgcm do).

The step is ``min(grid.dt_max, C dx / max |u|)``. Under Picard it is halved while its iteration
does not converge (as the Mohr-Coulomb step); under mEVP the iteration count is fixed and the step
is halved only when the advection would empty a cell below zero.
"""

from __future__ import annotations

import math
import warnings

import numba
import numpy as np
import scipy.sparse as sp

import scenes

from . import elliptical, implicit, kernels, mevp, rheology
from .numerics import MEVP_C_GRID, PARALLEL_MIN_CELLS, coast_boundary
from .solver import (
    D_CHANGE,
    D_DT_MAX,
    D_DT_MIN,
    D_ITER_MAX,
    D_REMOVED,
    D_RHO,
    D_SPEED,
    D_UNKNOWNS,
    GROW_BELOW,
    I_HALVINGS,
    I_ITER,
    I_ITER_LOST,
    I_STEPS,
    I_UNCONVERGED,
    MAX_HALVINGS,
    Simulation,
)

#: a cell with less mean thickness than this is open water, m (its faces are not solved)
H_MIN = 1e-9


def physics_of(scene: scenes.Scene, ghost: float) -> elliptical.EllParams:
    """The kernels' constants from the scene's ``[rheology]``, ``[physics]`` and ``[ocean]``."""
    r, phys = scene.rheology, scene.physics
    quadratic = bool(getattr(phys, "quadratic", False))
    ocean = getattr(scene, "ocean", None)
    return elliptical.EllParams(
        dx=0.0,  # set by the caller
        nx=0,
        ny=0,
        periodic=False,
        rho_i=phys.rho,
        P_star=r.P_star,
        C_strength=r.C_strength,
        e=r.e,
        k_t=r.k_t,
        delta_min=r.delta_min,
        reg=rheology.REGULARISATIONS[getattr(r, "regularisation", "max")],
        f=phys.f,
        cos_b=math.cos(phys.beta),
        sin_b=math.sin(phys.beta),
        quadratic=quadratic,
        cdw=phys.rho_w * phys.C_dw if quadratic else 0.0,
        C_w=0.0 if quadratic else phys.C_w,
        ghost=ghost,
        tilt=ocean is not None and getattr(ocean, "tilt", "geostrophic") == "geostrophic",
        h_min=H_MIN,
    )


def mevp_gamma(scene: scenes.Scene, dt: float, dx: float, c: float) -> float:
    """Kimmritz et al.'s (2015) ``gamma = c zeta_max dt / (m dx^2)`` of a scene: zeta_max =
    (1 + k_t) P / (2 delta_min) with P = P* h at A = 1, m = rho_i h, so h cancels."""
    r = scene.rheology
    return c * (1.0 + r.k_t) * r.P_star * dt / (2.0 * r.delta_min * scene.physics.rho * dx * dx)


class EllipticalSimulation(Simulation):
    """A grid run with the elliptical law (see the module docstring)."""

    _STATE = ("h", "A", "u", "v", "s1", "s2", "s12", "st", "ist", "diag")

    def __init__(self, scene: scenes.Scene, numerics=None):
        super().__init__(scene, numerics)
        num, m = self.num, self.mesh
        boundary = self._boundary()
        self.ep = physics_of(scene, -1.0 if boundary == "no_slip" else 1.0)._replace(
            dx=m.dx, nx=m.nx, ny=m.ny, periodic=m.periodic
        )
        frac = self.rho / num.rho_0
        xc, yc = m.centres()
        thick = scene.floe_thickness(xc, yc) if hasattr(scene, "floe_thickness") else scene.physics.h_ice
        conc = scene.ice.concentration
        self.h = np.ascontiguousarray(np.broadcast_to(thick, frac.shape) * conc * frac, dtype=float)
        self.A = np.ascontiguousarray(conc * frac, dtype=float)
        self.h[m.sea == 0] = 0.0
        self.A[m.sea == 0] = 0.0
        self.mass0 = float(self.h.sum())
        self.diag[D_RHO] = float(self.h.max())  # the thickest cell, m
        nyc = m.ctype.shape[1]
        self.s1 = np.zeros((m.nx, m.ny))
        self.s2 = np.zeros((m.nx, m.ny))
        self.s12 = np.zeros((m.nx + 1, nyc))
        self.w = _Work(m)
        self._faces = _face_positions(m)
        self.mevp_residual = math.nan
        self.mevp_gamma = math.nan
        #: the threads of the mEVP kernel: one on a small grid, else ``grid.threads`` (0: all)
        cores = numba.config.NUMBA_NUM_THREADS
        small = m.nx * m.ny < PARALLEL_MIN_CELLS or num.solver != "mevp"
        self.loop_threads = 1 if small else min(num.threads or cores, cores)
        if num.solver == "mevp":
            self.mevp_gamma = mevp_gamma(scene, num.dt_max, m.dx, MEVP_C_GRID)
            if num.mevp_alpha * num.mevp_beta < self.mevp_gamma:
                warnings.warn(
                    f"grid.mevp_alpha * grid.mevp_beta = {num.mevp_alpha * num.mevp_beta:.4g} is below "
                    f"Kimmritz et al.'s gamma = {self.mevp_gamma:.4g} (P*, delta_min, dt = grid.dt_max, dx, rho): "
                    "mEVP may not converge in its iterations (docs/grid.md)",
                    stacklevel=3,
                )
        self.params.update(self._elliptical_params())

    def _boundary(self) -> str:
        b = coast_boundary(self.scene)
        if self.scene.coast is not None and b == "friction":
            raise scenes.SceneError(
                "coast.boundary",
                "friction",
                'the grid carries the elliptical law with "no_slip" or "free_slip" coasts, not the Coulomb wall',
            )
        return b

    def _elliptical_params(self) -> dict:
        num = self.num
        d = {
            "rheology": "elliptical",
            "solver": "backward Euler; "
            + (
                f"mEVP (alpha {num.mevp_alpha:g}, beta {num.mevp_beta:g}, {num.mevp_iterations} iterations)"
                if num.solver == "mevp"
                else "Picard (zeta, eta, P_r, water drag lagged) + Anderson(3); SuperLU"
            ),
        }
        if num.solver == "mevp":
            d["mevp_gamma"] = self.mevp_gamma
            d["mevp_c_grid"] = MEVP_C_GRID
        return d

    # -- forcing -------------------------------------------------------------------------------
    def _forcing(self, t: float) -> None:
        """Air stress (per unit concentration) and the current on every face at time t."""
        sc, w = self.scene, self.w
        phys, wind = sc.physics, sc.wind
        (xu, yu), (xv, yv) = self._faces
        quadratic = bool(getattr(phys, "quadratic", False))
        ca, sa = math.cos(phys.alpha), math.sin(phys.alpha)
        for (x, y), tx_out, ty_out, which in ((xu, yu), w.tax, None, 0), ((xv, yv), None, w.tay, 1):
            if hasattr(wind, "velocity"):
                Ua, Va = wind.velocity(x, y, t)
                Ua = np.broadcast_to(Ua, x.shape)
                Va = np.broadcast_to(Va, x.shape)
            else:
                Ua, Va = np.full(x.shape, wind.U), np.full(x.shape, wind.V)
            k = phys.rho_a * phys.C_da * np.hypot(Ua, Va) if quadratic else phys.C_a
            if which == 0:
                tx_out[:] = k * (ca * Ua - sa * Va)
            else:
                ty_out[:] = k * (sa * Ua + ca * Va)
        ocean = getattr(sc, "ocean", None)
        if ocean is not None and not getattr(ocean, "at_rest", True):
            w.uwu[:], w.vwu[:] = (np.broadcast_to(a, xu.shape) for a in ocean.velocity(xu, yu))
            w.uwv[:], w.vwv[:] = (np.broadcast_to(a, xv.shape) for a in ocean.velocity(xv, yv))

    # -- the step --------------------------------------------------------------------------------
    def _step(self, t_target: float) -> None:
        num, m, w = self.num, self.mesh, self.w
        t = self.t
        dt = min(self._planned_dt(), self.st[2])
        n = elliptical.number_unknowns(self.h, m.uwater, m.vwater, self.ep, w.uid, w.vid)
        for attempt in range(MAX_HALVINGS + 1):
            landing = t + dt >= t_target - 1e-9 * dt
            dt_try = t_target - t if landing else dt
            self._forcing(t + dt_try)
            iterations, converged, change, why = self._solve(n, dt_try)
            if why is None and not converged:
                why = (
                    f"the implicit solve did not converge: largest velocity change {change:.3g} m/s in its "
                    f"last iteration, after {iterations} (grid.tol = {num.tol:g} m/s, grid.max_iter = {num.max_iter})"
                )
            if why is None:
                why = self._advect(dt_try)
            if why is None:
                break
            if attempt == MAX_HALVINGS:
                return self._fail(dt_try, why + f", even after {MAX_HALVINGS} halvings of the step")
            self.ist[I_UNCONVERGED] += 0 if converged else 1
            self.ist[I_ITER_LOST] += iterations
            self.ist[I_HALVINGS] += 1
            dt = 0.5 * dt_try
        if attempt > 0:
            self.st[2] = dt
        elif (num.solver == "mevp" or iterations <= GROW_BELOW * num.max_iter) and dt_try >= (
            1.0 - 1e-9
        ) * dt:
            self.st[2] = min(max(self.st[2], 2.0 * dt), num.dt_max)
        dt = dt_try
        self.u, w.u_new = w.u_new, self.u
        self.v, w.v_new = w.v_new, self.v
        if num.solver == "mevp":
            self.s1[:], self.s2[:], self.s12[:] = w.s1, w.s2, w.s12
        self.h, w.h_new = w.h_new, self.h
        self.A, w.A_new = w.A_new, self.A
        np.minimum(self.A, 1.0, out=self.A)  # ridging: A capped, h keeps the volume
        below = self.h <= H_MIN
        self.diag[D_REMOVED] += float(self.h[below].sum())
        self.h[below] = 0.0
        self.A[below] = 0.0
        self.rho = self.h  # for the base class's checks (ice on land, at the box edge)
        self.st[0] = t_target if landing else t + dt
        self.st[1] = dt
        self.ist[I_STEPS] += 1
        self.ist[I_ITER] += iterations
        d = self.diag
        speed = kernels.max_speed(self.u, self.v)
        d[D_RHO] = max(d[D_RHO], float(self.h.max()))
        d[D_SPEED] = max(d[D_SPEED], speed)
        d[D_ITER_MAX] = max(d[D_ITER_MAX], iterations)
        d[D_CHANGE] = max(d[D_CHANGE], change if iterations else 0.0)
        if not landing:
            d[D_DT_MIN] = min(d[D_DT_MIN], dt)
            d[D_DT_MAX] = max(d[D_DT_MAX], dt)
        d[D_UNKNOWNS] = max(d[D_UNKNOWNS], n)
        self._check_elliptical(dt, speed)

    def _solve(self, n: int, dt: float):
        """The velocities of a step into ``w.u_new, w.v_new``: ``(iterations, converged, last
        change, why it failed or None)``."""
        w, num = self.w, self.num
        if n == 0:
            w.u_new[:] = 0.0
            w.v_new[:] = 0.0
            return 0, True, 0.0, None
        if num.solver == "mevp":
            w.u_new[:] = self.u
            w.v_new[:] = self.v
            w.uk[:] = self.u * (w.uid >= 0)
            w.vk[:] = self.v * (w.vid >= 0)
            w.s1[:], w.s2[:], w.s12[:] = self.s1, self.s2, self.s12
            before = numba.get_num_threads()
            numba.set_num_threads(self.loop_threads)
            try:
                change = self._mevp(dt)
            finally:
                numba.set_num_threads(before)
            w.u_new[:] = w.uk
            w.v_new[:] = w.vk
            self.mevp_residual = change
            if not math.isfinite(change):
                return num.mevp_iterations, False, change, "mEVP gave non-finite velocities"
            return num.mevp_iterations, True, change, None
        system = _PicardSystem(self, dt, n)
        x = np.zeros(n)
        kernels.gather(self.u, self.v, w.uid, w.vid, x)
        x, it, change, failed = implicit.iterate(system, x, num.tol, num.max_iter)
        if failed:
            return it, False, change, failed
        kernels.scatter(x, w.uid, w.vid, w.u_new, w.v_new)
        return it, change <= num.tol, change, None

    def _mevp(self, dt: float) -> float:
        """One mEVP solve of the step from the state in ``self.w`` (``grid.mevp.solve``): the
        largest velocity change of its last iteration."""
        m, w, ep, num = self.mesh, self.w, self.ep, self.num
        return mevp.solve(
            self.h,
            self.A,
            m.sea,
            m.uwater,
            m.vwater,
            w.uid,
            w.vid,
            self.u,
            self.v,
            w.uk,
            w.vk,
            w.tax,
            w.tay,
            w.uwu,
            w.vwu,
            w.uwv,
            w.vwv,
            ep,
            dt,
            num.mevp_alpha,
            num.mevp_beta,
            num.mevp_iterations,
            w.s1,
            w.s2,
            w.s12,
        )

    def _advect(self, dt: float) -> str | None:
        """h and A of the step's velocities into ``w.h_new, w.A_new`` (None), or why not."""
        m, prm, w = self.mesh, self.prm, self.w
        courant = kernels.outflow_courant(w.u_new, w.v_new, m.sea, dt, prm)
        if courant > 1.0:
            return f"the thickness would go negative (outflow Courant number {courant:.3g})"
        for q, out in ((self.h, w.h_new), (self.A, w.A_new)):
            kernels.face_densities(q, m.sea, w.u_new, w.v_new, dt, prm, w.ru, w.rv)
            kernels.continuity(q, m.sea, w.ru, w.rv, w.u_new, w.v_new, dt, prm, out)
        if w.h_new.min() < 0.0 or w.A_new.min() < 0.0:
            return f"the thickness would go negative (outflow Courant number {courant:.3g})"
        return None

    def _check_elliptical(self, dt: float, speed: float) -> None:
        if not (np.all(np.isfinite(self.u)) and np.all(np.isfinite(self.v)) and np.all(np.isfinite(self.h))):
            return self._fail(dt, "a non-finite velocity or thickness")
        if speed > self.num.max_speed:
            return self._fail(
                dt, f"a speed above grid.max_speed ({speed:.4g} m/s > {self.num.max_speed:g} m/s)"
            )
        if np.any(self.h[self.mesh.sea == 0] != 0.0):
            return self._fail(dt, "ice on a land cell")

    def viscosities_at(self, u, v):
        """The law's strength, viscosities, replacement pressure and strain rates at the velocities
        ``(u, v)`` (faces) and the step's h, A, into the work arrays (``grid.elliptical.viscosities``)."""
        m, w = self.mesh, self.w
        elliptical.viscosities(
            self.h, self.A, m.sea, m.uwater, m.vwater, u, v, self.ep,
            w.P, w.zeta, w.eta, w.P_r, w.e11, w.e22, w.e12, w.cok, w.eta_z,
        )  # fmt: skip

    # -- outputs ---------------------------------------------------------------------------------
    def _strain_and_stress(self):
        """Strength, viscosities, strain rates and the stress (the VP stress of the velocities under
        Picard, the iterated one under mEVP) on the cells; s12 at the corners."""
        w = self.w
        self.viscosities_at(self.u, self.v)
        s11, s22, s12 = np.zeros_like(self.h), np.zeros_like(self.h), np.zeros_like(self.s12)
        if self.num.solver == "mevp":
            s11[:] = 0.5 * (self.s1 + self.s2)
            s22[:] = 0.5 * (self.s1 - self.s2)
            s12[:] = self.s12
        else:
            elliptical.stresses(w.zeta, w.eta, w.P_r, w.e11, w.e22, w.e12, w.eta_z, s11, s22, s12)
        return s11, s22, s12

    def fields(self) -> dict:
        m, w = self.mesh, self.w
        s11, s22, s12 = self._strain_and_stress()
        uc, vc = np.zeros_like(self.h), np.zeros_like(self.h)
        elliptical.cell_velocities(self.u, self.v, self.h, self.ep, uc, vc)
        nyc = s12.shape[1]
        jn = (np.arange(m.ny) + 1) % nyc
        # corner values to centres: the mean of the four (s12) and of the four squares (e12)
        c12 = 0.25 * (s12[:-1, : m.ny] + s12[1:, : m.ny] + s12[:-1, jn] + s12[1:, jn])
        e12sq = 0.25 * (
            w.e12[:-1, : m.ny] ** 2 + w.e12[1:, : m.ny] ** 2 + w.e12[:-1, jn] ** 2 + w.e12[1:, jn] ** 2
        )
        ice = self.h > H_MIN
        shear = np.where(ice, np.sqrt((w.e11 - w.e22) ** 2 + 4.0 * e12sq), 0.0)
        div = np.where(ice, w.e11 + w.e22, 0.0)
        x, y = m.centres()
        sel = self._cells
        take = lambda a: np.ascontiguousarray(np.asarray(a, dtype=float).ravel()[sel])  # noqa: E731
        rho_i, h_ice = self.scene.physics.rho, self.scene.physics.h_ice
        return {
            "x": take(x),
            "y": take(y),
            "u": take(uc),
            "v": take(vc),
            # rho such that mass = rho h_ice dx^2, as the common contract has it
            "rho": take(rho_i * self.h / h_ice),
            "p": take(w.P),
            "eta": take(w.eta),
            "mass": take(rho_i * self.h * m.dx * m.dx),
            "area": np.full(self.n, m.dx * m.dx),
            "h": take(self.h),
            "A": take(self.A),
            "sigma_I": take(0.5 * (s11 + s22)),
            "sigma_II": take(np.sqrt(0.25 * (s11 - s22) ** 2 + c12**2)),
            "s11": take(s11),
            "s22": take(s22),
            "shear": take(shear),
            "div": take(div),
        }

    def diagnostics(self) -> dict:
        d, steps = self.diag, max(self.steps, 1)
        vol = float(self.h.sum())
        out = {
            "rheology": "elliptical",
            "solver": self.num.solver,
            "h_max_seen_m": float(d[D_RHO]),
            "speed_max_seen": float(d[D_SPEED]),
            "dt_min_s": float(d[D_DT_MIN]) if math.isfinite(d[D_DT_MIN]) else None,
            "dt_max_s": float(d[D_DT_MAX]),
            "iterations": int(self.ist[I_ITER]),
            "iterations_per_step": float(self.ist[I_ITER] / steps),
            "iterations_max": int(d[D_ITER_MAX]),
            "iterations_halved_attempts": int(self.ist[I_ITER_LOST]),
            "halvings": int(self.ist[I_HALVINGS]),
            "halvings_unconverged": int(self.ist[I_UNCONVERGED]),
            "last_change_max_m_per_s": float(d[D_CHANGE]),
            "unknowns_max": int(d[D_UNKNOWNS]),
            "volume_rel_change": (vol + float(d[D_REMOVED]) - self.mass0) / self.mass0 if self.mass0 else 0.0,
            "volume_removed_rel": float(d[D_REMOVED]) / self.mass0 if self.mass0 else 0.0,
            "A_max": float(self.A.max()),
            "threads": self.loop_threads,
        }
        if self.num.solver == "mevp":
            out["mevp_iterations"] = self.num.mevp_iterations
            out["mevp_residual_last_m_per_s"] = float(self.mevp_residual)
            out["mevp_gamma"] = float(self.mevp_gamma)
        return out


class _Work:
    def __init__(self, m):
        nx, ny, nyv = m.nx, m.ny, m.nyv
        nyc = m.ctype.shape[1]
        self.uid = np.full((nx + 1, ny), -1, np.int64)
        self.vid = np.full((nx, nyv), -1, np.int64)
        for name, shape in (("u", (nx + 1, ny)), ("v", (nx, nyv))):
            for k in (
                ("uk", "u_new", "ru", "tax", "uwu", "vwu")
                if name == "u"
                else ("vk", "v_new", "rv", "tay", "uwv", "vwv")
            ):
                setattr(self, k, np.zeros(shape))
        for k in ("P", "zeta", "eta", "P_r", "e11", "e22", "s1", "s2", "h_new", "A_new"):
            setattr(self, k, np.zeros((nx, ny)))
        self.e12 = np.zeros((nx + 1, nyc))
        self.eta_z = np.zeros((nx + 1, nyc))
        self.s12 = np.zeros((nx + 1, nyc))
        self.cok = np.zeros((nx + 1, nyc), np.int8)


def _face_positions(m):
    xu = m.x0 + m.dx * np.arange(m.nx + 1)[:, None] + 0.0 * np.arange(m.ny)[None, :]
    yu = m.y0 + m.dx * (np.arange(m.ny)[None, :] + 0.5) + 0.0 * xu
    xv = m.x0 + m.dx * (np.arange(m.nx)[:, None] + 0.5) + 0.0 * np.arange(m.nyv)[None, :]
    yv = m.y0 + m.dx * np.arange(m.nyv)[None, :] + 0.0 * xv
    return (xu, yu), (xv, yv)



class _PicardSystem:
    """The elliptical step's equations about an iterate, for ``grid.implicit.iterate``."""

    def __init__(self, sim: EllipticalSimulation, dt: float, n: int):
        self.sim, self.dt, self.n = sim, dt, n
        self.factorisations = 0

    def linearise(self, x, pressure_at_start: bool = False):
        s, w, m, ep = self.sim, self.sim.w, self.sim.mesh, self.sim.ep
        kernels.scatter(x, w.uid, w.vid, w.uk, w.vk)
        s.viscosities_at(w.uk, w.vk)
        rows, cols, vals, b, diag = elliptical.assemble(
            s.h,
            s.A,
            m.sea,
            m.uwater,
            m.vwater,
            w.uid,
            w.vid,
            s.u,
            s.v,
            w.uk,
            w.vk,
            w.tax,
            w.tay,
            w.uwu,
            w.vwu,
            w.uwv,
            w.vwv,
            ep,
            self.dt,
            self.n,
            w.zeta,
            w.eta,
            w.P_r,
            w.cok,
            w.eta_z,
        )
        return sp.csc_matrix((vals, (rows, cols)), shape=(self.n, self.n)), b, diag

    def solve(self, a, b):
        self.factorisations += 1
        return implicit.splu(a, permc_spec="COLAMD").solve(b)
