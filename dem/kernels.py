"""The DEM's compiled loops (numba): the time loop, and the coast overlaps of the pymunk baseline.

Time integration (:func:`advance`): velocity Verlet (kick-drift-kick) with the forces of the end
of the last step stored in the state, so Python is called once per ``advance``, not per step.
Slip increments use the half-step velocities that moved the floes, so T is the integral of the
tangential spring along the path actually taken (:mod:`dem.contacts`). The velocity-dependent
terms (water drag, Coriolis, drag torque; :mod:`dem.forcing`) are evaluated with the same
half-step velocities, a first-order lag of dt/2: the half-step velocities then decay by forward
Euler, ``u <- (1 - k dt) u``, a rate ``-ln(1 - k dt) / dt``, larger by a relative ``k dt / 2``
(k = C_w cos b / rho h; ``rho_w C_dw |u| cos b / rho h`` with quadratic drag), and steady states
are exact. The neighbour lists (:mod:`dem.neighbours`) are rebuilt when stale; the forces do not
depend on when.
"""

from __future__ import annotations

import math

from numba import njit

from .contacts import MAX_COAST_OVERLAP, MAX_SPEED, compute_forces
from .jit import JIT
from .neighbours import lists_stale, neighbour_lists

# Codes of :func:`advance`; :mod:`dem.contacts` continues the numbering with its own.
REACHED, MAX_STEPS, TOO_FAST, NON_FINITE = range(4)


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

