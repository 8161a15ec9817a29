"""The linearised operator of the implicit step (``sph.implicit``), as compiled passes.

At iterate ``w_k`` the step's residual is ``R(w_k) = v_n + dt a(w_k) - w_k`` (every nonlinear term
at w_k), and the correction solves ``A_k d = R(w_k)`` with

    ``A_k d = d - dt (D(sigma_k(d)) + B_k d)``,

D the SPH stress divergence (Eq. 21's symmetric form, as the explicit force pass), sigma_k the
stress linearised at w_k (viscosities lagged, Picard, or the plastic branch's tangent, Newton;
the pressure by its bulk viscosity ``zeta_k = c^2(rho_k) rho_n dt``) and B_k the local 2 x 2
blocks (Coriolis, water drag, the walls' springs, friction with its lagged coefficient).

``gradient_pass`` then ``divergence_pass`` give the residual (at an iterate, which becomes the
linearisation point: its coefficients into ``co``, rows ``ETA..M22``) or ``A z`` (a Krylov
vector, the coefficients held); ``diagonal_blocks`` the inverses of A's 2 x 2 diagonal blocks,
the preconditioner of ``sph.gmres``. The loops run over the chunks of the explicit passes
(``sph.stepping.chunk``), each particle's sums in list order.
"""

from __future__ import annotations

import math

from numba import prange

from . import elliptical, eos, forcing, rheology, walls
from .jit import inline, parallel, prefer_512_bit_vectors
from .kernels import stress_divergence
from .smoothing import kernel_and_gradient_factor
from .stepping import N_CHUNKS, chunk

# Rows of the per-particle coefficient array ``co`` (set at each linearisation point; T11..T33,
# the elliptical law's tangent, and WAX..OCV, the field's wind and current, once a step).
(ETA, EPERP, EPAR, DHX, DHY, KPD, ZETA, RINV2, B11, B12, B21, B22, CU, CV, FU, FV, PK, RHOK,
 M11, M12, M21, M22, T11, T12, T13, T21, T22, T23, T31, T32, T33, WAX, WAY, OCU, OCV) = range(35)
N_CO = 35

#: Coulomb wall friction is regularised below this tangential speed, m/s: a particle that friction
#: holds creeps along the wall at less than it (``sph.walls.implicit_wall_terms``). The
#: discontinuity of Eq. 26 at rest would leave Newton's iteration no derivative to follow.
V_FLOOR = 1e-6
#: the pressure's density is taken no closer to rho_max than this fraction of rho_max - rho_0;
#: beyond, Eq. 9 is continued linearly (a step ending there fails the rho_max check anyway)
RHO_SAFE = 0.99


# -- the passes ---------------------------------------------------------------------------------
# Arrays a pass writes are never views of arrays it reads (numba then marks them noalias and LLVM
# vectorises the neighbour loops), so the per-particle vectors are separate 1D arrays.

@parallel
def kernel_gradients(x, y, nl_start, nl, nl_img, prm, nl_g):
    """Each list entry's kernel gradient factor at the current positions (``grad_i W_ij = g (r_i - r_j)``)."""
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    period = prm.period
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        lo, hi = chunk(c, nchunk, n)
        for i in range(lo, hi):
            xi = x[i]
            yi = y[i]
            for k in range(nl_start[i], nl_start[i + 1]):
                j = nl[k]
                dx = xi - x[j]
                dy = yi - (y[j] + nl_img[k] * period)
                w, g = kernel_and_gradient_factor(dx * dx + dy * dy, prm.inv_h2, prm.cut2, prm.w0)
                nl_g[k] = g


@inline
def _pressure_and_slope(rho, prm):
    """Eq. 9 and dP/drho at ``rho`` (continued linearly beyond ``RHO_SAFE``): (Pa, m^2 s^-2)."""
    r_safe = prm.rho_0 + RHO_SAFE * (prm.rho_max - prm.rho_0)
    if rho <= prm.rho_0:
        return 0.0, 0.0
    r = min(rho, r_safe)
    c = eos.sound_speed(r, prm.gamma, prm.rho_0, prm.rho_max)
    p = eos.pressure(r, prm.gamma, prm.rho_0, prm.rho_max)
    return p + c * c * (rho - r), c * c


@inline
def _linear_stress(e_perp, e_par, dhx, dhy, kpd, zeta, gxx, gxy, gyx, gyy):
    """The stress of a velocity perturbation (velocity gradient g) in the linearisation:
    ``(sigma_xx, sigma_yy, tau_xy)``, Pa.

    With the deviatoric strain rate ``d = (g_xx - g_yy, g_xy + g_yx)`` and the deviatoric stress
    ``s = ((sigma_xx - sigma_yy) / 2, tau_xy)`` (Eq. 7: ``s = -eta d``), the perturbation's is
    ``s = -e_perp d + (e_perp - e_par) (dh.d) dh + kpd div dh``, and its mean stress the
    pressure's ``-zeta div``. Picard: ``e_perp = e_par = eta``, ``kpd = 0``. Newton on the
    plastic branch (``s = -P sin(phi) dh``, dh the unit direction of d): ``e_perp = P sin(phi) /
    |d|``, ``e_par = 0`` and ``kpd = sin(phi) zeta`` (P's own change).
    """
    dx_ = gxx - gyy
    dy_ = gxy + gyx
    div = gxx + gyy
    proj = (e_perp - e_par) * (dhx * dx_ + dhy * dy_) + kpd * div
    sx = -e_perp * dx_ + proj * dhx
    sy = -e_perp * dy_ + proj * dhy
    mean = -zeta * div
    return mean + sx, mean - sx, sy


@inline
def _elliptical_linear_stress(co, i, gxx, gxy, gyx, gyy):
    """The elliptical law's linearised stress of a velocity perturbation (gradient g) at particle
    ``i``: ``co[T11..T33]`` is the tangent ``d(s11, s22, s12) / d(e11, e22, e12)`` times ``-k``
    (``sph.elliptical.tangent``; k = 1 / (rho_i vpm), our compression-positive per-thickness
    stress), so this is ``(sigma_xx, sigma_yy, tau_xy)`` in the units of ``_linear_stress``."""
    e12 = 0.5 * (gxy + gyx)
    return (co[T11, i] * gxx + co[T12, i] * gyy + co[T13, i] * e12,
            co[T21, i] * gxx + co[T22, i] * gyy + co[T23, i] * e12,
            co[T31, i] * gxx + co[T32, i] * gyy + co[T33, i] * e12)


@parallel
def field_terms(x, y, rho, vpm, apm, prm, t, co):
    """Once a step, with the field's forcing: the air stress per unit mass at the time the step
    ends, ``t`` (rows WAX, WAY, m s^-2), and the ocean current (OCU, OCV, m s^-1) at each particle,
    its mass and concentration those the step starts with."""
    for i in prange(x.shape[0]):
        A = min(1.0, apm[i] * rho[i])
        M = prm.rho_i * vpm[i] * rho[i]
        ua, va = forcing.wind_velocity(x[i], y[i], t, prm)
        tx, ty = forcing.air_stress(ua, va, A, prm)
        co[WAX, i] = tx / M
        co[WAY, i] = ty / M
        uw, vw = forcing.ocean_velocity(x[i], y[i], prm)
        co[OCU, i] = uw
        co[OCV, i] = vw


@inline
def _field_local_terms(i, xi, yi, ui, vi, up, vp, rho_n, vpm_i, apm_i, co, segs, arcs, prm, dt, newton, mu):
    """``_local_terms`` with the field's forcing (``sph.forcing.field_forcing``): Coriolis on
    ``w - U_w`` with the tilt, the air stress of ``field_terms``, the water drag as its tangent
    (quadratic: ``sph.forcing.water_drag_tangent``, exact at w_k), and the walls."""
    M = prm.rho_i * vpm_i * rho_n
    A = min(1.0, apm_i * rho_n)
    uw = co[OCU, i]
    vw = co[OCV, i]
    cu, cv, b11, b12, b21, b22 = forcing.water_drag_tangent(ui, vi, uw, vw, A, M, prm, newton)
    cu += co[WAX, i]
    cv += co[WAY, i]
    fu = 0.0
    fv = 0.0
    if prm.has_coriolis:
        m11, m12, m21, m22 = forcing.coriolis_matrix(prm.f)
        b11 += m11
        b12 += m12
        b21 += m21
        b22 += m22
        if prm.tilt:
            cu -= prm.f * vw
            cv += prm.f * uw
    if prm.has_walls:
        wcx, wcy, m11, m12, m21, m22, fu, fv = walls.implicit_wall_terms(
            xi, yi, ui, vi, up, vp, segs, arcs, prm.half_delta, prm.beta_over_m, mu, dt, V_FLOOR, newton)
        cu += wcx
        cv += wcy
        b11 += m11
        b12 += m12
        b21 += m21
        b22 += m22
    return cu, cv, b11, b12, b21, b22, fu, fv


@inline
def _local_terms(i, xi, yi, ui, vi, up, vp, rho_n, segs, arcs, prm, dt, newton, mu):
    """Coriolis, water drag, wind and walls at velocity w as the model ``c + B w``, and ``f``, what
    the acceleration at ``w = (ui, vi)`` differs from it by (walls predicted to stick, see
    ``sph.walls.implicit_wall_terms``; else zero): ``(cu, cv, b11, b12, b21, b22, fu, fv)``."""
    b11 = 0.0
    b12 = 0.0
    b21 = 0.0
    b22 = 0.0
    cu = 0.0
    cv = 0.0
    fu = 0.0
    fv = 0.0
    if prm.has_coriolis:
        m11, m12, m21, m22 = forcing.coriolis_matrix(prm.f)
        b11 += m11
        b12 += m12
        b21 += m21
        b22 += m22
    if prm.has_drag:
        m11, m12, m21, m22 = forcing.water_drag_matrix(rho_n, prm.cw_h, prm.cos_b, prm.sin_b)
        b11 += m11
        b12 += m12
        b21 += m21
        b22 += m22
    if prm.has_wind:
        wx, wy = forcing.wind_drag(rho_n, prm.tau_ax_h, prm.tau_ay_h)
        cu += wx
        cv += wy
    if prm.has_walls:
        wcx, wcy, m11, m12, m21, m22, fu, fv = walls.implicit_wall_terms(
            xi, yi, ui, vi, up, vp, segs, arcs, prm.half_delta, prm.beta_over_m, mu, dt, V_FLOOR, newton)
        cu += wcx
        cv += wcy
        b11 += m11
        b12 += m12
        b21 += m21
        b22 += m22
    return cu, cv, b11, b12, b21, b22, fu, fv


@inline
def _velocity_gradient(i, x, y, u, v, vol, nl_start, nl, nl_img, nl_g, period):
    """Eq. 24's sums for particle ``i`` with the stored kernel gradient factors ``nl_g``:
    ``(du/dx, du/dy, dv/dx, dv/dy)``, s^-1 (``vol_j (v_j - v_i) grad_i W_ij`` per neighbour)."""
    xi = x[i]
    yi = y[i]
    ui = u[i]
    vi = v[i]
    gxx = 0.0
    gxy = 0.0
    gyx = 0.0
    gyy = 0.0
    for k in range(nl_start[i], nl_start[i + 1]):
        j = nl[k]
        dx = xi - x[j]
        dy = yi - (y[j] + nl_img[k] * period)
        gv = vol[j] * nl_g[k]
        du = (u[j] - ui) * gv
        dv = (v[j] - vi) * gv
        gxx += du * dx
        gxy += du * dy
        gyx += dv * dx
        gyy += dv * dy
    return gxx, gxy, gyx, gyy


@inline
def _elliptical_linearisation(i, x, y, u, v, u_prev, v_prev, rho, vpm, apm, segs, arcs, prm, dt, co, gxx, gxy, gyx,
                              gyy):
    """``gradient_pass``'s linearisation at particle ``i`` for the elliptical law: the stress at
    the iterate as ``(sigma_xx, sigma_yy, tau_xy, 1 / rho_n^2)`` (ours: ``-s k``), the tangent, the
    density the step ends with, P, the shear viscosity and the local terms into ``co``."""
    rho_n = rho[i]
    exy = 0.5 * (gxy + gyx)
    P = elliptical.strength(vpm[i] * rho_n, min(1.0, apm[i] * rho_n), prm.P_star, prm.C_strength)
    s11, s22, s12, zeta, e, delta = elliptical.stress(gxx, gyy, exy, P, prm.inv_e2, prm.k_t, prm.ell_delta_min,
                                                      prm.ell_reg)
    t11, t12, t13, t21, t22, t23, t31, t32, t33 = elliptical.tangent(gxx, gyy, exy, P, prm.inv_e2, prm.k_t,
                                                                     prm.ell_delta_min, prm.ell_reg, prm.newton)
    k = -1.0 / (prm.rho_i * vpm[i])
    co[T11, i] = k * t11
    co[T12, i] = k * t12
    co[T13, i] = k * t13
    co[T21, i] = k * t21
    co[T22, i] = k * t22
    co[T23, i] = k * t23
    co[T31, i] = k * t31
    co[T32, i] = k * t32
    co[T33, i] = k * t33
    co[ETA, i] = e
    co[ZETA, i] = zeta
    r2inv = 1.0 / (rho_n * rho_n)
    co[RINV2, i] = r2inv
    co[PK, i] = P
    co[RHOK, i] = rho_n * (1.0 - dt * (gxx + gyy))
    cu, cv, b11, b12, b21, b22, fu, fv = _field_local_terms(i, x[i], y[i], u[i], v[i], u_prev[i], v_prev[i], rho_n,
                                                            vpm[i], apm[i], co, segs, arcs, prm, dt, prm.newton, prm.mu)
    co[CU, i] = cu
    co[CV, i] = cv
    co[FU, i] = fu
    co[FV, i] = fv
    co[B11, i] = b11
    co[B12, i] = b12
    co[B21, i] = b21
    co[B22, i] = b22
    return k * s11, k * s22, k * s12, r2inv


@parallel
def gradient_pass(x, y, u, v, u_prev, v_prev, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt,
                  linearise, co, sxx, syy, txy):
    """Eq. 24's sums for the velocity field (u, v), then the stress over rho_n^2 into sxx, syy, txy.

    ``linearise = True`` (at an iterate w_k): the density the step would end with, its pressure
    (Eq. 9) and dP/drho, eta (Eq. 8) and the full stress of Eq. 7; the linearisation's
    coefficients and the local terms ``c + B w`` into ``co`` (``u_prev, v_prev``: the previous
    iterate, for the walls' friction). ``linearise = False`` (a Krylov vector): the stress of the
    perturbation with the coefficients in ``co`` held.

    Elliptical (``prm.elliptical``): the law's stress (``sph.elliptical.stress``) with P lagged,
    from the thickness and concentration the step starts with (``vpm``, ``apm``), and its tangent
    (``sph.elliptical.tangent``) into ``co[T11..T33]``.
    """
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    period = prm.period
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        lo, hi = chunk(c, nchunk, n)
        for i in range(lo, hi):
            gxx, gxy, gyx, gyy = _velocity_gradient(i, x, y, u, v, vol, nl_start, nl, nl_img, nl_g, period)
            if prm.elliptical:
                if linearise:
                    a_s, a_y, a_t, r2inv = _elliptical_linearisation(i, x, y, u, v, u_prev, v_prev, rho, vpm, apm,
                                                                     segs, arcs, prm, dt, co, gxx, gxy, gyx, gyy)
                else:
                    a_s, a_y, a_t = _elliptical_linear_stress(co, i, gxx, gxy, gyx, gyy)
                    r2inv = co[RINV2, i]
            elif linearise:
                rho_n = rho[i]
                rho_k = rho_n * (1.0 - dt * (gxx + gyy))
                pk, c2 = _pressure_and_slope(rho_k, prm)
                exy = 0.5 * (gxy + gyx)
                e = rheology.viscosity(pk, gxx, gyy, exy, prm.sin_phi, prm.eta_max)
                a_s, a_y, a_t = rheology.stress(pk, e, gxx, gyy, exy)
                r2inv = 1.0 / (rho_n * rho_n)
                zeta = c2 * rho_n * dt
                co[ETA, i] = e
                co[EPERP, i] = e
                co[EPAR, i] = e
                co[DHX, i] = 0.0
                co[DHY, i] = 0.0
                co[KPD, i] = 0.0
                if pk == 0.0:
                    # No pressure, no strength (Eq. 8 gives eta_max only for exactly zero shear,
                    # where the stress is zero too): the stress does not respond to w at all.
                    co[EPERP, i] = 0.0
                    co[EPAR, i] = 0.0
                elif prm.newton and e < prm.eta_max:   # plastic branch: its tangent (see _linear_stress)
                    shear = math.sqrt((gxx - gyy) * (gxx - gyy) + 4.0 * exy * exy)
                    co[EPAR, i] = 0.0
                    co[DHX, i] = (gxx - gyy) / shear
                    co[DHY, i] = 2.0 * exy / shear
                    co[KPD, i] = prm.sin_phi * zeta
                co[ZETA, i] = zeta
                co[RINV2, i] = r2inv
                co[PK, i] = pk
                co[RHOK, i] = rho_k
                if prm.field_forcing:
                    cu, cv, b11, b12, b21, b22, fu, fv = _field_local_terms(
                        i, x[i], y[i], u[i], v[i], u_prev[i], v_prev[i], rho_n, vpm[i], apm[i], co, segs, arcs, prm,
                        dt, prm.newton, prm.mu)
                else:
                    cu, cv, b11, b12, b21, b22, fu, fv = _local_terms(i, x[i], y[i], u[i], v[i], u_prev[i], v_prev[i],
                                                                      rho_n, segs, arcs, prm, dt, prm.newton, prm.mu)
                co[CU, i] = cu
                co[CV, i] = cv
                co[FU, i] = fu
                co[FV, i] = fv
                co[B11, i] = b11
                co[B12, i] = b12
                co[B21, i] = b21
                co[B22, i] = b22
            else:
                a_s, a_y, a_t = _linear_stress(co[EPERP, i], co[EPAR, i], co[DHX, i], co[DHY, i], co[KPD, i],
                                               co[ZETA, i], gxx, gxy, gyx, gyy)
                r2inv = co[RINV2, i]
            sxx[i] = a_s * r2inv
            syy[i] = a_y * r2inv
            txy[i] = a_t * r2inv


@parallel
def divergence_pass(x, y, u, v, un, vn, nl_start, nl, nl_img, nl_g, prm, dt, residual, co, sxx, syy, txy,
                    ou, ov, red):
    """The stress divergence ``-m sum_j (s_i + s_j) . grad_i W_ij`` (Eq. 21, symmetric form) of the
    stresses over rho^2 in sxx, syy, txy, closed by the local terms:

    ``residual = True``: the model's residual ``R = v_n + dt (divergence + B w + c) - w`` at
    w = (u, v) into (ou, ov), the right-hand side of the correction, and per chunk c the largest
    |R + dt f| and the sum of its squares into ``red[c, 0]``, ``red[c, 1]``: the residual of the
    step itself (f: ``_local_terms``);
    ``residual = False``: ``A z = z - dt (divergence + B z)`` at z = (u, v) into (ou, ov).
    """
    n = x.shape[0]
    nchunk = red.shape[0]
    period = prm.period
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        lo, hi = chunk(c, nchunk, n)
        big = 0.0
        ss = 0.0
        for i in range(lo, hi):
            # the image form of the loop (periodic=True) whatever the scene: one loop to compile
            div_x, div_y = stress_divergence(i, x, y, nl_start, nl, nl_img, nl_g, True, period, sxx, syy, txy)
            ui = u[i]
            vi = v[i]
            au = -prm.mass * div_x + co[B11, i] * ui + co[B12, i] * vi
            av = -prm.mass * div_y + co[B21, i] * ui + co[B22, i] * vi
            if residual:
                ru = un[i] + dt * (au + co[CU, i]) - ui
                rv = vn[i] + dt * (av + co[CV, i]) - vi
                ou[i] = ru
                ov[i] = rv
                ru += dt * co[FU, i]
                rv += dt * co[FV, i]
                r2 = ru * ru + rv * rv
                ss += r2
                big = max(big, math.sqrt(r2))
            else:
                ou[i] = ui - dt * au
                ov[i] = vi - dt * av
        red[c, 0] = big
        red[c, 1] = ss


@parallel
def diagonal_blocks(x, y, vol, nl_start, nl, nl_img, nl_g, prm, dt, co):
    """The inverses of A's 2 x 2 diagonal blocks (the preconditioner) into ``co[M11..M22]``.

    A's block (i, i) is ``I - dt (B_i + dD_i/dv_i)``. Particle i's velocity enters the stress of
    its neighbours j through their strain rate, ``d(grad v)_j / dv_i = -V_i e_a (x) grad_i W_ij``,
    and its own through ``-e_a (x) sum_j V_j grad_i W_ij``; each stress enters i's divergence
    with ``-m grad_i W_ij / rho_j^2`` (and ``-m sum_j grad_i W_ij / rho_i^2`` for its own).
    """
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    period = prm.period
    mass = prm.mass
    for c in prange(nchunk):
        lo, hi = chunk(c, nchunk, n)
        for i in range(lo, hi):
            xi = x[i]
            yi = y[i]
            vi = vol[i]
            sx = 0.0
            sy = 0.0
            spx = 0.0
            spy = 0.0
            d11 = 0.0
            d12 = 0.0
            d21 = 0.0
            d22 = 0.0
            for k in range(nl_start[i], nl_start[i + 1]):
                j = nl[k]
                g = nl_g[k]
                gx = g * (xi - x[j])
                gy = g * (yi - (y[j] + nl_img[k] * period))
                sx += vol[j] * gx
                sy += vol[j] * gy
                spx += gx
                spy += gy
                w = mass * vi * co[RINV2, j]
                if prm.elliptical:
                    a_s, a_y, a_t = _elliptical_linear_stress(co, j, gx, gy, 0.0, 0.0)
                    d11 += w * (a_s * gx + a_t * gy)
                    d21 += w * (a_t * gx + a_y * gy)
                    a_s, a_y, a_t = _elliptical_linear_stress(co, j, 0.0, 0.0, gx, gy)
                    d12 += w * (a_s * gx + a_t * gy)
                    d22 += w * (a_t * gx + a_y * gy)
                    continue
                ep, ea, hx, hy, kp, z = co[EPERP, j], co[EPAR, j], co[DHX, j], co[DHY, j], co[KPD, j], co[ZETA, j]
                a_s, a_y, a_t = _linear_stress(ep, ea, hx, hy, kp, z, gx, gy, 0.0, 0.0)      # column x: e_x (x) g
                d11 += w * (a_s * gx + a_t * gy)
                d21 += w * (a_t * gx + a_y * gy)
                a_s, a_y, a_t = _linear_stress(ep, ea, hx, hy, kp, z, 0.0, 0.0, gx, gy)      # column y: e_y (x) g
                d12 += w * (a_s * gx + a_t * gy)
                d22 += w * (a_t * gx + a_y * gy)
            w = -mass * co[RINV2, i]
            if prm.elliptical:
                a_s, a_y, a_t = _elliptical_linear_stress(co, i, -sx, -sy, 0.0, 0.0)
                d11 += w * (a_s * spx + a_t * spy)
                d21 += w * (a_t * spx + a_y * spy)
                a_s, a_y, a_t = _elliptical_linear_stress(co, i, 0.0, 0.0, -sx, -sy)
                d12 += w * (a_s * spx + a_t * spy)
                d22 += w * (a_t * spx + a_y * spy)
            else:
                ep, ea, hx, hy, kp, z = co[EPERP, i], co[EPAR, i], co[DHX, i], co[DHY, i], co[KPD, i], co[ZETA, i]
                a_s, a_y, a_t = _linear_stress(ep, ea, hx, hy, kp, z, -sx, -sy, 0.0, 0.0)
                d11 += w * (a_s * spx + a_t * spy)
                d21 += w * (a_t * spx + a_y * spy)
                a_s, a_y, a_t = _linear_stress(ep, ea, hx, hy, kp, z, 0.0, 0.0, -sx, -sy)
                d12 += w * (a_s * spx + a_t * spy)
                d22 += w * (a_t * spx + a_y * spy)
            m11 = 1.0 - dt * (d11 + co[B11, i])
            m12 = -dt * (d12 + co[B12, i])
            m21 = -dt * (d21 + co[B21, i])
            m22 = 1.0 - dt * (d22 + co[B22, i])
            det = m11 * m22 - m12 * m21
            co[M11, i] = m22 / det
            co[M12, i] = -m12 / det
            co[M21, i] = -m21 / det
            co[M22, i] = m11 / det
