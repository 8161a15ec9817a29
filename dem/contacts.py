"""DEM kernels (numba): contact laws, neighbour search, external forces and the time loop.

Every kernel the compiled time loop calls lives in this file, because numba's cache does
not notice edits to jitted functions in other files (:mod:`dem.jit`). No I/O, no callables
passed in; arrays and scalars only.

Model: the discrete-particle method of Gutfraind & Savage (1997), Section 5, with the contact
laws of Walton & Braun (1986) as reconstructed in docs/physics.md ("The discrete floes
(Section 5)"; the 1986 text was not available to us).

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

Neighbour search: Verlet lists (:func:`neighbour_lists`). Each floe lists the floes j > i and
the coast particles within contact distance plus a skin, found through cell lists; the lists
are rebuilt only once a floe has moved 0.45 skin from where they were built
(:func:`lists_stale`), so no pair outside them can overlap. Rows are sorted by partner, so a
step meets its contacts, opens their slots and sums their forces in one order whenever the
lists were built: results do not depend on the skin or on when lists were rebuilt, and a
restored run rebuilds them without changing a bit. The hot loop of :func:`compute_forces`
passes no arrays to helper calls (each such call costs numba reference counting).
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
    T_star, direction, base, muN = _slip_base(T, T_star, direction, ds, N, N_old, mu)
    return _slip_finish(T, _stiffness(base, KT0, gamma_t), ds, muN), T_star, direction


@njit(**JIT)
def _slip_base(T, T_star, direction, ds, N, N_old, mu):
    """First half of :func:`tangential_force`: turning point and slip direction after this
    increment, the base of the stiffness law (in [0, 1]) and the Coulomb limit mu N.

    Returns ``(T_star, direction, base, muN)``.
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
    return T_star, direction, min(1.0, max(0.0, base)), muN


@njit(**JIT)
def _stiffness_exact(base, gamma_t):
    """Whether ``base**gamma_t`` is exact without pow: 1^gamma = 1, 0^gamma = 0 (gamma > 0)."""
    return base == 1.0 or (base == 0.0 and gamma_t > 0.0)


@njit(**JIT)
def _stiffness(base, KT0, gamma_t):
    """Tangential stiffness ``K_T = K_T0 base^gamma``, N m^-1 (pow, the costliest operation
    of a contact, only where its value is not known exactly)."""
    if base == 1.0:
        return KT0
    if base == 0.0 and gamma_t > 0.0:
        return 0.0
    return KT0 * base**gamma_t


@njit(**JIT)
def _slip_finish(T, kt, ds, muN):
    """Second half of :func:`tangential_force`: ``T + K_T ds``, capped at ``|T| <= mu N``."""
    T = T + kt * ds
    if T > muN:
        T = muN
    elif T < -muN:
        T = -muN
    return T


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
def _external(u, v, w, r, m, area, forcing, fcx, fcy, tcz):
    """Total force and torque on a floe: contacts plus the terms the scene needs.

    Scalars only (a floe's u, v, w, r, m, area), so the per-floe call passes no arrays.
    """
    wx = wy = dx = dy = cx = cy = dtq = 0.0
    if forcing.use_wind:
        wx, wy = wind_drag_force(area, forcing.tau_ax, forcing.tau_ay)
    if forcing.use_drag:
        dx, dy = water_drag_force(u, v, area, forcing.C_w, forcing.cos_b, forcing.sin_b)
        dtq = water_drag_torque(w, r, forcing.C_w, forcing.cos_b)
    if forcing.use_coriolis:
        cx, cy = coriolis_force(u, v, m, forcing.f)
    # Eq. 35 (signs of Eqs. 4-5) and Eq. 36: one visible sum.
    return fcx + wx + dx + cx, fcy + wy + dy + cy, tcz + dtq


@njit(**JIT)
def external_forces(u, v, w, r, m, area, forcing, fx, fy, tq):
    """External force and torque on every floe (no contacts), written into fx, fy, tq.

    The rigid-body baseline applies these through pymunk; same terms as the DEM.
    """
    for i in range(u.shape[0]):
        fx[i], fy[i], tq[i] = _external(u[i], v[i], w[i], r[i], m[i], area[i], forcing,
                                        0.0, 0.0, 0.0)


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


@njit(inline="always", **JIT)
def _nearest_image_dy(dy, period):
    """``dy`` (m) reduced to its nearest periodic image in y when ``period > 0``."""
    if period > 0.0:
        dy -= period * math.floor(dy / period + 0.5)
    return dy


@njit(**JIT)
def _stencil_cells(gxi, gyi, nx, ny, periodic, cells):
    """The cells of the 3 x 3 stencil around cell (gxi, gyi) of an nx x ny grid, each once
    (a periodic strip with fewer than three rows does not revisit a row), written to
    ``cells`` in order of x offset, then y offset. Returns how many."""
    m = 0
    for ox in range(-1, 2):
        gx = gxi + ox
        if gx < 0 or gx >= nx:
            continue
        for oy in range(-1, 2):
            if periodic and ((ny == 1 and oy != 0) or (ny == 2 and oy == 1)):
                continue
            gy = gyi + oy
            if periodic:
                gy = gy % ny
            elif gy < 0 or gy >= ny:
                continue
            cells[m] = gx * ny + gy
            m += 1
    return m


@njit(**JIT)
def _sort_row(a, lo, hi):
    """Insertion sort of ``a[lo:hi]`` in place (rows are short)."""
    for p in range(lo + 1, hi):
        key = a[p]
        q = p - 1
        while q >= lo and a[q] > key:
            a[q + 1] = a[q]
            q -= 1
        a[q + 1] = key


@njit(**JIT)
def neighbour_lists(x, y, r, coast, cgrid, period, y0, skin):
    """Verlet lists: the partners each floe may touch while no floe moves more than skin/2.

    Floe i lists every floe j > i with ``|x_j - x_i| < r_i + r_j + skin`` and every coast
    particle k with ``|c_k - x_i| < r_i + r_k + skin``; each row is sorted by partner index, so
    the order in which :func:`compute_forces` meets contacts (and sums forces) does not depend
    on where the lists were built. The coast cell list ``cgrid`` must have cells at least
    ``r_max + r_coast_max + skin`` wide.

    Returns
    -------
    (index, work)
        ``index = (nb_start, nb_i, nb_j, cb_start, cb_i, cb_k, c_i, c_s, c_e, p_idx)``: the floe
        partners of i are ``nb_j[nb_start[i]:nb_start[i + 1]]`` and its coast particles
        ``cb_k[cb_start[i]:cb_start[i + 1]]``; ``nb_i``, ``cb_i`` the owner of each entry. The
        rest, and ``work`` (float arrays), are per-entry work arrays of
        :func:`compute_forces`, allocated here so that a step allocates nothing.
    """
    n = x.shape[0]
    periodic = period > 0.0
    cx, cy, cr = coast
    c_xlo, c_ylo, c_cell, c_celly, c_nx, c_ny, c_start, c_items = cgrid
    x_lo, y_lo, cell, cell_y, nx, ny, start, items = cell_list(
        x, y, (2.0 * r.max() + skin) * (1.0 + 1e-12), period, y0, 4 * n + 64)
    nb_start = np.zeros(n + 1, np.int64)
    cb_start = np.zeros(n + 1, np.int64)
    nb_i = nb_j = cb_i = cb_k = np.empty(0, np.int64)
    cells = np.empty(9, np.int64)
    # Pass 0 counts, pass 1 fills.
    for fill in range(2):
        if fill == 1:
            for i in range(n):
                nb_start[i + 1] += nb_start[i]
                cb_start[i + 1] += cb_start[i]
            nb_i = np.empty(nb_start[n], np.int64)
            nb_j = np.empty(nb_start[n], np.int64)
            cb_i = np.empty(cb_start[n], np.int64)
            cb_k = np.empty(cb_start[n], np.int64)
        for i in range(n):
            fn = nb_start[i] if fill == 1 else 0
            fc = cb_start[i] if fill == 1 else 0
            gxi = min(nx - 1, max(0, int((x[i] - x_lo) / cell)))
            gyi = min(ny - 1, max(0, int((y[i] - y_lo) / cell_y)))
            for q in range(_stencil_cells(gxi, gyi, nx, ny, periodic, cells)):
                c = cells[q]
                for kk in range(start[c], start[c + 1]):
                    j = items[kk]
                    if j <= i:
                        continue
                    dx = x[j] - x[i]
                    dy = _nearest_image_dy(y[j] - y[i], period)
                    reach = r[i] + r[j] + skin
                    if dx * dx + dy * dy < reach * reach:
                        if fill == 1:
                            nb_i[fn] = i
                            nb_j[fn] = j
                        fn += 1
            if c_nx > 0:
                gxi = int(math.floor((x[i] - c_xlo) / c_cell))
                yy = y[i] - c_ylo
                if periodic:
                    yy -= period * math.floor(yy / period)
                gyi = int(math.floor(yy / c_celly))
                for q in range(_stencil_cells(gxi, gyi, c_nx, c_ny, periodic, cells)):
                    c = cells[q]
                    for kk in range(c_start[c], c_start[c + 1]):
                        k = c_items[kk]
                        dx = cx[k] - x[i]
                        dy = _nearest_image_dy(cy[k] - y[i], period)
                        reach = r[i] + cr[k] + skin
                        if dx * dx + dy * dy < reach * reach:
                            if fill == 1:
                                cb_i[fc] = i
                                cb_k[fc] = k
                            fc += 1
            if fill == 0:
                nb_start[i + 1] = fn
                cb_start[i + 1] = fc
            else:
                _sort_row(nb_j, nb_start[i], fn)
                _sort_row(cb_k, cb_start[i], fc)
    size = nb_start[n] + cb_start[n]
    index = (nb_start, nb_i, nb_j, cb_start, cb_i, cb_k, np.empty(size, np.int64),
             np.empty(size, np.int64), np.empty(size, np.int64), np.empty(size, np.int64))
    work = (np.empty(size), np.empty(size), np.empty(size), np.empty(size), np.empty(size),
            np.empty(size), np.empty(size), np.empty(size))
    return index, work


@njit(**JIT)
def lists_stale(x, y, ref, period, limit):
    """Whether a floe has moved more than ``limit`` (m) from where the lists were built.

    With ``limit < skin / 2`` two floes not listed together are still more than
    ``r_i + r_j`` apart, and a floe is still clear of every coast particle it does not list.
    """
    xr, yr = ref
    lim2 = limit * limit
    for i in range(x.shape[0]):
        dx = x[i] - xr[i]
        dy = _nearest_image_dy(y[i] - yr[i], period)
        if dx * dx + dy * dy > lim2:
            return True
    return False


# -- forces ------------------------------------------------------------------------------

@njit(**JIT)
def _drop_unseen(partner, n_used, direction, hist, seen, maxima):
    """Close the slots not seen this step (a <= 0: the floes are apart), moving each floe's
    last occupied slot into the gap so the slots stay packed."""
    amax, T_arr, Ts_arr, Nold = hist
    for i in range(partner.shape[0]):
        s = 0
        while s < n_used[i]:
            if seen[i, s]:
                s += 1
                continue
            last = n_used[i] - 1
            if s != last:
                partner[i, s] = partner[i, last]
                direction[i, s] = direction[i, last]
                amax[i, s] = amax[i, last]
                T_arr[i, s] = T_arr[i, last]
                Ts_arr[i, s] = Ts_arr[i, last]
                Nold[i, s] = Nold[i, last]
                seen[i, s] = seen[i, last]
            partner[i, last] = -1
            n_used[i] = last
        if n_used[i] > maxima[MAX_CONTACTS]:
            maxima[MAX_CONTACTS] = n_used[i]


@njit(inline="always", **JIT)
def _pair_geometry(xi, yi, ri, xj, yj, rj, period):
    """Overlap ``a``, distance ``d`` and unit normal from disk i to disk j (m); minimum image
    in y when ``period > 0``. Scalars only: a call passing arrays costs reference counting."""
    dx = xj - xi
    dy = _nearest_image_dy(yj - yi, period)
    d = math.sqrt(dx * dx + dy * dy)
    return ri + rj - d, d, dx / d, dy / d


@njit(**JIT)
def compute_forces(kin, load, props, partner, n_used, direction, hist, seen, coast, nbr,
                   law, forcing, period, maxima, h):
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
    seen : ndarray (n, S) of bool
        Work array: whether the slot's contact was met this step.
    coast : tuple of ndarray
        Fixed coast particles ``(cx, cy, cr)``.
    nbr : tuple of ndarray
        :func:`neighbour_lists` output, valid for the current positions (no floe moved more
        than skin/2 since it was built).
    law, forcing : ContactLaw, Forcing
    period : float
        Periodicity in y (0: open).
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
    amax, T_arr, Ts_arr, Nold = hist
    cx, cy, cr = coast
    index, work = nbr
    nb_start, nb_i, nb_j, cb_start, cb_i, cb_k, c_i, c_s, c_e, p_idx = index
    g_a, g_d, g_nx, g_ny, c_T, c_muN, c_ds, c_kt = work
    n = x.shape[0]
    S = partner.shape[1]
    n_fe = nb_j.shape[0]
    code = 0
    bad_i = -1
    bad_j = -1

    # The step runs in four passes so that the independent work of many contacts overlaps
    # (one contact is a long chain of sqrt, divisions and pow): geometry of every listed
    # pair (flat loops, vectorised), the contact laws in contact order, the pow of the
    # stiffness law in one tight loop, then the tangential update and the force sums.

    # 1. Geometry of every listed pair: overlap a, distance d, unit normal n from i to j.
    for e in range(n_fe):
        i = nb_i[e]
        j = nb_j[e]
        g_a[e], g_d[e], g_nx[e], g_ny[e] = _pair_geometry(x[i], y[i], r[i], x[j], y[j], r[j],
                                                          period)
    for e in range(cb_k.shape[0]):
        i = cb_i[e]
        kc = cb_k[e]
        q = n_fe + e
        g_a[q], g_d[q], g_nx[q], g_ny[q] = _pair_geometry(x[i], y[i], r[i], cx[kc], cy[kc], cr[kc],
                                                          period)

    # 2. Contact laws. Each pair once, from its lower index i: its record lives in the slots
    # of i and n points from i to j. Floe i meets its listed floes, then its listed coast
    # particles (partner code n + k, the same laws with v = w = 0 and the coast's friction),
    # each in index order. No call here passes an array (that costs reference counting).
    for i in range(n):
        for s in range(n_used[i]):
            seen[i, s] = False
    nc = 0
    npow = 0
    for i in range(n):
        ri = r[i]
        ui = u[i]
        vi = v[i]
        rwi = ri * w[i]
        n_floe = nb_start[i + 1] - nb_start[i]
        for q in range(n_floe + cb_start[i + 1] - cb_start[i]):
            floe = q < n_floe
            if floe:
                e = nb_start[i] + q
                j = nb_j[e]
                pr = r[j]
                pu, pv, prw = u[j], v[j], r[j] * w[j]
                mu = law.mu
            else:
                e = n_fe + cb_start[i] + q - n_floe
                kc = cb_k[e - n_fe]
                j = n + kc
                pr = cr[kc]
                pu = pv = prw = 0.0
                mu = law.mu_coast
            a = g_a[e]
            if a <= 0.0:
                continue
            d = g_d[e]
            if floe:
                ratio = a / min(ri, pr)
                if ratio > maxima[MAX_FLOE_OVERLAP]:
                    maxima[MAX_FLOE_OVERLAP] = ratio
                if (ratio >= 1.0 or d == 0.0) and code == 0:
                    code, bad_i, bad_j = INTERPENETRATION, i, j
            else:
                ratio = a / ri
                if ratio > maxima[MAX_COAST_OVERLAP]:
                    maxima[MAX_COAST_OVERLAP] = ratio
                if d <= pr and code == 0:
                    # The centre is past the coast particle's surface: through the coast.
                    code, bad_i, bad_j = CROSSED_COAST, i, j
            if d == 0.0:
                continue
            # The slot of this pair: found among the occupied ones, or opened with a zero
            # history.
            used = n_used[i]
            s = 0
            while s < used and partner[i, s] != j:
                s += 1
            if s == used:
                if used == S:
                    if code == 0:
                        code, bad_i, bad_j = SLOTS_FULL, i, j
                    continue
                n_used[i] = used + 1
                partner[i, s] = j
                amax[i, s] = 0.0
                T_arr[i, s] = 0.0
                Ts_arr[i, s] = 0.0
                Nold[i, s] = 0.0
                direction[i, s] = 0
            nxv = g_nx[e]
            nyv = g_ny[e]
            vt = (pu - ui) * (-nyv) + (pv - vi) * nxv - (rwi + prw)
            ds = vt * h
            if a > amax[i, s]:
                amax[i, s] = a
            N = normal_force(a, amax[i, s], law.K1, law.K2)
            Ts_arr[i, s], direction[i, s], base, muN = _slip_base(
                T_arr[i, s], Ts_arr[i, s], direction[i, s], ds, N, Nold[i, s], mu)
            Nold[i, s] = N
            seen[i, s] = True
            c_i[nc] = i
            c_s[nc] = s
            c_e[nc] = e
            c_T[nc] = T_arr[i, s]
            c_muN[nc] = muN
            c_ds[nc] = ds
            if _stiffness_exact(base, law.gamma_t):
                c_kt[nc] = _stiffness(base, law.KT0, law.gamma_t)
            else:
                c_kt[nc] = base
                p_idx[npow] = nc
                npow += 1
            nc += 1

    # 3. The stiffness law's pow, one tight loop.
    for q in range(npow):
        c = p_idx[q]
        c_kt[c] = _stiffness(c_kt[c], law.KT0, law.gamma_t)

    # 4. Tangential update and forces: the pair force goes on i (summed in contact order)
    # and, opposite, on floe j.
    for i in range(n):
        fx[i] = 0.0
        fy[i] = 0.0
        tq[i] = 0.0
        pn[i] = 0.0
    c = 0
    for i in range(n):
        ri = r[i]
        fxi = fyi = tqi = pni = 0.0
        while c < nc and c_i[c] == i:
            s = c_s[c]
            e = c_e[c]
            T = _slip_finish(c_T[c], c_kt[c], c_ds[c], c_muN[c])
            T_arr[i, s] = T
            N = Nold[i, s]
            nxv = g_nx[e]
            nyv = g_ny[e]
            cfx = -N * nxv - T * nyv
            cfy = -N * nyv + T * nxv
            fxi += cfx
            fyi += cfy
            tqi += ri * T
            pni += ri * N
            j = partner[i, s]
            if j < n:
                fx[j] -= cfx
                fy[j] -= cfy
                tq[j] += r[j] * T
                pn[j] += r[j] * N
            c += 1
        fx[i] += fxi
        fy[i] += fyi
        tq[i] += tqi
        pn[i] += pni

    _drop_unseen(partner, n_used, direction, hist, seen, maxima)

    # External forces.
    for i in range(n):
        fx[i], fy[i], tq[i] = _external(u[i], v[i], w[i], r[i], m[i], area[i], forcing,
                                        fx[i], fy[i], tq[i])
    return code, bad_i, bad_j


# -- the time loop ---------------------------------------------------------------------------

@njit(**JIT)
def advance(kin, load, props, partner, n_used, direction, hist, seen, coast, cgrid, nbr, ref,
            law, forcing, period, y0, skin, max_speed, maxima, t, t_target, dt, max_steps):
    """Advance by velocity-Verlet steps until ``t == t_target`` or ``max_steps`` were taken.

    A step is: half kick with the stored forces, drift, :func:`compute_forces`, half kick.
    The neighbour lists ``nbr`` are rebuilt after a drift that leaves a floe more than
    0.45 skin from its position ``ref`` at the last build (``ref`` is then updated); the
    forces do not depend on when that happens. The last step is shortened to land exactly on
    ``t_target``; a remainder within 1e-9 of dt is taken as a full step of dt (t is set to
    ``t_target``), so the steps do not depend on which step-grid times were targets. The run
    stops at the first sign of instability.

    Returns
    -------
    (code, i, j, steps, t, nbr, builds)
        ``REACHED`` or ``MAX_STEPS``, else the instability code with the floe (and partner)
        that caused it; steps taken, the new time (s), the neighbour lists now and how many
        times they were rebuilt.
    """
    x, y, u, v, w = kin
    fx, fy, tq, pn = load
    r, m, inertia, area = props
    xr, yr = ref
    n = x.shape[0]
    limit = 0.45 * skin
    steps = 0
    builds = 0
    while t < t_target:
        if steps >= max_steps:
            return MAX_STEPS, -1, -1, steps, t, nbr, builds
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
            return NON_FINITE, bad, -1, steps, t, nbr, builds
        if lists_stale(x, y, ref, period, limit):
            nbr = neighbour_lists(x, y, r, coast, cgrid, period, y0, skin)
            xr[:] = x
            yr[:] = y
            builds += 1
        code, bi, bj = compute_forces(kin, load, props, partner, n_used, direction, hist, seen,
                                      coast, nbr, law, forcing, period, maxima, h)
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
            return NON_FINITE, bad, -1, steps, t, nbr, builds
        if code != 0:
            return code, bi, bj, steps, t, nbr, builds
    return REACHED, -1, -1, steps, t, nbr, builds


# -- overlap statistics of the rigid-body baseline ----------------------------------------

@njit(**JIT)
def coast_overlaps(x, y, r, segments, maxima):
    """Coast overlaps of pymunk floes, over the floe radius, by each centre's signed distance
    to the coast (the floe pairs are :func:`dem.packing.max_overlap`).

    Parameters
    ----------
    x, y, r : ndarray
        Floe centres and radii, m.
    segments : ndarray (K, 6)
        Coast pieces ``x0, y0, x1, y1, nx, ny`` with n the normal into the water.
    maxima : ndarray
        Running maxima, updated (``MAX_COAST_OVERLAP``).

    Returns
    -------
    int
        The first floe whose centre is on the land side (-1 when none).
    """
    n = x.shape[0]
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
    return crossed

