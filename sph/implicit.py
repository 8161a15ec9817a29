"""The implicit step (``sph.stress = "implicit"``): backward Euler in the velocity, with the
viscous-plastic stress, the pressure, Coriolis, water drag and the walls taken at the end of
the step.

Why. The explicit scheme (``sph.kernels``) evaluates the Mohr-Coulomb stress of Eqs. 7-8 from
the velocity it already has. Its eta_max branch is a viscosity of 1e10-1e11 kg m^-1 s^-1,
stable explicitly only below Eq. 34's ``dt < Delta^2 rho / eta_max`` (0.36 s at 1e11); above
it the branch cannot hold: the strain rate the step itself makes grows until eta leaves the
cap for the plastic branch, whose deviator has the full yield magnitude P sin(phi) in whatever
direction the step's noise points. Jammed ice then creeps at a speed set by the step
(docs/corner_coast.md). Sea-ice models treat the viscous-plastic stress implicitly (Hibler
1979; Zhang & Hibler 1997; Lemieux et al. 2010): so does this step.

The step, from ``(r_n, v_n, rho_n)``::

    v_{n+1} = v_n + dt a(v_{n+1}),   rho_{n+1} = rho_n (1 - dt div v_{n+1}),   r_{n+1} = r_n + dt v_{n+1}

where ``a(w)`` is the acceleration of Eqs. 22-23 at the positions r_n (kernel gradients are
computed once per step) with every velocity-dependent term at ``w``:

* the stress of Eq. 7, ``sigma = P(rho(w)) delta - 2 eta(w) (edot(w) - tr edot / 2)``: edot from
  Eq. 24 with w, eta from Eq. 8, and P from Eq. 9 at the density the step ends with,
  ``rho(w) = rho_n (1 - dt div w)`` (Eq. 19 by backward Euler). The pressure is implicit
  because it is elastic here (a sound speed of about 30 m/s): explicitly it bounds the step by
  the CFL condition (Eq. 29) near C = 1;
* Coriolis and water drag at w; wind drag (velocity-independent);
* the walls at the end of the step (``sph.walls.implicit_wall_terms``): the spring with the gap
  the particle will have (explicitly its 520 s period bounds dt below about 165 s), Coulomb
  friction with the lagged velocity.

Then positions move with v_{n+1} (symplectic Euler: velocity first).

The nonlinear solve. At iterate ``w_k`` the residual is ``R(w_k) = v_n + dt a(w_k) - w_k``,
computed exactly (all nonlinear terms at w_k). The correction solves ``A_k d = R(w_k)`` with the
operator linearised at w_k:

* the viscosities eta(w_k) lagged (Picard, as Hibler 1979);
* the pressure linearised (Newton): ``P(rho(w)) ~ P_k - zeta_k (div w - div w_k)`` with
  ``zeta_k = c^2(rho_k) rho_n dt``, c the sound speed of Eq. 9 (zero below rho_0), a bulk
  viscosity of the step's making;
* Coriolis, drag and the walls' springs exactly (they are linear); friction with its lagged
  coefficient ``mu |F_n| / |w_t,k|``.

So ``A_k d = d - dt (D(sigma_k(d)) + B_k d)``, with D the SPH stress divergence (Eq. 21's
symmetric form, as the explicit force pass) and B_k the local 2 x 2 blocks. It is solved
matrix-free by GMRES (restart length ``krylov_dim``, relative tolerance ``krylov_rtol``), right
preconditioned by the inverses of A_k's 2 x 2 diagonal blocks, on the same neighbour lists and
kernel gradients as the explicit passes. ``w_{k+1} = w_k + d``, from ``w_0 = v_n``, until the
largest ``|R|`` over the particles is below ``implicit_tol`` (m s^-1): the velocity error of
the step, since A_k is I plus a dissipative operator. A solve that has not converged after
``implicit_max_iter`` corrections stops the run as unstable, with the residual.

Determinism. Every loop over particles runs over the same fixed chunks as the explicit
passes, each particle's sums in list order, and every dot product is summed per chunk and
then over the chunks in order, so the result does not depend on the number of threads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .gmres import gmres
from .implicit_operator import (
    ETA,
    PK,
    RHOK,
    diagonal_blocks,
    divergence_pass,
    field_terms,
    gradient_pass,
    kernel_gradients,
)
from .jit import parallel, serial
from .neighbours import permute, resort_and_relist
from .stepping import (
    CODE_GRID,
    CODE_OK,
    CODE_SOLVE,
    chunk,
    chunk_max,
    chunk_sum,
    close_step,
    first_flagged,
    landing_step,
    max_signal_speed,
    particle_code,
    planned_step,
    signal_speed,
    tally,
)

# Rows of the per-particle work vectors ``vec`` (each passed on as its own 1D array).
V_UN, V_VN, V_RU, V_RV, V_DU, V_DV, V_ZU, V_ZV, V_WU, V_WV, V_SXX, V_SYY, V_TXY, V_UP, V_VP = range(15)
N_VEC = 15
# ``out`` of ``implicit_step``: corrections taken, Krylov iterations, final max |R| (m/s).
O_ITER, O_KRYLOV, O_RES = range(3)

#: the line search halves a correction at most this many times
MAX_HALVINGS = 8


# -- one step ------------------------------------------------------------------------------------

@serial
def _copy(u, v, cu, cv):
    """``(cu, cv) = (u, v)``."""
    for i in range(u.shape[0]):
        cu[i] = u[i]
        cv[i] = v[i]


@serial
def _add_scaled(u, v, du, dv, s):
    """``(u, v) += s (du, dv)``."""
    for i in range(u.shape[0]):
        u[i] += s * du[i]
        v[i] += s * dv[i]


@serial
def start_step(rho, mass, vol, u, v, un, vn, up, vp):
    """The volumes ``m / rho_n`` into ``vol``, and v_n = (u, v) kept in (un, vn) and (up, vp)."""
    for i in range(u.shape[0]):
        vol[i] = mass / rho[i]
    _copy(u, v, un, vn)
    _copy(u, v, up, vp)


@serial
def evaluate_residual(x, y, u, v, up, vp, un, vn, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt,
                      co, sxx, syy, txy, ru, rv, red):
    """The residual R at the iterate (u, v), which becomes the linearisation point (``co``);
    ``(up, vp)`` the previous iterate. Returns ``(max |R|, sum R.R)``."""
    gradient_pass(x, y, u, v, up, vp, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt, True, co,
                  sxx, syy, txy)
    divergence_pass(x, y, u, v, un, vn, nl_start, nl, nl_img, nl_g, prm, dt, True, co, sxx, syy, txy, ru, rv, red)
    return chunk_max(red, 0), chunk_sum(red, 1)


@serial
def implicit_step(x, y, u, v, ax, ay, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt, t, co, vec,
                  kb, hs, red, out):
    """One implicit step at the current positions: ``(u, v)`` from v_n to v_{n+1} in place, and
    ``co[RHOK]``, ``co[PK]``, ``co[ETA]`` the density, pressure and viscosity it ends with.

    The iteration starts from ``v_n + dt a_n`` (``ax, ay``: the last step's mean acceleration),
    and solves each linear model to the Eisenstat-Walker forcing term, at most ``krylov_rtol``.

    ``vec`` holds the work vectors (rows ``V_*``); ``vec[V_UN], vec[V_VN]`` keep v_n. Returns True
    when the largest residual fell below ``prm.implicit_tol``; ``out`` holds the linearisations
    taken, the GMRES iterations and the final largest |R| (m s^-1). ``t``: the time the step ends
    at (the field's wind); ``vpm, apm`` the elliptical law's state (``sph.solver``).
    """
    un, vn, ru, rv, du, dv = vec[V_UN], vec[V_VN], vec[V_RU], vec[V_RV], vec[V_DU], vec[V_DV]
    up, vp = vec[V_UP], vec[V_VP]
    zu, zv, wu, wv, sxx, syy, txy = vec[V_ZU], vec[V_ZV], vec[V_WU], vec[V_WV], vec[V_SXX], vec[V_SYY], vec[V_TXY]
    kernel_gradients(x, y, nl_start, nl, nl_img, prm, nl_g)
    start_step(rho, prm.mass, vol, u, v, un, vn, up, vp)
    if prm.field_forcing:
        field_terms(x, y, rho, vpm, apm, prm, t, co)
    _add_scaled(u, v, ax, ay, dt)
    krylov = 0
    it = 0
    res, ss = evaluate_residual(x, y, u, v, up, vp, un, vn, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs,
                                arcs, dt, co, sxx, syy, txy, ru, rv, red)
    forcing = prm.krylov_rtol
    ss_last = ss
    while res > prm.implicit_tol and it < prm.implicit_max_iter:
        if it > 0:
            # Eisenstat & Walker (1996), choice 2: solve the linear model only as well as the last
            # correction reduced the residual deserves, never far below the tolerance asked for.
            ew = 0.9 * ss / ss_last
            safe = 0.9 * forcing * forcing
            forcing = min(prm.krylov_rtol, max(ew, safe if safe > 0.1 else 0.0, 0.5 * prm.implicit_tol / res))
        ss_last = ss
        diagonal_blocks(x, y, vol, nl_start, nl, nl_img, nl_g, prm, dt, co)
        krylov += gmres(x, y, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt, co, ru, rv, du, dv,
                        zu, zv, wu, wv, sxx, syy, txy, kb, hs, red, forcing)
        # Backtracking on |R|^2: halve the correction until the residual falls (Armijo), at most
        # MAX_HALVINGS times. The last evaluation is the next linearisation point.
        lam = 1.0
        _copy(u, v, up, vp)
        _add_scaled(u, v, du, dv, lam)
        res_new, ss_new = evaluate_residual(x, y, u, v, up, vp, un, vn, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g,
                                            prm, segs, arcs, dt, co, sxx, syy, txy, ru, rv, red)
        halvings = 0
        while not ss_new <= (1.0 - 1e-4 * lam) ** 2 * ss and halvings < MAX_HALVINGS:
            lam *= 0.5
            _add_scaled(u, v, du, dv, -lam)
            res_new, ss_new = evaluate_residual(x, y, u, v, up, vp, un, vn, rho, vol, vpm, apm, nl_start, nl, nl_img,
                                                nl_g, prm, segs, arcs, dt, co, sxx, syy, txy, ru, rv, red)
            halvings += 1
        res = res_new
        ss = ss_new
        it += 1
    out[O_ITER] = it
    out[O_KRYLOV] = krylov
    out[O_RES] = res
    return res <= prm.implicit_tol


# -- the time loop -------------------------------------------------------------------------------

@serial
def _displacement(x, y, x_ref, y_ref):
    """The largest squared displacement since the last sort, m^2."""
    moved = 0.0
    for i in range(x.shape[0]):
        dx = x[i] - x_ref[i]
        dy = y[i] - y_ref[i]
        moved = max(moved, dx * dx + dy * dy)
    return moved


@parallel
def _finish(x, y, u, v, rho, apm, p, eta, ax, ay, drho, co, un, vn, segs, arcs, verts, prm, dt, flags, red):
    """After the solve: density, pressure and viscosity the step ends with, positions moved with
    v_{n+1}, and the checks of ``sph.stepping`` per particle (reductions per chunk into ``red``);
    elliptical, the concentration capped at 1 by ridging (``apm`` lowered, the thickness kept).
    ``ax, ay`` keep ``(v_{n+1} - v_n) / dt`` and ``drho`` the density rate, for the outputs."""
    n = x.shape[0]
    nchunk = red.shape[0]
    for c in prange(nchunk):
        lo, hi = chunk(c, nchunk, n)
        rho_hi = 0.0
        speed_hi = 0.0
        gap_lo = 1e300
        fastest = 0.0
        n_capped = 0
        n_pressed = 0
        n_bad = 0
        for i in range(lo, hi):
            ui = u[i]
            vi = v[i]
            rk = co[RHOK, i]
            drho[i] = (rk - rho[i]) / dt
            ax[i] = (ui - un[i]) / dt
            ay[i] = (vi - vn[i]) / dt
            rho[i] = rk
            if prm.elliptical and apm[i] * rk > 1.0:
                apm[i] = 1.0 / rk
            p[i] = co[PK, i]
            eta[i] = co[ETA, i]
            x[i] += dt * ui
            y[i] += dt * vi
            speed = math.sqrt(ui * ui + vi * vi)
            finite = (math.isfinite(speed) and math.isfinite(x[i]) and math.isfinite(y[i]) and math.isfinite(rk)
                      and rk > 0.0)
            code, gap = particle_code(finite, rk, speed, x[i], y[i], prm, segs, arcs, verts)
            gap_lo = min(gap_lo, gap)
            flags[i] = code
            if code != CODE_OK:
                n_bad += 1
            rho_hi = max(rho_hi, rk)
            speed_hi = max(speed_hi, speed)
            if code == CODE_OK:
                fastest = max(fastest, signal_speed(rk, ui, vi, prm))
            if p[i] > 0.0:
                n_pressed += 1
                if eta[i] >= prm.eta_max:
                    n_capped += 1
        tally(red, c, n_bad, rho_hi, speed_hi, gap_lo, 0.0, n_capped, n_pressed, fastest)


# ``idiag`` of ``advance``: steps attempted, sum and largest number of corrections, sum and largest
# number of GMRES iterations, largest final residual (m/s); and steps taken again at half their
# length after failing (``sph.implicit_direct`` only, whose attempts the other counts include).
I_STEPS, I_ITER_SUM, I_ITER_MAX, I_KRY_SUM, I_KRY_MAX, I_RES_MAX, I_RETRIES = range(7)
N_IDIAG = 7


@serial
def advance(st, ist, x, y, u, v, ax, ay, rho, drho, order, x_ref, y_ref, pcell, cell_start, keys, perm,
            scratch_f, scratch_i, grid_f, grid_i, nl_start, nl, nl_img, nl_g, vol, vpm, apm, p, eta, flags, diag, idiag,
            segs, arcs, verts, prm, co, vec, kb, hs, red, t_target, max_steps):
    """Take up to ``max_steps`` implicit steps towards ``t_target``, landing on it exactly.

    The state and its arrays are those of ``sph.kernels.advance`` (``diag`` the same running
    statistics, ``sph.stepping.close_step``), plus ``idiag`` (see ``I_*``). Returns ``(steps_taken,
    code, internal index of the failing particle, cell_start, nl, nl_img, nl_g)``; code ``CODE_SOLVE`` when the solve did not
    converge (its residual is ``idiag``'s last step, in ``red[0, 0]``).
    """
    taken = 0
    fastest = max_signal_speed(rho, u, v, prm)
    out = np.zeros(3)
    while taken < max_steps and st[0] < t_target:
        t = st[0]
        planned = planned_step(prm, fastest, st[1])
        st[1] = planned
        dt, landing = landing_step(t, planned, t_target)
        if _displacement(x, y, x_ref, y_ref) > 0.25 * prm.skin * prm.skin:
            ok, cell_start, nl, nl_img, nl_g = resort_and_relist(
                x, y, u, v, ax, ay, rho, drho, order, x_ref, y_ref, pcell, cell_start, keys, perm, scratch_f,
                scratch_i, grid_f, grid_i, nl_start, nl, nl_img, nl_g, prm)
            if not ok:
                return taken, CODE_GRID, 0, cell_start, nl, nl_img, nl_g
            permute(p, perm, scratch_f)
            permute(eta, perm, scratch_f)
            if prm.field_forcing:
                permute(vpm, perm, scratch_f)
                permute(apm, perm, scratch_f)
            ist[1] += 1
        t_end = t_target if landing else t + dt
        converged = implicit_step(x, y, u, v, ax, ay, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt,
                                  t_end, co, vec, kb, hs, red, out)
        idiag[I_STEPS] += 1
        idiag[I_ITER_SUM] += out[O_ITER]
        idiag[I_ITER_MAX] = max(idiag[I_ITER_MAX], out[O_ITER])
        idiag[I_KRY_SUM] += out[O_KRYLOV]
        idiag[I_KRY_MAX] = max(idiag[I_KRY_MAX], out[O_KRYLOV])
        if not converged:
            idiag[I_RES_MAX] = max(idiag[I_RES_MAX], out[O_RES]) if math.isfinite(out[O_RES]) else out[O_RES]
            red[0, 0] = out[O_RES]
            return taken, CODE_SOLVE, 0, cell_start, nl, nl_img, nl_g
        idiag[I_RES_MAX] = max(idiag[I_RES_MAX], out[O_RES])
        _finish(x, y, u, v, rho, apm, p, eta, ax, ay, drho, co, vec[V_UN], vec[V_VN], segs, arcs, verts, prm, dt, flags,
                red)
        n_bad, err_hi, fastest = close_step(red, diag, dt, landing)
        st[0] = t_target if landing else t + dt
        st[2] = dt
        ist[0] += 1
        taken += 1
        if n_bad > 0:
            code, i = first_flagged(flags)
            return taken, code, i, cell_start, nl, nl_img, nl_g
    return taken, CODE_OK, 0, cell_start, nl, nl_img, nl_g
