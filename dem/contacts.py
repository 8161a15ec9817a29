"""Contact forces of the DEM (numba): the contact laws and the pass that sums them.

Model: the discrete-particle method of Gutfraind & Savage (1997), Section 5, with the contact
laws of Walton & Braun (1986) as reconstructed in docs/physics.md ("The discrete floes
(Section 5)"; the 1986 text was not available to us). No I/O, no callables passed in; arrays
and scalars only.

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
Kinematics in 2D: ``ds = [(v_j - v_i).t - (r_i w_i + r_j w_j)] dt`` (:func:`slip_increment`);
the force on i is ``-N n + T t`` (:func:`pair_force`) and on j its opposite; the torques are
``r_i T`` on i and ``r_j T`` on j. Fixed coast particles (Fig. 10b) act through the same laws
with v = w = 0 and the coast's friction coefficient.

Slip increments use the half-step velocities that moved the floes (:mod:`dem.kernels`), so T
is the integral of the tangential spring along the path actually taken. The pair loops of
:func:`compute_forces` pass no arrays to helper calls (each such call costs numba reference
counting): the per-pair arithmetic is in small functions of scalars.
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from .forcing import add_external
from .jit import JIT
from .neighbours import separation

# Codes of :func:`compute_forces` (0: none); they continue the numbering of the time loop's
# codes in :mod:`dem.kernels`, so one code names one cause.
CROSSED_COAST, INTERPENETRATION, SLOTS_FULL = 4, 5, 6

ContactLaw = namedtuple("ContactLaw", "K1 K2 KT0 gamma_t mu mu_coast")
ContactLaw.__doc__ = """Contact constants: K1, K2, KT0 (N m^-1), gamma_t, mu (floe-floe), mu_coast."""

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


# -- the per-pair arithmetic -----------------------------------------------------------------


@njit(inline="always", **JIT)
def pair_geometry(xi, yi, ri, xj, yj, rj, period):
    """Overlap ``a``, distance ``d`` and unit normal from disk i to disk j (m); minimum image
    in y when ``period > 0``."""
    dx, dy = separation(xi, yi, xj, yj, period)
    d = math.sqrt(dx * dx + dy * dy)
    return ri + rj - d, d, dx / d, dy / d


@njit(inline="always", **JIT)
def slip_increment(ui, vi, rwi, uj, vj, rwj, nx, ny, h):
    """Slip ``ds = [(v_j - v_i).t - (r_i w_i + r_j w_j)] h`` of the contact point of j relative
    to i along ``t = (-n_y, n_x)``, m, over a step of h (s); ``rw`` a disk's rim speed r w."""
    return ((uj - ui) * (-ny) + (vj - vi) * nx - (rwi + rwj)) * h


@njit(inline="always", **JIT)
def pair_force(N, T, nx, ny):
    """Contact force on disk i, ``-N n + T t`` with ``t = (-n_y, n_x)``, N (on j: its opposite)."""
    return -N * nx - T * ny, -N * ny + T * nx


# -- the contact pass --------------------------------------------------------------------------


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


@njit(**JIT)
def compute_forces(
    kin, load, props, partner, n_used, direction, hist, seen, coast, nbr, law, forcing, period, maxima, h
):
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
        :func:`dem.neighbours.neighbour_lists` output, valid for the current positions (no floe moved more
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
        g_a[e], g_d[e], g_nx[e], g_ny[e] = pair_geometry(x[i], y[i], r[i], x[j], y[j], r[j], period)
    for e in range(cb_k.shape[0]):
        i = cb_i[e]
        kc = cb_k[e]
        q = n_fe + e
        g_a[q], g_d[q], g_nx[q], g_ny[q] = pair_geometry(x[i], y[i], r[i], cx[kc], cy[kc], cr[kc], period)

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
            ds = slip_increment(ui, vi, rwi, pu, pv, prw, nxv, nyv, h)
            if a > amax[i, s]:
                amax[i, s] = a
            N = normal_force(a, amax[i, s], law.K1, law.K2)
            Ts_arr[i, s], direction[i, s], base, muN = _slip_base(
                T_arr[i, s], Ts_arr[i, s], direction[i, s], ds, N, Nold[i, s], mu
            )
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
            cfx, cfy = pair_force(N, T, nxv, nyv)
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
        fx[i], fy[i], tq[i] = add_external(u[i], v[i], w[i], r[i], m[i], area[i], forcing, fx[i], fy[i], tq[i])
    return code, bad_i, bad_j
