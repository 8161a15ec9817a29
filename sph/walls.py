"""Frictional coast walls, Eqs. 25-26, on every segment and corner arc of the coast.

A particle has an imaginary diameter Delta. Where it projects onto a wall primitive (see
``scenes.coast``: segments, arcs of rounded corners, zero-radius arcs at sharp convex
corners) at a gap d < Delta/2, the wall pushes it along the water normal n (Eq. 25) and
rubs it with Coulomb friction against its tangential velocity (Eq. 26)::

    F_n = beta_bc (Delta/2 - d) n,        F_t = -mu |F_n| t,

t the unit vector of the particle's velocity along the wall. Forces act on the particle's
real mass ``rho_0 h_ice Delta^2``.

Chatter. Eq. 26 flips sign with the tangential velocity, so a particle that should stick
(friction able to hold it) would have its tangential velocity reversed every step. With
``wall_friction = "capped"`` (default) the friction deceleration is limited to ``|v_t| / dt``,
the value that brings the half-step tangential velocity exactly to rest over one step: a
sliding particle gets Eq. 26 unchanged (its ``|v_t| > mu |F_n| dt / m``), a sticking one is
held at rest instead of oscillating. ``"paper"`` applies Eq. 26 as printed.

Sharp concave corners need no primitive of their own: a particle in the corner touches both
segments and feels both walls, as a disk would.
"""

from __future__ import annotations

import math

from .jit import inline, strict_inline

TWO_PI = 2.0 * math.pi


@inline
def _angle_in_range(theta, th0, span):
    d = theta - th0
    d = d - TWO_PI * math.floor(d / TWO_PI)
    return d < span


@inline
def wall_acceleration(px, py, u, v, segs, arcs, half_delta, beta_over_m, mu, dt, capped):
    """Acceleration (m s^-2) of a particle at (px, py) with velocity (u, v) from all walls.

    Parameters
    ----------
    segs : (Ns, 6) array
        ``x0, y0, x1, y1, nx, ny`` (n into the water).
    arcs : (Na, 6) array
        ``cx, cy, R, theta0, span, s`` (s = +1 water outside, -1 inside).
    beta_over_m : float
        ``beta_bc / (rho_0 h_ice Delta^2)``, s^-2.
    """
    ax = 0.0
    ay = 0.0
    ns = segs.shape[0]
    for k in range(ns):
        x0 = segs[k, 0]
        y0 = segs[k, 1]
        dx = segs[k, 2] - x0
        dy = segs[k, 3] - y0
        t = ((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy)
        # Half-open feet so that a smooth coast hands each point to one primitive.
        if t < 0.0 or t >= 1.0 and not (k == ns - 1 and t <= 1.0):
            continue
        nx = segs[k, 4]
        ny = segs[k, 5]
        gap = (px - x0) * nx + (py - y0) * ny
        if gap < half_delta:
            fx, fy = _normal_and_friction(gap, nx, ny, u, v, half_delta, beta_over_m, mu, dt, capped)
            ax += fx
            ay += fy
    for k in range(arcs.shape[0]):
        rx = px - arcs[k, 0]
        ry = py - arcs[k, 1]
        r = math.sqrt(rx * rx + ry * ry)
        if r == 0.0 or not _angle_in_range(math.atan2(ry, rx), arcs[k, 3], arcs[k, 4]):
            continue
        s = arcs[k, 5]
        gap = s * (r - arcs[k, 2])
        if gap < half_delta:
            fx, fy = _normal_and_friction(gap, s * rx / r, s * ry / r, u, v, half_delta,
                                          beta_over_m, mu, dt, capped)
            ax += fx
            ay += fy
    return ax, ay


@inline
def _normal_and_friction(gap, nx, ny, u, v, half_delta, beta_over_m, mu, dt, capped):
    """Eq. 25 plus Eq. 26 for one contact, per unit real mass."""
    an = beta_over_m * (half_delta - gap)                # |F_n| / m
    vn = u * nx + v * ny
    tx = u - vn * nx
    ty = v - vn * ny
    vt = math.sqrt(tx * tx + ty * ty)
    if vt == 0.0 or mu == 0.0:
        return an * nx, an * ny
    at = mu * an                                           # mu |F_n| / m
    if capped and at * dt > vt:
        at = vt / dt
    return an * nx - at * tx / vt, an * ny - at * ty / vt


@strict_inline
def signed_gap(px, py, segs, arcs, verts):
    """Distance of a point from the coast, positive on the water side, m.

    The nearest primitive decides (clamped to its ends); a sharp concave vertex decides by
    its pseudo-normal. Mirrors ``scenes.CoastGeometry.signed_distance``.
    """
    best = 1e300
    sign = 1.0
    for k in range(segs.shape[0]):
        x0 = segs[k, 0]
        y0 = segs[k, 1]
        dx = segs[k, 2] - x0
        dy = segs[k, 3] - y0
        t = ((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy)
        t = min(1.0, max(0.0, t))
        qx = px - (x0 + t * dx)
        qy = py - (y0 + t * dy)
        d = math.sqrt(qx * qx + qy * qy)
        if d < best:
            best = d
            sign = 1.0 if qx * segs[k, 4] + qy * segs[k, 5] >= 0.0 else -1.0
    for k in range(arcs.shape[0]):
        rx = px - arcs[k, 0]
        ry = py - arcs[k, 1]
        r = math.sqrt(rx * rx + ry * ry)
        th = math.atan2(ry, rx) - arcs[k, 3]
        th = th - TWO_PI * math.floor(th / TWO_PI)
        if th < arcs[k, 4]:
            d = abs(r - arcs[k, 2])
            if d < best:
                best = d
                sign = 1.0 if arcs[k, 5] * (r - arcs[k, 2]) >= 0.0 else -1.0
    for k in range(verts.shape[0]):
        qx = px - verts[k, 0]
        qy = py - verts[k, 1]
        d = math.sqrt(qx * qx + qy * qy)
        if d <= best * (1.0 + 1e-12) + 1e-9:
            best = d
            sign = 1.0 if qx * verts[k, 2] + qy * verts[k, 3] >= 0.0 else -1.0
    return sign * best
