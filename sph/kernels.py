"""Compiled SPH passes and the time loop (Sections 3 and 4.2 of the paper).

One step, exactly as Section 4.2:

1. positions and half-step velocities by Verlet (Eq. 27),
   ``r_{n+1} = r_n + dt v_n + dt^2/2 a_n``, ``v_{n+1/2} = v_n + dt/2 a_n``;
   density by forward Euler on the continuity equation (Eq. 19), ``rho_{n+1} = rho_n + dt drho_n``;
2. pass 1 at ``(r_{n+1}, v_{n+1/2})``: the strain rate (Eq. 24) and the density rate (Eq. 19,
   ``drho_i = -rho_i (edot_xx + edot_yy)``, the same sums), then pressure (Eq. 9), viscosity
   (Eq. 8) and stress (Eq. 7);
3. pass 2: the acceleration as one sum (Eqs. 22-23 in their corrected form),
   ``a = stress divergence + Coriolis + wind drag + water drag + walls``;
4. ``v_{n+1} = v_{n+1/2} + dt/2 a_{n+1}`` (Eq. 28).

Both passes are gathers (each particle sums over its neighbour list, built at each sort by
``sph.neighbours.build_lists``, in a fixed order, and writes only itself), so they run in
parallel without races and give the same bits on any number of threads. The stress divergence
is the symmetric form of Eq. 21, which conserves momentum exactly. A step is three parallel
regions: the drift (step 1), pass 1, and pass 2 fused with step 4 and the checks (see the
comment above ``_drift``). ``docs/performance.md`` has the measured rates and what limits them.

The loop stops at the first sign of instability and says why (``sph.stepping.CODE_*``);
``sph.stepping`` also holds its parameters, step size and checks, shared with ``sph.implicit``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from . import elliptical, eos, forcing, rheology, walls
from .jit import inline, parallel, parallel_fma, parallel_strict, prefer_512_bit_vectors, serial
from .neighbours import permute, resort_and_relist
from .smoothing import kernel_and_gradient_factor
from .stepping import (
    CODE_DT_MIN,
    CODE_GRID,
    CODE_OK,
    DT_AUTO,
    DT_FIXED,
    N_CHUNKS,
    N_RED,
    chunk,
    close_step,
    first_flagged,
    landing_step,
    max_signal_speed,
    particle_code,
    planned_step,
    signal_speed,
    tally,
)

# -- pass 1: strain rate, continuity, stress --------------------------------------------------

@inline
def _velocity_gradient_term(dx, dy, du, dv, vol_j, prm):
    """One neighbour's term of Eq. 24, ``vol_j (v_j - v_i) grad_i W_ij``: (du/dx, du/dy, dv/dx, dv/dy),
    and the kernel's gradient factor ``G`` (``grad_i W_ij = G (r_i - r_j)``).

    ``(dx, dy) = r_i - r_j``, ``(du, dv) = v_j - v_i``.
    """
    w, g = kernel_and_gradient_factor(dx * dx + dy * dy, prm.inv_h2, prm.cut2, prm.w0)
    du = du * vol_j * g
    dv = dv * vol_j * g
    return du * dx, du * dy, dv * dx, dv * dy, g


@parallel_fma
def strain_pass(x, y, u, v, rho, vol, nl_start, nl, nl_img, nl_g, prm, drho, p, eta, sxx, syy, txy):
    """Eq. 24 and Eq. 19 for every particle by its neighbour sum, then Eqs. 9, 8, 7; stores
    ``sigma / rho^2``, and each list entry's kernel gradient factor in ``nl_g`` for pass 2, which
    runs at the same positions: one exp per pair per step instead of two.

    ``vol = m / rho`` per particle (precomputed: a division per pair would cost more than the
    rest of the pair's arithmetic). The neighbours of ``i`` are the run
    ``nl[nl_start[i] : nl_start[i + 1]]`` of ``sph.neighbours.build_lists``.

    The body is written out here, not inlined from a helper taking the arrays: numba then finds
    no aliases among the arrays and marks them ``noalias``, without which LLVM does not vectorise
    a loop that stores ``nl_g[k]`` beside gathered loads (docs/performance.md).
    """
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    period = prm.period
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        lo, hi = chunk(c, nchunk, n)
        for i in range(lo, hi):
            xi = x[i]
            yi = y[i]
            ui = u[i]
            vi = v[i]
            dudx = 0.0
            dudy = 0.0
            dvdx = 0.0
            dvdy = 0.0
            # Two copies of the loop so that an open scene pays nothing for periodic images.
            if prm.periodic:
                for k in range(nl_start[i], nl_start[i + 1]):
                    j = nl[k]
                    a, b, cc, d, nl_g[k] = _velocity_gradient_term(xi - x[j], yi - (y[j] + nl_img[k] * period),
                                                                   u[j] - ui, v[j] - vi, vol[j], prm)
                    dudx += a
                    dudy += b
                    dvdx += cc
                    dvdy += d
            else:
                for k in range(nl_start[i], nl_start[i + 1]):
                    j = nl[k]
                    a, b, cc, d, nl_g[k] = _velocity_gradient_term(xi - x[j], yi - y[j], u[j] - ui, v[j] - vi,
                                                                   vol[j], prm)
                    dudx += a
                    dudy += b
                    dvdx += cc
                    dvdy += d
            exy = 0.5 * (dvdx + dudy)
            drho[i] = -rho[i] * (dudx + dvdy)
            pi_ = eos.pressure(rho[i], prm.gamma, prm.rho_0, prm.rho_max)
            e = rheology.viscosity(pi_, dudx, dvdy, exy, prm.sin_phi, prm.eta_max)
            s_xx, s_yy, t_xy = rheology.stress(pi_, e, dudx, dvdy, exy)
            r2inv = 1.0 / (rho[i] * rho[i])
            p[i] = pi_
            eta[i] = e
            sxx[i] = s_xx * r2inv
            syy[i] = s_yy * r2inv
            txy[i] = t_xy * r2inv


@parallel_fma
def elliptical_strain_pass(x, y, u, v, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, drho, p, eta, sxx, syy,
                           txy):
    """Pass 1 of an elliptical run (``sph.elliptical``): Eq. 24 and Eq. 19 as ``strain_pass``, then
    the particle's mean thickness ``h = vpm rho`` and concentration ``A = apm rho``, capped at 1 by
    ridging (``apm`` lowered, h kept: the volume stays), the strength P, and the stress of the
    elliptical law with the explicit path's floor of Delta, stored as ``-s k / rho^2`` with
    ``k = 1 / (rho_i vpm) = rho / (rho_i h)`` (compression positive, per unit thickness, as
    Eq. 21 wants it). ``p`` gets P (N m^-1), ``eta`` the shear viscosity (N s m^-1)."""
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    period = prm.period
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        lo, hi = chunk(c, nchunk, n)
        for i in range(lo, hi):
            xi = x[i]
            yi = y[i]
            ui = u[i]
            vi = v[i]
            dudx = 0.0
            dudy = 0.0
            dvdx = 0.0
            dvdy = 0.0
            for k in range(nl_start[i], nl_start[i + 1]):
                j = nl[k]
                a, b, cc, d, nl_g[k] = _velocity_gradient_term(xi - x[j], yi - (y[j] + nl_img[k] * period),
                                                               u[j] - ui, v[j] - vi, vol[j], prm)
                dudx += a
                dudy += b
                dvdx += cc
                dvdy += d
            exy = 0.5 * (dvdx + dudy)
            ri = rho[i]
            drho[i] = -ri * (dudx + dvdy)
            A = apm[i] * ri
            if A > 1.0:   # ridging: the area beyond A = 1 goes into thickness
                A = 1.0
                apm[i] = 1.0 / ri
            P = elliptical.strength(vpm[i] * ri, A, prm.P_star, prm.C_strength)
            s11, s22, s12, zeta, e, delta = elliptical.stress(dudx, dvdy, exy, P, prm.inv_e2, prm.k_t,
                                                              prm.ell_delta_min_x, prm.ell_reg)
            scale = -1.0 / (prm.rho_i * vpm[i] * ri * ri)
            p[i] = P
            eta[i] = e
            sxx[i] = s11 * scale
            syy[i] = s22 * scale
            txy[i] = s12 * scale


@parallel
def elliptical_fields(x, y, u, v, rho, vpm, apm, nl_start, nl, nl_img, prm, delta_min, out):
    """For the output of an elliptical run at the current state: per particle into the rows of
    ``out`` the strength P (N m^-1), ``sigma_I = (s1 + s2) / 2`` and ``sigma_II = (s1 - s2) / 2``
    >= 0 (N m^-1, tension positive; s1 >= s2 the principal stresses), the shear rate
    ``sqrt((e11 - e22)^2 + 4 e12^2)`` and the divergence ``e11 + e22`` (s^-1), from Eq. 24 with
    the kernel gradients at the current positions and Delta floored at ``delta_min``."""
    n = x.shape[0]
    period = prm.period
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        dudx = 0.0
        dudy = 0.0
        dvdx = 0.0
        dvdy = 0.0
        for k in range(nl_start[i], nl_start[i + 1]):
            j = nl[k]
            dx = xi - x[j]
            dy = yi - (y[j] + nl_img[k] * period)
            a, b, cc, d, g = _velocity_gradient_term(dx, dy, u[j] - u[i], v[j] - v[i], prm.mass / rho[j], prm)
            dudx += a
            dudy += b
            dvdx += cc
            dvdy += d
        exy = 0.5 * (dvdx + dudy)
        P = elliptical.strength(vpm[i] * rho[i], min(1.0, apm[i] * rho[i]), prm.P_star, prm.C_strength)
        s11, s22, s12, zeta, e, delta = elliptical.stress(dudx, dvdy, exy, P, prm.inv_e2, prm.k_t, delta_min,
                                                          prm.ell_reg)
        out[0, i] = P
        out[1, i] = 0.5 * (s11 + s22)
        out[2, i] = math.sqrt(0.25 * (s11 - s22) * (s11 - s22) + s12 * s12)
        out[3, i] = math.sqrt((dudx - dvdy) * (dudx - dvdy) + 4.0 * exy * exy)
        out[4, i] = dudx + dvdy


# -- pass 2: the acceleration ------------------------------------------------------------------

@inline
def _stress_divergence_term(dx, dy, g, a_s, a_y, a_t):
    """One neighbour's term of the symmetric stress divergence (Eq. 21): ``(s_i + s_j) . grad_i W_ij``.

    ``(dx, dy) = r_i - r_j``; ``g`` the kernel's gradient factor that pass 1 stored; ``a_s, a_y,
    a_t`` are ``sigma_xx, sigma_yy, tau_xy`` over rho^2, summed.
    """
    gx = g * dx
    gy = g * dy
    return a_s * gx + a_t * gy, a_t * gx + a_y * gy


@inline
def stress_divergence(i, x, y, nl_start, nl, nl_img, nl_g, periodic, period, sxx, syy, txy):
    """``sum_j (s_i + s_j) . grad_i W_ij`` over particle ``i``'s list (Eq. 21's symmetric form;
    times ``-m`` the stress divergence), ``s = sigma / rho^2`` in ``sxx, syy, txy`` and the kernel
    gradient factors in ``nl_g``. Two copies of the loop so that an open scene (``periodic``
    False) pays nothing for periodic images."""
    xi = x[i]
    yi = y[i]
    sxi = sxx[i]
    syi = syy[i]
    txi = txy[i]
    div_x = 0.0
    div_y = 0.0
    if periodic:
        for k in range(nl_start[i], nl_start[i + 1]):
            j = nl[k]
            a, b = _stress_divergence_term(xi - x[j], yi - (y[j] + nl_img[k] * period), nl_g[k], sxx[j] + sxi,
                                           syy[j] + syi, txy[j] + txi)
            div_x += a
            div_y += b
    else:
        for k in range(nl_start[i], nl_start[i + 1]):
            j = nl[k]
            a, b = _stress_divergence_term(xi - x[j], yi - y[j], nl_g[k], sxx[j] + sxi, syy[j] + syi, txy[j] + txi)
            div_x += a
            div_y += b
    return div_x, div_y


@inline
def _acceleration(i, x, y, u, v, rho, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy, segs, arcs, dt):
    """``a_i = stress divergence + Coriolis + wind drag + water drag + walls`` (Eqs. 22-23, 25-26)."""
    div_x, div_y = stress_divergence(i, x, y, nl_start, nl, nl_img, nl_g, prm.periodic, prm.period, sxx, syy, txy)
    # Eqs. 22-23: stress divergence (symmetric form, Eq. 21) ...
    axi = -prm.mass * div_x
    ayi = -prm.mass * div_y
    # ... + Coriolis + wind drag + water drag ...
    if prm.has_coriolis:
        cxa, cya = forcing.coriolis(u[i], v[i], prm.f)
        axi += cxa
        ayi += cya
    if prm.has_wind:
        wxa, wya = forcing.wind_drag(rho[i], prm.tau_ax_h, prm.tau_ay_h)
        axi += wxa
        ayi += wya
    if prm.has_drag:
        dxa, dya = forcing.water_drag(u[i], v[i], rho[i], prm.cw_h, prm.cos_b, prm.sin_b)
        axi += dxa
        ayi += dya
    # ... + walls (Eqs. 25-26).
    if prm.has_walls:
        wax, way = walls.wall_acceleration(x[i], y[i], u[i], v[i], segs, arcs, prm.half_delta,
                                           prm.beta_over_m, prm.mu, dt, prm.capped)
        axi += wax
        ayi += way
    return axi, ayi


@parallel
def force_pass(x, y, u, v, rho, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy, segs, arcs, dt, ax, ay):
    """The acceleration of every particle (see ``_acceleration``)."""
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        lo, hi = chunk(c, nchunk, n)
        for i in range(lo, hi):
            ax[i], ay[i] = _acceleration(i, x, y, u, v, rho, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy, segs, arcs,
                                         dt)


@inline
def _field_acceleration(i, x, y, u, v, rho, vpm, apm, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy, segs, arcs, dt,
                        t):
    """``a_i = stress divergence + Coriolis + air stress + water stress + walls`` with the field's
    forcing (``sph.forcing.field_forcing``) at time ``t``: the particle's ice mass per area
    ``M = rho_i h = rho_i vpm rho`` and concentration ``A = min(1, apm rho)``."""
    div_x, div_y = stress_divergence(i, x, y, nl_start, nl, nl_img, nl_g, True, prm.period, sxx, syy, txy)
    ri = rho[i]
    fx, fy = forcing.field_forcing(x[i], y[i], u[i], v[i], t, prm.rho_i * vpm[i] * ri, min(1.0, apm[i] * ri), prm)
    axi = -prm.mass * div_x + fx
    ayi = -prm.mass * div_y + fy
    if prm.has_walls:
        wax, way = walls.wall_acceleration(x[i], y[i], u[i], v[i], segs, arcs, prm.half_delta,
                                           prm.beta_over_m, prm.mu, dt, prm.capped)
        axi += wax
        ayi += way
    return axi, ayi


@parallel
def field_force_pass(x, y, u, v, rho, vpm, apm, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy, segs, arcs, dt, t, ax,
                     ay):
    """The acceleration of every particle with the field's forcing (``_field_acceleration``)."""
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        lo, hi = chunk(c, nchunk, n)
        for i in range(lo, hi):
            ax[i], ay[i] = _field_acceleration(i, x, y, u, v, rho, vpm, apm, nl_start, nl, nl_img, nl_g, prm, sxx, syy,
                                               txy, segs, arcs, dt, t)


# -- the time loop -------------------------------------------------------------------------------
# Three parallel regions per step: (1) Verlet drift and kick, density, volumes, displacement since
# the last sort; (2) pass 1; (3) pass 2 fused with the closing kick, the checks and the signal
# speed of the next step's CFL limit. Pass 2 reads only its own particle's velocity, so the kick
# can follow it in the same loop; pass 1 reads its neighbours' velocities, so it cannot.

@inline
def _drift(i, x, y, u, v, ax, ay, rho, drho, vol, x_ref, y_ref, mass, dt, half):
    """Eq. 27 and the forward-Euler density update for particle ``i``; returns its squared
    displacement since the last sort, m^2."""
    x[i] += dt * u[i] + half * dt * ax[i]
    y[i] += dt * v[i] + half * dt * ay[i]
    u[i] += half * ax[i]
    v[i] += half * ay[i]
    rho[i] += dt * drho[i]
    vol[i] = mass / rho[i]
    dx = x[i] - x_ref[i]
    dy = y[i] - y_ref[i]
    return dx * dx + dy * dy


@parallel
def _kick_drift(x, y, u, v, ax, ay, rho, drho, vol, x_ref, y_ref, mass, dt):
    """``_drift`` for all particles; returns the largest squared displacement, m^2."""
    half = 0.5 * dt
    moved = 0.0
    for i in prange(x.shape[0]):
        moved = max(moved, _drift(i, x, y, u, v, ax, ay, rho, drho, vol, x_ref, y_ref, mass, dt, half))
    return moved


@inline
def _close_chunk(c, nchunk, x, y, u, v, ax, ay, rho, vpm, apm, p, eta, sxx, syy, txy, nl_start, nl, nl_img, nl_g,
                 segs, arcs, verts, prm, dt, t, half, flags, red):
    """Pass 2 for the particles of chunk ``c``, then Eq. 28 and per-particle checks.

    Writes the chunk's reductions for diagnostics and dt control, and ``max (c + |v|)`` for
    the next step, to ``red[c]`` (``sph.stepping.tally``). The local error estimate
    ``dt/2 |a_{n+1} - a_n|`` uses ``ax`` before it is overwritten. ``t`` is the time the step
    ends at (the field's wind, ``prm.field_forcing``).
    """
    n = x.shape[0]
    rho_hi = 0.0
    speed_hi = 0.0
    gap_lo = 1e300
    err_hi = 0.0
    fastest = 0.0
    n_capped = 0
    n_pressed = 0
    n_bad = 0
    lo, hi = chunk(c, nchunk, n)
    for i in range(lo, hi):
        if prm.field_forcing:
            axi, ayi = _field_acceleration(i, x, y, u, v, rho, vpm, apm, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy,
                                           segs, arcs, dt, t)
        else:
            axi, ayi = _acceleration(i, x, y, u, v, rho, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy, segs, arcs,
                                     dt)
        dax = axi - ax[i]
        day = ayi - ay[i]
        ax[i] = axi
        ay[i] = ayi
        ui = u[i] + half * axi
        vi = v[i] + half * ayi
        u[i] = ui
        v[i] = vi
        speed = math.sqrt(ui * ui + vi * vi)
        err = half * math.sqrt(dax * dax + day * day)
        finite = (math.isfinite(speed) and math.isfinite(x[i]) and math.isfinite(y[i]) and math.isfinite(rho[i])
                  and math.isfinite(axi) and math.isfinite(ayi))
        code, gap = particle_code(finite, rho[i], speed, x[i], y[i], prm, segs, arcs, verts)
        gap_lo = min(gap_lo, gap)
        flags[i] = code
        if code != CODE_OK:
            n_bad += 1
        rho_hi = max(rho_hi, rho[i])
        speed_hi = max(speed_hi, speed)
        err_hi = max(err_hi, err)
        fastest = max(fastest, signal_speed(rho[i], ui, vi, prm))
        if p[i] > 0.0:
            n_pressed += 1
            if eta[i] >= prm.eta_max:
                n_capped += 1
    tally(red, c, n_bad, rho_hi, speed_hi, gap_lo, err_hi, n_capped, n_pressed, fastest)


@parallel
def _force_kick_check(x, y, u, v, ax, ay, rho, vpm, apm, p, eta, sxx, syy, txy, nl_start, nl, nl_img, nl_g, segs,
                      arcs, verts, prm, dt, t, flags, red):
    """``_close_chunk`` over chunks in parallel. The reductions are by hand over chunks rather
    than by prange: numba's parfor reduction analysis fails on a prange body that inlines a loop
    with reductions of its own."""
    half = 0.5 * dt
    nchunk = red.shape[0]
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        _close_chunk(c, nchunk, x, y, u, v, ax, ay, rho, vpm, apm, p, eta, sxx, syy, txy, nl_start, nl, nl_img, nl_g,
                     segs, arcs, verts, prm, dt, t, half, flags, red)


@parallel_strict
def _volumes(rho, mass, vol):
    for i in prange(rho.shape[0]):
        vol[i] = mass / rho[i]


@serial
def evaluate(x, y, u, v, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt, t, drho, p, eta, sxx, syy,
             txy, ax, ay):
    """Both passes at the current state, time ``t`` (used to prime the loop and by tests)."""
    _volumes(rho, prm.mass, vol)
    if prm.elliptical:
        elliptical_strain_pass(x, y, u, v, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, drho, p, eta, sxx, syy,
                               txy)
    else:
        strain_pass(x, y, u, v, rho, vol, nl_start, nl, nl_img, nl_g, prm, drho, p, eta, sxx, syy, txy)
    if prm.field_forcing:
        field_force_pass(x, y, u, v, rho, vpm, apm, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy, segs, arcs, dt, t,
                         ax, ay)
    else:
        force_pass(x, y, u, v, rho, nl_start, nl, nl_img, nl_g, prm, sxx, syy, txy, segs, arcs, dt, ax, ay)


@serial
def advance(st, ist, x, y, u, v, ax, ay, rho, drho, order, x_ref, y_ref, pcell, cell_start, keys, perm,
            scratch_f, scratch_i, grid_f, grid_i, nl_start, nl, nl_img, nl_g, vol, vpm, apm, p, eta, sxx, syy, txy, flags,
            diag, segs, arcs, verts, prm, t_target, max_steps):
    """Take up to ``max_steps`` steps towards ``t_target``, landing on it exactly.

    ``st = [t, dt_next, dt_last]`` and ``ist = [steps, sorts]`` are updated in place; ``diag`` holds
    running statistics ``[rho_max, speed_max, min_gap, dt_min, dt_max, n_capped, n_pressed,
    err_max]``. Returns ``(steps_taken, code, internal index of the failing particle, cell_start,
    nl, nl_img, nl_g)``, the last four possibly new, larger buffers. ``vpm, apm``: the elliptical
    law's volume and ice area per unit mass (``sph.solver``), permuted with the particles.
    """
    taken = 0
    red = np.zeros((min(N_CHUNKS, max(x.shape[0], 1)), N_RED))
    fastest = max_signal_speed(rho, u, v, prm)
    while taken < max_steps and st[0] < t_target:
        t = st[0]
        planned = planned_step(prm, fastest, st[1])
        if prm.elliptical and prm.dt_mode != DT_FIXED:
            planned = min(planned, prm.dt_visc)   # the viscous limit (sph.numerics, "explicit step")
        dt, landing = landing_step(t, planned, t_target)
        moved2 = _kick_drift(x, y, u, v, ax, ay, rho, drho, vol, x_ref, y_ref, prm.mass, dt)
        if moved2 > 0.25 * prm.skin * prm.skin:
            ok, cell_start, nl, nl_img, nl_g = resort_and_relist(
                x, y, u, v, ax, ay, rho, drho, order, x_ref, y_ref, pcell, cell_start, keys, perm, scratch_f,
                scratch_i, grid_f, grid_i, nl_start, nl, nl_img, nl_g, prm)
            if not ok:
                return taken, CODE_GRID, 0, cell_start, nl, nl_img, nl_g
            permute(vol, perm, scratch_f)
            if prm.field_forcing:
                permute(vpm, perm, scratch_f)
                permute(apm, perm, scratch_f)
            ist[1] += 1
        if prm.elliptical:
            elliptical_strain_pass(x, y, u, v, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, drho, p, eta, sxx,
                                   syy, txy)
        else:
            strain_pass(x, y, u, v, rho, vol, nl_start, nl, nl_img, nl_g, prm, drho, p, eta, sxx, syy, txy)
        t_end = t_target if landing else t + dt
        _force_kick_check(x, y, u, v, ax, ay, rho, vpm, apm, p, eta, sxx, syy, txy, nl_start, nl, nl_img, nl_g, segs,
                          arcs, verts, prm, dt, t_end, flags, red)
        n_bad, err_hi, fastest = close_step(red, diag, dt, landing)
        st[0] = t_end
        st[2] = dt
        ist[0] += 1
        taken += 1
        if n_bad > 0:
            code, i = first_flagged(flags)
            return taken, code, i, cell_start, nl, nl_img, nl_g
        if prm.dt_mode == DT_AUTO:
            # Error per step: the trapezoidal velocity update differs from forward Euler by
            # dt/2 |a_{n+1} - a_n|, which scales as dt^2; aim it at auto_tol.
            if err_hi > 0.0:
                factor = 0.9 * math.sqrt(prm.auto_tol / err_hi)
            else:
                factor = 1.2
            factor = min(1.2, max(0.5, factor))
            # A step shortened to land on an output says little about the next one.
            st[1] = planned * min(factor, 1.0) if landing else dt * factor
            if st[1] < prm.dt_min:
                return taken, CODE_DT_MIN, 0, cell_start, nl, nl_img, nl_g
    return taken, CODE_OK, 0, cell_start, nl, nl_img, nl_g
