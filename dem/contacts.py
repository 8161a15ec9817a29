"""DEM kernels (numba): contact laws, neighbour search, external forces and the time loop.

Every kernel the compiled time loop calls lives in this file, because numba's cache does
not notice edits to jitted functions in other files (:mod:`dem.jit`). No I/O, no callables
passed in; arrays and scalars only.

Model: the discrete-particle method of Gutfraind & Savage (1997), Section 5, with the contact
laws of Walton & Braun (1986) as reconstructed in ``physics-notes.md`` ("DEM contact laws,
reconstructed"; the 1986 text was not available to us).

Equations of motion of floe i (Eq. 35 with the signs of Eqs. 4-5, see erratum 6; Eq. 36)::

    m du/dt = sum_c F_x + A C_a (U_a cos a - V_a sin a) + A C_w (v sin b - u cos b) + m f v
    m dv/dt = sum_c F_y + A C_a (U_a sin a + V_a cos a) - A C_w (v cos b + u sin b) - m f u
    I dw/dt = sum_c r_i T_c - C_w cos(b) w pi r^4 / 2

with A = pi r^2 the floe area, m = rho h_ice A, I = m r^2 / 2. Each term is a small function
below (:func:`wind_drag_force`, :func:`water_drag_force`, :func:`coriolis_force`,
:func:`water_drag_torque`) and a term the scene does not need is not computed.

Water-drag torque. Eq. 3 applied locally, ``tau_w = -C_w (cos b + sin b k x) v_local``, with
the velocity of the floe's bottom at r' from its centre ``v_local = w k x r'``: since
``k x (k x r') = -r'``, ``tau_w = -C_w w (cos b k x r' - sin b r')``. The torque density
``r' x tau_w`` has z-component ``-C_w cos b w |r'|^2`` (the sin b part is radial and gives
none), so ``Gamma = -C_w cos b w int_0^r rho^2 2 pi rho drho = -C_w cos b w pi r^4 / 2``.
A translation adds a uniform stress (no torque about the centroid) and the spin adds no net
force (``int k x r' dA = 0``), so the two decouple. With ``I = rho h pi r^4 / 2``,
``dw/dt = -C_w cos(b) w / (rho h)``: spin decays with the same e-folding time as drift.

Normal contact, latching spring (Fig. 3): overlap ``a = r_i + r_j - |x_j - x_i|``, largest
overlap reached in this contact ``a_max``::

    N = max(0, min(K1 a, K2 (a - a0))),   a0 = nu_0 = a_max (1 - K1/K2),   K2 = K1 / e^2

Loading runs along K1 a; unloading (and reloading below a_max) along K2 (a - a0), reaching
zero force at nu_0. The energy returned is K1/K2 of the energy stored, so the restitution is
e = sqrt(K1/K2). The contact record is kept while 0 < a (including a < a0, where the force is
zero but the floes are not yet apart) and dropped when a <= 0.

Tangential contact, incrementally slipping (after Mindlin & Deresiewicz): a signed force T
along ``t = (-n_y, n_x)``, n the unit vector from i to j, with turning-point force T*
(0 at first contact; set to T whenever the slip increment ds changes sign; rescaled
``T* <- T* N / N_old`` when N changes)::

    ds > 0:  K_T = K_T0 (1 - (T - T*) / (mu N - T*))^gamma
    ds < 0:  K_T = K_T0 (1 - (T* - T) / (mu N + T*))^gamma
    T <- T + K_T ds,   then |T| <= mu N

(base clipped to [0, 1], so K_T falls from K_T0 to 0 as T approaches the Coulomb limit).
Kinematics in 2D: ``ds = [(v_j - v_i).t - (r_i w_i + r_j w_j)] dt``; the force on i is
``-N n + T t`` and on j its opposite; the torques are ``r_i T`` on i and ``r_j T`` on j.
Fixed coast particles (Fig. 10b) act through the same laws with v = w = 0 and the coast's
friction coefficient.

Time integration: velocity Verlet (kick-drift-kick) with the forces of the end of the last
step stored in the state. Slip increments use the half-step velocities that moved the
floes, so T is the integral of the tangential spring along the path actually taken. The
velocity-dependent terms (water drag, Coriolis, drag torque) are evaluated with the same
half-step velocities, a first-order lag of dt/2 that changes the drag decay rate by a
relative ``k dt / 4`` (k = C_w cos b / rho h; 0.2 % at dt = 13 s) and leaves steady states
exact.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .jit import JIT

# Return codes of :func:`advance`.
REACHED, MAX_STEPS, TOO_FAST, NON_FINITE, CROSSED_COAST, INTERPENETRATION, SLOTS_FULL = range(7)

ContactLaw = namedtuple("ContactLaw", "K1 K2 KT0 gamma_t mu mu_coast")
ContactLaw.__doc__ = """Contact constants: K1, K2, KT0 (N m^-1), gamma_t, mu (floe-floe), mu_coast."""
Forcing = namedtuple("Forcing", "tau_ax tau_ay C_w cos_b sin_b f use_wind use_drag use_coriolis")
Forcing.__doc__ = """External forcing: wind stress (N m^-2), C_w (kg m^-2 s^-1), cos/sin beta,
f (s^-1), and which terms the scene needs."""

# Columns of the running maxima array.
MAX_FLOE_OVERLAP, MAX_COAST_OVERLAP, MAX_SPEED, MAX_CONTACTS = range(4)


# -- contact laws --------------------------------------------------------------------------

@njit(**JIT)
def normal_force(a, a_max, K1, K2):
    """Latching-spring normal force (Walton & Braun 1986; Section 5, Fig. 3), N.

    Parameters
    ----------
    a : float
        Overlap nu, m.
    a_max : float
        Largest overlap reached in this contact so far (including ``a``), m.
    K1, K2 : float
        Loading and unloading stiffness, N m^-1.
    """
    a0 = a_max * (1.0 - K1 / K2)
    return max(0.0, min(K1 * a, K2 * (a - a0)))


@njit(**JIT)
def tangential_force(T, T_star, direction, ds, N, N_old, KT0, gamma_t, mu):
    """Incrementally slipping friction (Walton & Braun 1986 after Mindlin & Deresiewicz).

    Parameters
    ----------
    T : float
        Tangential force before the increment, N (positive along t).
    T_star : float
        Turning-point force, N.
    direction : int
        Sign of the previous slip increment (0 before the first).
    ds : float
        Slip increment of the contact point of j relative to i along t, m.
    N, N_old : float
        Normal force now and at the previous step, N.
    KT0 : float
        Initial tangential stiffness, N m^-1.
    gamma_t : float
        Exponent of the stiffness decay.
    mu : float
        Coulomb friction coefficient.

    Returns
    -------
    (T, T_star, direction)
        Updated force (N, ``|T| <= mu N``), turning point and slip direction.
    """
    if N_old > 0.0:
        T_star *= N / N_old
    else:
        # The force was zero (new or latched contact): T was zero and no turning point remains.
        T_star = 0.0
    s = 0
    if ds > 0.0:
        s = 1
    elif ds < 0.0:
        s = -1
    if s != 0:
        if direction != 0 and s != direction:
            T_star = T
        direction = s
    muN = mu * N
    base = 1.0
    if s > 0:
        den = muN - T_star
        base = 1.0 - (T - T_star) / den if den > 0.0 else 0.0
    elif s < 0:
        den = muN + T_star
        base = 1.0 - (T_star - T) / den if den > 0.0 else 0.0
    base = min(1.0, max(0.0, base))
    T = T + KT0 * base**gamma_t * ds
    if T > muN:
        T = muN
    elif T < -muN:
        T = -muN
    return T, T_star, direction


@njit(**JIT)
def _update_contact(i, s, a, vt, h, mu, law, hist, direction):
    """Advance the contact in slot s of floe i by one step; returns (N, T)."""
    amax, T_arr, Ts_arr, Nold = hist
    if a > amax[i, s]:
        amax[i, s] = a
    N = normal_force(a, amax[i, s], law.K1, law.K2)
    T, Ts, dr = tangential_force(T_arr[i, s], Ts_arr[i, s], direction[i, s], vt * h, N,
                                 Nold[i, s], law.KT0, law.gamma_t, mu)
    T_arr[i, s] = T
    Ts_arr[i, s] = Ts
    direction[i, s] = dr
    Nold[i, s] = N
    return N, T


@njit(**JIT)
def _slot(partner, n_used, i, j, hist, direction):
    """Slot of floe i holding partner j, opened (history zeroed) if new; -1 when full.

    The occupied slots of floe i are ``0 .. n_used[i] - 1``, so a search reads only them.
    """
    for s in range(n_used[i]):
        if partner[i, s] == j:
            return s
    s = n_used[i]
    if s >= partner.shape[1]:
        return -1
    n_used[i] = s + 1
    partner[i, s] = j
    for arr in hist:
        arr[i, s] = 0.0
    direction[i, s] = 0
    return s


@njit(**JIT)
def _drop(i, s, partner, n_used, direction, hist, scratch):
    """Close slot s of floe i, moving its last occupied slot into it (slots stay packed)."""
    last = n_used[i] - 1
    if s != last:
        partner[i, s] = partner[i, last]
        direction[i, s] = direction[i, last]
        for arr in hist:
            arr[i, s] = arr[i, last]
        for arr in scratch:
            arr[i, s] = arr[i, last]
    partner[i, last] = -1
    n_used[i] = last


# -- external forces (Eqs. 2-5, 35) ---------------------------------------------------------

@njit(**JIT)
def wind_drag_force(area, tau_ax, tau_ay):
    """Wind drag on a floe, ``A tau_a`` (Eq. 2 in the component form of Eqs. 4-5), N.

    ``tau_a = C_a (U_a cos a - V_a sin a, U_a sin a + V_a cos a)`` in N m^-2 (precomputed,
    independent of the ice velocity); ``area`` in m^2.
    """
    return area * tau_ax, area * tau_ay


@njit(**JIT)
def water_drag_force(u, v, area, C_w, cos_b, sin_b):
    """Water drag on a floe, ``-A tau_w`` (Eq. 3 in the component form of Eqs. 4-5), N.

    ``A C_w (v sin b - u cos b, -(v cos b + u sin b))`` with u, v in m s^-1, C_w in
    kg m^-2 s^-1; it opposes the motion (erratum 6 on Eq. 35).
    """
    return area * C_w * (v * sin_b - u * cos_b), -area * C_w * (v * cos_b + u * sin_b)


@njit(**JIT)
def coriolis_force(u, v, m, f):
    """Coriolis force ``-m f k x v = (m f v, -m f u)`` (Eqs. 1, 4-5; erratum 6), N."""
    return m * f * v, -m * f * u


@njit(**JIT)
def water_drag_torque(w, r, C_w, cos_b):
    """Water-drag torque on a floe spinning at w (s^-1), ``-C_w cos(b) w pi r^4 / 2``, N m.

    Derived in the module docstring from Eq. 3 integrated over the floe's bottom.
    """
    return -C_w * cos_b * w * math.pi * r**4 / 2.0


@njit(**JIT)
def _external(i, u, v, w, r, m, area, forcing, fcx, fcy, tcz):
    """Total force and torque on floe i: contacts plus the terms the scene needs."""
    wx = wy = dx = dy = cx = cy = dtq = 0.0
    if forcing.use_wind:
        wx, wy = wind_drag_force(area[i], forcing.tau_ax, forcing.tau_ay)
    if forcing.use_drag:
        dx, dy = water_drag_force(u[i], v[i], area[i], forcing.C_w, forcing.cos_b, forcing.sin_b)
        dtq = water_drag_torque(w[i], r[i], forcing.C_w, forcing.cos_b)
    if forcing.use_coriolis:
        cx, cy = coriolis_force(u[i], v[i], m[i], forcing.f)
    # Eq. 35 (signs of Eqs. 4-5) and Eq. 36: one visible sum.
    return fcx + wx + dx + cx, fcy + wy + dy + cy, tcz + dtq


@njit(**JIT)
def external_forces(u, v, w, r, m, area, forcing, fx, fy, tq):
    """External force and torque on every floe (no contacts), written into fx, fy, tq.

    The rigid-body baseline applies these through pymunk; same terms as the DEM.
    """
    for i in range(u.shape[0]):
        fx[i], fy[i], tq[i] = _external(i, u, v, w, r, m, area, forcing, 0.0, 0.0, 0.0)


# -- neighbour search ------------------------------------------------------------------------

@njit(**JIT)
def cell_list(x, y, cell, period, y0, max_cells):
    """Counting-sort cell list of points.

    Cells are ``cell`` wide in x and at least ``cell`` tall in y (a whole number of rows per
    period when ``period > 0``); the cell size grows until there are at most ``max_cells``.

    Returns
    -------
    (x_lo, y_lo, cell_x, cell_y, nx, ny, start, items)
        Points of cell c = gx * ny + gy are ``items[start[c]:start[c + 1]]``, in index order.
    """
    n = x.shape[0]
    if n == 0:
        return 0.0, y0, cell, cell, 0, 0, np.zeros(1, np.int64), np.zeros(0, np.int64)
    x_lo = x.min()
    width = x.max() - x_lo
    y_lo = y0 if period > 0.0 else y.min()
    height = period if period > 0.0 else y.max() - y_lo
    while True:
        nx = int(width / cell) + 1
        if period > 0.0:
            ny = max(1, int(period / cell))
            cell_y = period / ny
        else:
            ny = int(height / cell) + 1
            cell_y = cell
        if nx * ny <= max_cells:
            break
        cell *= 2.0
    counts = np.zeros(nx * ny + 1, np.int64)
    home = np.empty(n, np.int64)
    for i in range(n):
        gx = min(nx - 1, max(0, int((x[i] - x_lo) / cell)))
        gy = min(ny - 1, max(0, int((y[i] - y_lo) / cell_y)))
        home[i] = gx * ny + gy
        counts[home[i] + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    items = np.empty(n, np.int64)
    for i in range(n):
        items[fill[home[i]]] = i
        fill[home[i]] += 1
    return x_lo, y_lo, cell, cell_y, nx, ny, start, items


@njit(**JIT)
def _row_repeats(oy, ny, periodic):
    """Whether row offset ``oy`` revisits a row (periodic strip with fewer than three rows)."""
    return periodic and ((ny == 1 and oy != 0) or (ny == 2 and oy == 1))


@njit(**JIT)
def _half_stencil(ny, periodic):
    """Cell offsets (ox, oy) visiting each pair of neighbouring cells once; in the own cell
    (0, 0) point p pairs with q > p. A periodic strip of fewer than three rows drops the
    offsets that would revisit a row."""
    if periodic and ny == 1:
        return np.array([[0, 0], [1, 0]])
    if periodic and ny == 2:
        return np.array([[0, 0], [0, 1], [1, 0], [1, 1]])
    return np.array([[0, 0], [0, 1], [1, -1], [1, 0], [1, 1]])


# -- forces ------------------------------------------------------------------------------

@njit(**JIT)
def compute_forces(kin, load, props, partner, n_used, direction, hist, scratch, coast, cgrid,
                   law, forcing, period, y0, maxima, h):
    """Contact and external forces at the current positions; advances contact histories.

    Parameters
    ----------
    kin : tuple of ndarray
        ``(x, y, u, v, w)``: positions (m) now, velocities (m s^-1, s^-1) of the step that
        brought the floes here (they give the slip increments).
    load : tuple of ndarray
        ``(fx, fy, tq, pn)``, written: force (N), torque (N m) and ``sum_c r N_c`` (N m).
    props : tuple of ndarray
        ``(r, m, inertia, area)``.
    partner, direction : ndarray (n, S)
        Contact slots: partner index (j < n a floe, n + k coast particle k, -1 free) and the
        sign of the last slip increment.
    n_used : ndarray (n,)
        Occupied slots per floe; they are packed at the front of each row.
    hist : tuple of ndarray (n, S)
        ``(a_max, T, T_star, N_old)`` of each slot.
    scratch : tuple of ndarray (n, S)
        ``(fx, fy, torque_i, torque_j, N)`` of each slot, this step.
    coast : tuple of ndarray
        Fixed coast particles ``(cx, cy, cr)``.
    cgrid : tuple
        Their cell list, :func:`cell_list` output.
    law, forcing : ContactLaw, Forcing
    period, y0 : float
        Periodicity in y (period 0: open).
    maxima : ndarray
        Running maxima, updated (see ``MAX_*``).
    h : float
        Length of the step just taken, s (0 at t = 0: no slip).

    Returns
    -------
    (code, i, j)
        0, or ``CROSSED_COAST`` / ``INTERPENETRATION`` / ``SLOTS_FULL`` with the floe (and
        partner) that caused it; the forces are complete either way.
    """
    x, y, u, v, w = kin
    fx, fy, tq, pn = load
    r, m, inertia, area = props
    sfx, sfy, sti, stj, sN = scratch
    cx, cy, cr = coast
    c_xlo, c_ylo, c_cell, c_celly, c_nx, c_ny, c_start, c_items = cgrid
    n = x.shape[0]
    periodic = period > 0.0
    code = 0
    bad_i = -1
    bad_j = -1

    x_lo, y_lo, cell, cell_y, nx, ny, start, items = cell_list(
        x, y, 2.0 * r.max() * (1.0 + 1e-12), period, y0, 4 * n + 64)

    for i in range(n):
        for s in range(n_used[i]):
            sN[i, s] = -1.0  # not seen this step

    # Pass 1: each pair once (half stencil); its record lives in the slots of its lower
    # index i, with n pointing from i to j.
    stencil = _half_stencil(ny, periodic)
    for q in range(n):
        gxq = min(nx - 1, max(0, int((x[q] - x_lo) / cell)))
        gyq = min(ny - 1, max(0, int((y[q] - y_lo) / cell_y)))
        for o in range(stencil.shape[0]):
            gx = gxq + stencil[o, 0]
            gy = gyq + stencil[o, 1]
            if gx >= nx:
                continue
            if periodic:
                gy = gy % ny
            elif gy < 0 or gy >= ny:
                continue
            c = gx * ny + gy
            for kk in range(start[c], start[c + 1]):
                p = items[kk]
                if o == 0 and p <= q:
                    continue
                i = min(p, q)
                j = max(p, q)
                dx = x[j] - x[i]
                dy = y[j] - y[i]
                if periodic:
                    dy -= period * math.floor(dy / period + 0.5)
                d = math.sqrt(dx * dx + dy * dy)
                a = r[i] + r[j] - d
                if a <= 0.0:
                    continue
                ratio = a / min(r[i], r[j])
                if ratio > maxima[MAX_FLOE_OVERLAP]:
                    maxima[MAX_FLOE_OVERLAP] = ratio
                if (ratio >= 1.0 or d == 0.0) and code == 0:
                    code, bad_i, bad_j = INTERPENETRATION, i, j
                if d == 0.0:
                    continue
                s = _slot(partner, n_used, i, j, hist, direction)
                if s < 0:
                    if code == 0:
                        code, bad_i, bad_j = SLOTS_FULL, i, j
                    continue
                nxv, nyv = dx / d, dy / d
                vt = (u[j] - u[i]) * (-nyv) + (v[j] - v[i]) * nxv - (r[i] * w[i] + r[j] * w[j])
                N, T = _update_contact(i, s, a, vt, h, law.mu, law, hist, direction)
                sfx[i, s] = -N * nxv - T * nyv
                sfy[i, s] = -N * nyv + T * nxv
                sti[i, s] = r[i] * T
                stj[i, s] = r[j] * T
                sN[i, s] = N

    for i in range(n):
        # Fixed coast particles: partner code n + k, same laws with v = w = 0.
        if c_nx > 0:
            gxi = int(math.floor((x[i] - c_xlo) / c_cell))
            yy = y[i] - c_ylo
            if periodic:
                yy -= period * math.floor(yy / period)
            gyi = int(math.floor(yy / c_celly))
            for ox in range(-1, 2):
                gx = gxi + ox
                if gx < 0 or gx >= c_nx:
                    continue
                for oy in range(-1, 2):
                    if _row_repeats(oy, c_ny, periodic):
                        continue
                    gy = gyi + oy
                    if periodic:
                        gy = gy % c_ny
                    elif gy < 0 or gy >= c_ny:
                        continue
                    c = gx * c_ny + gy
                    for kk in range(c_start[c], c_start[c + 1]):
                        k = c_items[kk]
                        dx = cx[k] - x[i]
                        dy = cy[k] - y[i]
                        if periodic:
                            dy -= period * math.floor(dy / period + 0.5)
                        d = math.sqrt(dx * dx + dy * dy)
                        a = r[i] + cr[k] - d
                        if a <= 0.0:
                            continue
                        ratio = a / r[i]
                        if ratio > maxima[MAX_COAST_OVERLAP]:
                            maxima[MAX_COAST_OVERLAP] = ratio
                        if d <= cr[k] and code == 0:
                            # The centre is past the coast particle's surface: through the coast.
                            code, bad_i, bad_j = CROSSED_COAST, i, n + k
                        if d == 0.0:
                            continue
                        s = _slot(partner, n_used, i, n + k, hist, direction)
                        if s < 0:
                            if code == 0:
                                code, bad_i, bad_j = SLOTS_FULL, i, n + k
                            continue
                        nxv, nyv = dx / d, dy / d
                        vt = -u[i] * (-nyv) - v[i] * nxv - r[i] * w[i]
                        N, T = _update_contact(i, s, a, vt, h, law.mu_coast, law, hist, direction)
                        sfx[i, s] = -N * nxv - T * nyv
                        sfy[i, s] = -N * nyv + T * nxv
                        sti[i, s] = r[i] * T
                        stj[i, s] = 0.0
                        sN[i, s] = N

    # Contacts not seen this step have a <= 0: the floes are apart, the record goes.
    for i in range(n):
        s = 0
        while s < n_used[i]:
            if sN[i, s] < 0.0:
                _drop(i, s, partner, n_used, direction, hist, scratch)
            else:
                s += 1
        if n_used[i] > maxima[MAX_CONTACTS]:
            maxima[MAX_CONTACTS] = n_used[i]

    # Pass 2: gather pair forces, equal and opposite, in a fixed order.
    for i in range(n):
        fx[i] = 0.0
        fy[i] = 0.0
        tq[i] = 0.0
        pn[i] = 0.0
    for i in range(n):
        for s in range(n_used[i]):
            j = partner[i, s]
            fx[i] += sfx[i, s]
            fy[i] += sfy[i, s]
            tq[i] += sti[i, s]
            pn[i] += r[i] * sN[i, s]
            if j < n:
                fx[j] -= sfx[i, s]
                fy[j] -= sfy[i, s]
                tq[j] += stj[i, s]
                pn[j] += r[j] * sN[i, s]

    # Pass 3: external forces.
    for i in range(n):
        fx[i], fy[i], tq[i] = _external(i, u, v, w, r, m, area, forcing, fx[i], fy[i], tq[i])
    return code, bad_i, bad_j


# -- the time loop ---------------------------------------------------------------------------

@njit(**JIT)
def advance(kin, load, props, partner, n_used, direction, hist, scratch, coast, cgrid, law,
            forcing, period, y0, max_speed, maxima, t, t_target, dt, max_steps):
    """Advance by velocity-Verlet steps until ``t == t_target`` or ``max_steps`` were taken.

    A step is: half kick with the stored forces, drift, :func:`compute_forces`, half kick.
    The last step is shortened to land exactly on ``t_target``; a remainder within 1e-9 of
    dt is taken as a full step of dt (t is set to ``t_target``), so the steps do not depend
    on which step-grid times were targets. The run stops at the first sign of instability.

    Returns
    -------
    (code, i, j, steps, t)
        ``REACHED`` or ``MAX_STEPS``, else the instability code with the floe (and partner)
        that caused it; steps taken and the new time (s).
    """
    x, y, u, v, w = kin
    fx, fy, tq, pn = load
    r, m, inertia, area = props
    n = x.shape[0]
    steps = 0
    while t < t_target:
        if steps >= max_steps:
            return MAX_STEPS, -1, -1, steps, t
        remaining = t_target - t
        last = remaining <= dt * (1.0 + 1e-9)
        # A remainder within round-off of dt is a full step, so runs that stop at targets
        # on the step grid and runs that do not take bit-identical steps.
        h = dt if remaining >= dt * (1.0 - 1e-9) else remaining
        bad = -1
        for i in range(n):
            u[i] += 0.5 * h * fx[i] / m[i]
            v[i] += 0.5 * h * fy[i] / m[i]
            w[i] += 0.5 * h * tq[i] / inertia[i]
            x[i] += h * u[i]
            y[i] += h * v[i]
            if period > 0.0:
                y[i] -= period * math.floor((y[i] - y0) / period)
            if bad < 0 and not (math.isfinite(x[i]) and math.isfinite(y[i])):
                bad = i
        steps += 1
        t = t_target if last else t + h
        if bad >= 0:
            return NON_FINITE, bad, -1, steps, t
        code, bi, bj = compute_forces(kin, load, props, partner, n_used, direction, hist, scratch,
                                      coast, cgrid, law, forcing, period, y0, maxima, h)
        for i in range(n):
            u[i] += 0.5 * h * fx[i] / m[i]
            v[i] += 0.5 * h * fy[i] / m[i]
            w[i] += 0.5 * h * tq[i] / inertia[i]
            speed = max(math.sqrt(u[i] * u[i] + v[i] * v[i]), abs(w[i]) * r[i])
            if not math.isfinite(speed):
                if bad < 0:
                    bad = i
                continue
            if speed > maxima[MAX_SPEED]:
                maxima[MAX_SPEED] = speed
            if speed > max_speed and code == 0 and bad < 0:
                code, bi, bj = TOO_FAST, i, -1
        if bad >= 0:
            return NON_FINITE, bad, -1, steps, t
        if code != 0:
            return code, bi, bj, steps, t
    return REACHED, -1, -1, steps, t


# -- overlap statistics of the rigid-body baseline ----------------------------------------

@njit(**JIT)
def rigid_overlaps(x, y, r, period, y0, segments, maxima):
    """Overlaps of pymunk floes: pairs over the smaller radius, coast over the floe radius.

    Parameters
    ----------
    x, y, r : ndarray
        Floe centres and radii, m.
    period, y0 : float
        Periodicity in y (0: open).
    segments : ndarray (K, 6)
        Coast pieces ``x0, y0, x1, y1, nx, ny`` with n the normal into the water.
    maxima : ndarray
        Running maxima, updated (``MAX_FLOE_OVERLAP``, ``MAX_COAST_OVERLAP``).

    Returns
    -------
    (n_contacts, crossed)
        Overlapping pairs now, and the first floe whose centre is on the land side (-1).
    """
    n = x.shape[0]
    periodic = period > 0.0
    x_lo, y_lo, cell, cell_y, nx, ny, start, items = cell_list(
        x, y, 2.0 * r.max() * (1.0 + 1e-12), period, y0, 4 * n + 64)
    contacts = 0
    for i in range(n):
        gxi = min(nx - 1, max(0, int((x[i] - x_lo) / cell)))
        gyi = min(ny - 1, max(0, int((y[i] - y_lo) / cell_y)))
        for ox in range(-1, 2):
            gx = gxi + ox
            if gx < 0 or gx >= nx:
                continue
            for oy in range(-1, 2):
                if _row_repeats(oy, ny, periodic):
                    continue
                gy = gyi + oy
                if periodic:
                    gy = gy % ny
                elif gy < 0 or gy >= ny:
                    continue
                c = gx * ny + gy
                for k in range(start[c], start[c + 1]):
                    j = items[k]
                    if j <= i:
                        continue
                    dx = x[j] - x[i]
                    dy = y[j] - y[i]
                    if periodic:
                        dy -= period * math.floor(dy / period + 0.5)
                    a = r[i] + r[j] - math.sqrt(dx * dx + dy * dy)
                    if a > 0.0:
                        contacts += 1
                        ratio = a / min(r[i], r[j])
                        if ratio > maxima[MAX_FLOE_OVERLAP]:
                            maxima[MAX_FLOE_OVERLAP] = ratio
    crossed = -1
    for i in range(n):
        best = math.inf
        sign = 1.0
        for k in range(segments.shape[0]):
            ax, ay, bx, by, snx, sny = segments[k]
            ex, ey = bx - ax, by - ay
            t = ((x[i] - ax) * ex + (y[i] - ay) * ey) / (ex * ex + ey * ey)
            t = min(1.0, max(0.0, t))
            qx, qy = x[i] - (ax + t * ex), y[i] - (ay + t * ey)
            d = math.sqrt(qx * qx + qy * qy)
            if d < best:
                best = d
                sign = 1.0 if qx * snx + qy * sny >= 0.0 else -1.0
        gap = sign * best
        if gap < r[i]:
            ratio = (r[i] - gap) / r[i]
            if ratio > maxima[MAX_COAST_OVERLAP]:
                maxima[MAX_COAST_OVERLAP] = ratio
        if gap < 0.0 and crossed < 0:
            crossed = i
    return contacts, crossed
