"""One step of the grid method: backward Euler in every term, solved by a nonlinear iteration.

Given the density rho_n and face velocities w_n, the step finds w = w_{n+1} such that, on every
active face,

    M/dt (w - w_n) = -h div sigma(P(rho*), eta(P(rho*), edot(w)))  + Coriolis(w) + a (tau_a + water(w))
    rho* = rho_n - dt/dx div(rho_f w)                                  (the continuity update)

then moves the mass with exactly that continuity update, rho_{n+1} = rho*. Nothing is explicit
but the wind, which does not depend on the ice, so no stability limit binds the step: not the
sound speed of Eq. 9 (about 30 m/s: an explicit step would need dt < 240 s at 7 km), not Eq. 34
(0.45 s for eta_max = 1e11), not the water drag or Coriolis. The step is set by advection
(``grid.C``) and accuracy in time (``grid.dt_max``).

The iteration (k = 0, 1, ...; w^0 = w_n) linearises about w^k and solves one sparse system:

* pressure by Newton: ``P^{k+1} = P(rho^k) + c^2(rho^k) (rho^{k+1} - rho^k)``, rho^k the continuity
  update with w^k, the change of rho linear in w^{k+1} through the continuity equation with the
  face densities of w^k (for the limited scheme their limiter and Courant number are lagged
  too). This is a grad-div term in the operator, a bulk viscosity ``dt c^2 rho`` that makes the
  elastic pressure implicit; below rho_0 (P = 0) the slope is 0, within 2 % under rho_0 that of
  rho_0;
* the viscous-plastic stress of Eq. 7-8 and the coast's Coulomb law by Picard: eta and the
  coast's coefficient K = mu sigma_nn / |v_t| from w^k, the stress linear in w^{k+1}, the
  iterates mixed by Anderson acceleration (``solve_step``). Newton on each point's own strain
  component, with a line search, diverged or crawled and was removed (docs/grid.md);
* Coriolis and the water drag enter as they are: linear, implicit, each face coupled to its four
  cross neighbours (C grid).

At convergence every lagged quantity equals its value at w, so the solution is the backward
Euler step of the full nonlinear equations; the iteration stops when no face velocity changed by
more than ``grid.tol`` in an iteration; after ``grid.max_iter`` iterations, or ``STALL`` without
a new smallest change, it reports the step unconverged and ``grid.solver`` halves the step.
The system is nonsymmetric (Coriolis, the sin b part of the drag) and badly scaled (eta_max dt /
(rho h dx^2) is about 1e4 at 7 km); it is solved directly, SuperLU (``scipy.sparse.linalg.splu``)
after scaling each row by its diagonal. docs/grid.md has the measured costs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from . import kernels, momentum

#: an iteration that has not found a smaller largest change for this many iterations has stalled:
#: the step is reported unconverged at once (the solver then halves it) instead of at grid.max_iter
#: (the jammed corner at dt = 1 h stalls so: its largest change hovers without falling; docs/grid.md)
STALL = 15


@dataclass
class StepReport:
    iterations: int
    converged: bool
    last_change: float   # largest face velocity change of the last iteration, m/s
    n_unknowns: int
    ok: bool = True
    reason: str = ""
    factorisations: int = 0


class Work:
    """Scratch arrays of the iteration, allocated once per simulation."""

    def __init__(self, mesh):
        nx, ny, nyv = mesh.nx, mesh.ny, mesh.nyv
        nyc = mesh.ctype.shape[1]
        self.uid = np.full((nx + 1, ny), -1, np.int64)
        self.vid = np.full((nx, nyv), -1, np.int64)
        self.ru = np.zeros((nx + 1, ny))
        self.rv = np.zeros((nx, nyv))
        self.uk = np.zeros((nx + 1, ny))
        self.vk = np.zeros((nx, nyv))
        self.up = np.zeros((nx + 1, ny))   # the velocities the pressure is linearised about
        self.vp = np.zeros((nx, nyv))
        self.rho_k = np.zeros((nx, ny))
        self.p = np.zeros((nx, ny))
        self.slope = np.zeros((nx, ny))
        self.d = np.zeros((nx, ny))
        self.eta = np.zeros((nx, ny))
        self.exy = np.zeros((nx + 1, nyc))
        self.exy_ok = np.zeros((nx + 1, nyc), np.int8)
        self.kz = np.zeros((nx + 1, nyc))


class _System:
    """The equations of one step about an iterate: assembled, solved, their residual."""

    def __init__(self, mesh, prm, work, rho_n, u_n, v_n, dt, n):
        self.m, self.prm, self.wk = mesh, prm, work
        self.rho_n, self.u_n, self.v_n, self.dt, self.n = rho_n, u_n, v_n, dt, n

    def linearise(self, x, pressure_at_start: bool = False):
        """The (row-scaled) matrix, right-hand side and row scales about the iterate x.

        ``pressure_at_start`` linearises the pressure about rho_n instead of the continuity update
        of x: ``P = P(rho_n) - dt c^2(rho_n) div(rho_f w)``, the first iteration's (x = w_n, whose
        continuity update can overshoot far when the ice is jamming)."""
        m, prm, wk, dt = self.m, self.prm, self.wk, self.dt
        kernels.scatter(x, wk.uid, wk.vid, wk.uk, wk.vk)
        kernels.face_densities(self.rho_n, m.sea, wk.uk, wk.vk, dt, prm, wk.ru, wk.rv)
        if pressure_at_start:
            wk.rho_k[:] = self.rho_n
            wk.up[:] = 0.0
            wk.vp[:] = 0.0
        else:
            kernels.continuity(self.rho_n, m.sea, wk.ru, wk.rv, wk.uk, wk.vk, dt, prm, wk.rho_k)
            wk.up[:] = wk.uk
            wk.vp[:] = wk.vk
        momentum.linearise(wk.rho_k, m.sea, wk.uk, wk.vk, wk.uid, wk.vid, m.ctype, m.cnx, m.cny, prm,
                           wk.p, wk.slope, wk.d, wk.eta, wk.exy, wk.exy_ok)
        momentum.corner_coefficients(wk.rho_k, m.sea, wk.uk, wk.vk, wk.uid, wk.vid, m.ctype, m.cnx, m.cny,
                                     prm, wk.p, wk.d, wk.eta, wk.exy, wk.exy_ok, wk.kz)
        rows, cols, vals, b, diag = momentum.assemble(
            self.rho_n, wk.rho_k, m.sea, wk.ru, wk.rv, self.u_n, self.v_n, wk.up, wk.vp, wk.uid, wk.vid,
            m.ctype, m.cnx, m.cny, prm, dt, self.n, wk.p, wk.slope, wk.d, wk.eta, wk.kz)
        return sp.csc_matrix((vals, (rows, cols)), shape=(self.n, self.n)), b, diag

    factorisations = 0
    fallbacks = 0

    def solve(self, a, b):
        """``a x = b`` by a fresh LU factorisation: SuperLU with the minimum-degree ordering of
        ``a + a^T`` (the pattern is symmetric) and threshold pivoting that prefers the diagonal
        (the rows are scaled by it): the fastest of the orderings and solvers tried, all giving
        the same iterates (docs/grid.md, "The implicit step")."""
        self.factorisations += 1
        try:
            return splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1,
                        options={"SymmetricMode": True}).solve(b)
        except RuntimeError:   # a zero pivot the diagonal-preferring order met: full partial pivoting
            self.fallbacks += 1
            return splu(a, permc_spec="COLAMD").solve(b)


def solve_step(mesh, prm, work: Work, rho_n, u_n, v_n, dt: float, tol: float, max_iter: int,
               u_out, v_out, depth: int = 3) -> StepReport:
    """The velocities of one step into ``u_out, v_out`` (see the module docstring).

    The Picard map ``x -> G(x)`` (linearise about x, solve) is accelerated by Anderson mixing
    over the last ``depth`` iterates (Walker & Ni 2011): the next iterate is the combination of
    the last maps that minimises the least-squares norm of the combined changes ``G(x) - x``.
    When an iteration's largest change grew, the history is dropped and the plain Picard step
    taken (a safeguard: mixing across a switch of the plastic or Coulomb branches can diverge)."""
    wk = work
    n = kernels.number_unknowns(rho_n, mesh.uwater, mesh.vwater, prm, wk.uid, wk.vid)
    if n == 0:
        u_out[:] = 0.0
        v_out[:] = 0.0
        return StepReport(0, True, 0.0, 0)
    system = _System(mesh, prm, wk, rho_n, u_n, v_n, dt, n)
    x = np.zeros(n)
    kernels.gather(u_n, v_n, wk.uid, wk.vid, x)
    x, it, change, failed = iterate(system, x, tol, max_iter, depth)
    if failed:
        return StepReport(it, False, change, n, ok=False, reason=failed)
    kernels.scatter(x, wk.uid, wk.vid, u_out, v_out)
    return StepReport(it, change <= tol, change, n, factorisations=system.factorisations)


def iterate(system, x, tol: float, max_iter: int, depth: int = 3):
    """The Picard iteration ``x -> G(x)`` (``system.linearise(x, first)`` then ``system.solve``)
    from x, with Anderson mixing over the last ``depth`` iterates (see :func:`solve_step`).

    Returns ``(x, iterations, last change, why it failed or "")``; shared by the Mohr-Coulomb
    step and the elliptical law's (``grid.solver_elliptical``)."""
    change = best = np.inf
    it = restarts = it_best = 0
    xs, fs = [], []
    while it < max_iter and it - it_best < STALL:
        try:
            a, b, _ = system.linearise(x, pressure_at_start=it == 0)
            g = system.solve(a, b)
        except RuntimeError as err:   # an exactly singular matrix
            return x, it, change, f"the linear solve failed ({err})"
        it += 1
        if not np.all(np.isfinite(g)):
            return x, it, change, "the linear solve gave non-finite velocities"
        f = g - x
        grew = change < np.inf and float(np.max(np.abs(f))) > change
        change = float(np.max(np.abs(f)))
        if change < best:
            best, it_best = change, it
        if change <= tol:
            x = g
            break
        if grew:       # mixing made things worse: forget the history, take the plain Picard step
            xs, fs = [], []
            restarts += 1
        xs.append(x)
        fs.append(f)
        if len(fs) > depth + 1:
            xs.pop(0)
            fs.pop(0)
        x = g
        if depth > 0 and len(fs) > 1:
            df = np.column_stack([fs[k + 1] - fs[k] for k in range(len(fs) - 1)])
            dg = np.column_stack([(xs[k + 1] + fs[k + 1]) - (xs[k] + fs[k]) for k in range(len(fs) - 1)])
            gamma = np.linalg.lstsq(df, f, rcond=None)[0]
            x = g - dg @ gamma
    return x, it, change, ""
