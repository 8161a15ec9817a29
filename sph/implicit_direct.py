"""The implicit step with a sparse direct solve of each Newton correction
(``sph.linear_solver = "direct"``), or with its factorisation kept as GMRES's preconditioner
(``"frozen_lu"``).

Why. With the elliptical law the viscosity of nearly rigid ice is ``zeta = (1 + k_t) P /
(2 delta_min)``, about 7e12 N s m^-1, and ``zeta dt / (rho_i h Delta^2)`` reaches 1e4-1e5 at steps
of minutes to an hour: the operator of the step (``sph.implicit_operator``) is then dominated by a
nearly incompressible, nearly rigid viscous coupling that the block-Jacobi preconditioner of
``sph.gmres`` does not see, and Newton's iteration stalls above its tolerance (docs/sph.md). An
exact solve of each correction has no such limit: Newton's convergence is then that of the
nonlinear problem alone.

The step is that of ``sph.implicit`` (the same residual, from the same compiled passes, the same
start ``v_n + dt a_n``, the same backtracking line search on |R|^2 and the same convergence test on
the largest residual, ``implicit_tol`` within ``implicit_max_iter`` corrections), with the
correction ``A_k d = R(w_k)`` solved by SuperLU (``scipy.sparse.linalg.splu``) on A_k assembled by
``sph.implicit_matrix``. The Newton loop and the time loop run in Python: each iteration costs a
factorisation, far more than the Python around it.

``linear_solver = "frozen_lu"`` (the elliptical law's default) keeps the factorisation and solves
the corrections after it by GMRES on the matrix-free operator (the compiled passes of
``sph.gmres``), right-preconditioned by it: the operator changes little from one correction, or
one step, to the next, and a few preconditioned iterations (a matrix-free product and two
triangular solves each) cost far less than a factorisation of A_k, which is made again only when
GMRES does not reach ``FROZEN_RTOL`` within ``FROZEN_MAX_ITER`` iterations and when the particles
were resorted. It is kept from one ``advance`` call to the next; what it was made from (the
positions, volumes and linearisation, the step) is part of the run's state, so a run resumed from
a checkpoint makes the same factor again and repeats an uninterrupted one bit for bit. Every step
is serial in scipy and each compiled pass gives the same bits on any number of threads, so the
result does not depend on it.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from . import implicit, implicit_matrix
from .gmres import gmres
from .implicit import (
    MAX_HALVINGS,
    V_DU,
    V_DV,
    V_RU,
    V_RV,
    V_SXX,
    V_SYY,
    V_TXY,
    V_UN,
    V_UP,
    V_VN,
    V_VP,
    V_WU,
    V_WV,
    V_ZU,
    V_ZV,
)
from .implicit_operator import diagonal_blocks, divergence_pass, field_terms, gradient_pass, kernel_gradients
from .neighbours import permute, resort_and_relist
from .stepping import (
    CODE_GRID,
    CODE_OK,
    CODE_SOLVE,
    close_step,
    first_flagged,
    landing_step,
    max_signal_speed,
    planned_step,
)

#: SuperLU's column ordering: the minimum degree on A^T + A (A's pattern is symmetric: particle i
#: couples to j as j to i) fills in less than COLAMD on these matrices (docs/sph.md)
PERMC_SPEC = "MMD_AT_PLUS_A"

#: A step whose Newton iteration does not converge is taken again from its start at half the
#: length, up to this many times (an eighth of the planned step) before the run stops; each step
#: after one that converged may double again up to the planned one. Newton's basin shrinks as
#: the particles get finer (the 3.75 km nares_marquis pack failed its first hour at 900 and at
#: 450 s, docs/strait.md); a shorter step starts nearer the answer (v_n + dt a_n).
RETRY_HALVINGS = 3

#: ``linear_solver = "frozen_lu"``: GMRES on the matrix-free operator, right-preconditioned by the
#: last factorisation, must bring the correction's residual below this fraction of |R| (an
#: inexact Newton step; Newton's own test on the true residual decides convergence, so this only
#: trades corrections for factorisations: 0.1 ran the nares_marquis day fastest of 1e-4, 1e-2
#: and 0.1, docs/sph.md) ...
FROZEN_RTOL = 0.1
#: ... within this many iterations, or the operator is assembled and factorised afresh
FROZEN_MAX_ITER = 10


def assemble(sim, dt: float) -> sp.csr_matrix:
    """The Newton operator ``A_k`` (2N x 2N, unknowns interleaved ``(u_0, v_0, u_1, ...)``) at the
    linearisation point in ``sim.co`` (``sph.implicit.evaluate_residual`` sets it) for a step of
    ``dt`` seconds: ``I - dt (-m D T G + B)`` (``sph.implicit_matrix``)."""
    return operator_at(sim.x, sim.y, sim.vol, sim.co, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, dt)


def operator_at(x, y, vol, co, nl_start, nl, nl_img, nl_g, prm, dt: float) -> sp.csr_matrix:
    """:func:`assemble` from the arrays it reads: the particles' positions and volumes, the
    linearisation ``co``, the neighbour lists with their kernel gradients ``nl_g``."""
    n = x.shape[0]
    entries = implicit_matrix.PER_ENTRY * (int(nl_start[n]) + n)
    g_row, g_col = np.empty(entries, np.int64), np.empty(entries, np.int64)
    d_row, d_col = np.empty(entries, np.int64), np.empty(entries, np.int64)
    g_val, d_val = np.empty(entries), np.empty(entries)
    implicit_matrix.gradient_and_divergence_entries(
        x, y, vol, nl_start, nl, nl_img, nl_g, prm, g_row, g_col, g_val, d_row, d_col, d_val
    )
    t_val, b_val = np.empty((n, 3, 4)), np.empty((n, 2, 2))
    implicit_matrix.stress_and_local_blocks(prm, co, t_val, b_val)
    G = sp.csr_matrix((g_val, (g_row, g_col)), shape=(4 * n, 2 * n))
    D = sp.csr_matrix((d_val, (d_row, d_col)), shape=(2 * n, 3 * n))
    diag = np.arange(n + 1)
    T = sp.bsr_matrix((t_val, diag[:-1], diag), shape=(3 * n, 4 * n)).tocsr()
    B = sp.bsr_matrix((b_val, diag[:-1], diag), shape=(2 * n, 2 * n)).tocsr()
    return (sp.identity(2 * n, format="csr") - dt * (D @ (T @ G) + B)).tocsr()


def _residual(sim, dt):
    """``sph.implicit.evaluate_residual`` at the current iterate ``(sim.u, sim.v)``, the previous
    one in ``vec[V_UP], vec[V_VP]``: ``(max |R|, sum R.R)``, the model's R in ``vec[V_RU], vec[V_RV]``."""
    vec = sim.vec
    return implicit.evaluate_residual(
        sim.x,
        sim.y,
        sim.u,
        sim.v,
        vec[V_UP],
        vec[V_VP],
        vec[V_UN],
        vec[V_VN],
        sim.rho,
        sim.vol,
        sim.vpm,
        sim.apm,
        sim.nl_start,
        sim.nl,
        sim.nl_img,
        sim.nl_g,
        sim.prm,
        sim.segs,
        sim.arcs,
        dt,
        sim.co,
        vec[V_SXX],
        vec[V_SYY],
        vec[V_TXY],
        vec[V_RU],
        vec[V_RV],
        sim.red,
    )


def _direct_correction(sim, dt, frozen: bool = False):
    """The Newton correction into ``vec[V_DU], vec[V_DV]`` by SuperLU on the assembled A_k; with
    ``frozen``, first by GMRES preconditioned with the factorisation kept from an earlier
    correction (:func:`_frozen_gmres`), factorising afresh only when that fails. Returns the
    GMRES iterations taken (0 for a fresh factorisation)."""
    vec = sim.vec
    n = sim.n
    r = np.empty(2 * n)
    r[0::2] = vec[V_RU]
    r[1::2] = vec[V_RV]
    kept = sim.frozen_lu
    # the factor is of the particles in their stored order: a resort (ist[1] counts them) voids it
    if frozen and kept is not None and sim.lu_meta[1] == float(sim.ist[1]) and kept.shape[0] == 2 * n:
        d, iters = _frozen_gmres(sim, dt, kept, r)
        if d is not None:
            vec[V_DU] = d[0::2]
            vec[V_DV] = d[1::2]
            return iters
    lu = splu(assemble(sim, dt).tocsc(), permc_spec=PERMC_SPEC)
    if frozen:
        remember(sim, dt, lu)
    d = lu.solve(r)
    vec[V_DU] = d[0::2]
    vec[V_DV] = d[1::2]
    return 0


def remember(sim, dt: float, lu) -> None:
    """Keep ``lu``, the factorisation of ``A_k`` for a step of ``dt`` at the current state, with
    what it was made from (the positions, volumes and linearisation in ``sim.lu_xyv``,
    ``sim.lu_co``, ``sim.lu_meta``: part of the run's state, so a checkpoint carries them)."""
    sim.frozen_lu = lu
    sim.lu_xyv[0] = sim.x
    sim.lu_xyv[1] = sim.y
    sim.lu_xyv[2] = sim.vol
    sim.lu_co[:] = sim.co
    sim.lu_meta[:] = (dt, float(sim.ist[1]))


def recall(sim) -> None:
    """Make the kept factorisation again from its recipe when ``sim`` has none in memory (a run
    restored from a checkpoint) and the recipe belongs to the particles' present sort: the same
    matrix from the same numbers, so the same factor, and the resumed run repeats the
    uninterrupted one bit for bit."""
    if sim.frozen_lu is not None or sim.lu_meta[1] != float(sim.ist[1]):
        return
    x, y, vol = sim.lu_xyv
    nl_g = np.empty_like(sim.nl_g)
    kernel_gradients(x, y, sim.nl_start, sim.nl, sim.nl_img, sim.prm, nl_g)
    A = operator_at(x, y, vol, sim.lu_co, sim.nl_start, sim.nl, sim.nl_img, nl_g, sim.prm, float(sim.lu_meta[0]))
    sim.frozen_lu = splu(A.tocsc(), permc_spec=PERMC_SPEC)


def _apply(sim, dt, z):
    """``A_k z`` the matrix-free way (the compiled passes GMRES uses), interleaved in and out."""
    vec = sim.vec
    zu, zv, wu, wv = vec[V_ZU], vec[V_ZV], vec[V_WU], vec[V_WV]
    zu[:] = z[0::2]
    zv[:] = z[1::2]
    gradient_pass(sim.x, sim.y, zu, zv, zu, zv, sim.rho, sim.vol, sim.vpm, sim.apm, sim.nl_start, sim.nl,
                  sim.nl_img, sim.nl_g, sim.prm, sim.segs, sim.arcs, dt, False, sim.co, vec[V_SXX], vec[V_SYY],
                  vec[V_TXY])  # fmt: skip
    divergence_pass(sim.x, sim.y, zu, zv, zu, zv, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, dt, False,
                    sim.co, vec[V_SXX], vec[V_SYY], vec[V_TXY], wu, wv, sim.red)  # fmt: skip
    w = np.empty_like(z)
    w[0::2] = wu
    w[1::2] = wv
    return w


def _frozen_gmres(sim, dt, lu, r):
    """``A_k d = r`` by GMRES on the matrix-free A_k, right-preconditioned by the factorisation
    ``lu`` of an earlier A (the same particles in the same order, a little earlier in the step or
    in the run), to ``FROZEN_RTOL`` within ``FROZEN_MAX_ITER`` iterations (modified Gram-Schmidt,
    no restart). Returns ``(d, iterations)``, or ``(None, iterations)`` when it did not get there."""
    beta = float(np.linalg.norm(r))
    if beta == 0.0:
        return np.zeros_like(r), 0
    m = FROZEN_MAX_ITER
    basis = [r / beta]
    pre = []
    hess = np.zeros((m + 1, m))
    rhs = np.zeros(m + 1)
    rhs[0] = beta
    for j in range(m):
        pre.append(lu.solve(basis[j]))
        w = _apply(sim, dt, pre[j])
        for i in range(j + 1):
            hess[i, j] = float(w @ basis[i])
            w -= hess[i, j] * basis[i]
        hess[j + 1, j] = float(np.linalg.norm(w))
        y, *_ = np.linalg.lstsq(hess[: j + 2, : j + 1], rhs[: j + 2], rcond=None)
        left = float(np.linalg.norm(hess[: j + 2, : j + 1] @ y - rhs[: j + 2]))
        if left <= FROZEN_RTOL * beta or hess[j + 1, j] == 0.0:
            return sum(c * z for c, z in zip(y, pre)), j + 1
        basis.append(w / hess[j + 1, j])
    return None, m


def _gmres_correction(sim, dt, forcing):
    """The correction as ``sph.implicit.implicit_step`` takes it (block-Jacobi GMRES to the
    relative residual ``forcing``): for measuring the two solvers side by side. Returns the
    GMRES iterations."""
    v = sim.vec
    diagonal_blocks(sim.x, sim.y, sim.vol, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, dt, sim.co)
    return gmres(
        sim.x,
        sim.y,
        sim.rho,
        sim.vol,
        sim.vpm,
        sim.apm,
        sim.nl_start,
        sim.nl,
        sim.nl_img,
        sim.nl_g,
        sim.prm,
        sim.segs,
        sim.arcs,
        dt,
        sim.co,
        v[V_RU],
        v[V_RV],
        v[V_DU],
        v[V_DV],
        v[implicit.V_ZU],
        v[implicit.V_ZV],
        v[implicit.V_WU],
        v[implicit.V_WV],
        v[V_SXX],
        v[V_SYY],
        v[V_TXY],
        sim.kb,
        sim.hs,
        sim.red,
        forcing,
    )


def implicit_step(
    sim, dt: float, t: float, out: np.ndarray, solver: str = "direct", history: list | None = None
) -> bool:
    """One implicit step of ``sim`` at its current positions, as ``sph.implicit.implicit_step``
    (the same arguments held by ``sim``; ``t`` the time the step ends at), each correction by
    ``solver``: ``"direct"`` (SuperLU), ``"frozen_lu"`` (GMRES preconditioned by a kept SuperLU
    factorisation, :func:`_direct_correction`) or ``"gmres"`` (the compiled step's own, with its
    Eisenstat-Walker forcing; for measurements). ``history``, if given, receives the largest
    residual (m s^-1) at the start and after each correction."""
    prm, vec = sim.prm, sim.vec
    u, v = sim.u, sim.v
    un, vn, up, vp, du, dv = vec[V_UN], vec[V_VN], vec[V_UP], vec[V_VP], vec[V_DU], vec[V_DV]
    kernel_gradients(sim.x, sim.y, sim.nl_start, sim.nl, sim.nl_img, prm, sim.nl_g)
    implicit.start_step(sim.rho, prm.mass, sim.vol, u, v, un, vn, up, vp)
    if prm.field_forcing:
        field_terms(sim.x, sim.y, sim.rho, sim.vpm, sim.apm, prm, t, sim.co)
    u += dt * sim.ax
    v += dt * sim.ay
    res, ss = _residual(sim, dt)
    if history is not None:
        history.append(res)
    krylov = 0
    it = 0
    forcing = prm.krylov_rtol
    ss_last = ss
    while res > prm.implicit_tol and it < prm.implicit_max_iter:
        if solver in ("direct", "frozen_lu"):
            krylov += _direct_correction(sim, dt, frozen=solver == "frozen_lu")
        else:
            if it > 0:
                ew = 0.9 * ss / ss_last
                safe = 0.9 * forcing * forcing
                forcing = min(prm.krylov_rtol, max(ew, safe if safe > 0.1 else 0.0, 0.5 * prm.implicit_tol / res))
            krylov += _gmres_correction(sim, dt, forcing)
        ss_last = ss
        # Backtracking on |R|^2, as the compiled step (Armijo, at most MAX_HALVINGS halvings).
        lam = 1.0
        up[:] = u
        vp[:] = v
        u += du
        v += dv
        res_new, ss_new = _residual(sim, dt)
        halvings = 0
        while not ss_new <= (1.0 - 1e-4 * lam) ** 2 * ss and halvings < MAX_HALVINGS:
            lam *= 0.5
            u -= lam * du
            v -= lam * dv
            res_new, ss_new = _residual(sim, dt)
            halvings += 1
        res, ss = res_new, ss_new
        it += 1
        if history is not None:
            history.append(res)
    out[implicit.O_ITER] = it
    out[implicit.O_KRYLOV] = krylov
    out[implicit.O_RES] = res
    return res <= prm.implicit_tol


def advance(sim, t_target: float, max_steps: int):
    """``sph.implicit.advance`` with the direct solve: up to ``max_steps`` implicit steps of
    ``sim`` towards ``t_target``, landing on it exactly. Returns ``(steps_taken, code, internal
    index of the failing particle)``; the neighbour lists are updated on ``sim``."""
    prm, st, ist, idiag, red = sim.prm, sim.st, sim.ist, sim.idiag, sim.red
    # The factorisation is kept from one call to the next (outputs are hourly, the step 900 s: a
    # fresh one each call was a quarter of the 28-day nares_marquis run); a run restored from a
    # checkpoint (taken between calls) makes it again from its recipe.
    if sim.num.linear_solver == "frozen_lu":
        recall(sim)
    taken = 0
    fastest = max_signal_speed(sim.rho, sim.u, sim.v, prm)
    out = np.zeros(3)
    shrink = 1.0  # the planned step's fraction taken after a failure: halved on each, doubled back on success
    while taken < max_steps and st[0] < t_target:
        t = float(st[0])
        planned = planned_step(prm, fastest, st[1])
        st[1] = planned
        dt, landing = landing_step(t, planned * shrink, t_target)
        if implicit._displacement(sim.x, sim.y, sim.x_ref, sim.y_ref) > 0.25 * prm.skin * prm.skin:
            ok, sim.cell_start, sim.nl, sim.nl_img, sim.nl_g = resort_and_relist(
                sim.x,
                sim.y,
                sim.u,
                sim.v,
                sim.ax,
                sim.ay,
                sim.rho,
                sim.drho,
                sim.order,
                sim.x_ref,
                sim.y_ref,
                sim.pcell,
                sim.cell_start,
                sim.keys,
                sim.perm,
                sim.scratch_f,
                sim.scratch_i,
                sim.grid_f,
                sim.grid_i,
                sim.nl_start,
                sim.nl,
                sim.nl_img,
                sim.nl_g,
                prm,
            )
            if not ok:
                return taken, CODE_GRID, 0
            for a in (sim.p, sim.eta) + ((sim.vpm, sim.apm) if prm.field_forcing else ()):
                permute(a, sim.perm, sim.scratch_f)
            ist[1] += 1
        t_end = t_target if landing else t + dt
        converged = implicit_step(sim, dt, t_end, out, solver=sim.num.linear_solver)
        idiag[implicit.I_STEPS] += 1
        idiag[implicit.I_ITER_SUM] += out[implicit.O_ITER]
        idiag[implicit.I_ITER_MAX] = max(idiag[implicit.I_ITER_MAX], out[implicit.O_ITER])
        idiag[implicit.I_KRY_SUM] += out[implicit.O_KRYLOV]
        idiag[implicit.I_KRY_MAX] = max(idiag[implicit.I_KRY_MAX], out[implicit.O_KRYLOV])
        if not converged and shrink > 0.5**RETRY_HALVINGS:
            # Nothing of the step has been kept yet (the positions and densities change in
            # _finish): start it again from v_n at half the length.
            sim.u[:] = sim.vec[V_UN]
            sim.v[:] = sim.vec[V_VN]
            shrink *= 0.5
            idiag[implicit.I_RETRIES] += 1
            continue
        if not converged:
            st[1] = planned * shrink  # the step that failed, for the run's message
            r = out[implicit.O_RES]
            idiag[implicit.I_RES_MAX] = max(idiag[implicit.I_RES_MAX], r) if math.isfinite(r) else r
            red[0, 0] = r
            return taken, CODE_SOLVE, 0
        idiag[implicit.I_RES_MAX] = max(idiag[implicit.I_RES_MAX], out[implicit.O_RES])
        implicit._finish(
            sim.x,
            sim.y,
            sim.u,
            sim.v,
            sim.rho,
            sim.apm,
            sim.p,
            sim.eta,
            sim.ax,
            sim.ay,
            sim.drho,
            sim.co,
            sim.vec[V_UN],
            sim.vec[V_VN],
            sim.segs,
            sim.arcs,
            sim.verts,
            prm,
            dt,
            sim.flags,
            red,
        )
        shrink = min(1.0, 2.0 * shrink)
        n_bad, err_hi, fastest = close_step(red, sim.diag, dt, landing)
        st[0] = t_target if landing else t + dt
        st[2] = dt
        ist[0] += 1
        taken += 1
        if n_bad > 0:
            code, i = first_flagged(sim.flags)
            return taken, code, i
    return taken, CODE_OK, 0
