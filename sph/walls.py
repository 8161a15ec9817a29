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

Implicit walls (``sph.stress = "implicit"``, see ``sph.implicit``). The step there is backward
Euler in the velocity w, so both forces are taken at the end of the step:
``F_n = beta_bc (Delta/2 - d - dt w.n) n`` (the gap the particle will have, which makes the spring
stable at any step; explicitly its period of about 520 s bounds dt below about 165 s), and
Eq. 26 with the lagged velocity w_k of the nonlinear iteration, ``F_t = -mu |F_n| w_t / |w_t,k|``,
whose fixed point is Eq. 26 itself while sliding and rest (|w_t| -> 0) while friction can hold
the particle: implicit Coulomb friction needs no cap. ``implicit_wall_terms`` returns both as
``c + B w``, exact at ``w = w_k``.

With several coasts (an island, a basin) a particle can project onto a wall it lies far behind,
the far side of an island: only primitives it is less than Delta/2 behind act on it (a
particle any amount behind the coast line has crossed it, which stops the run).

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
    for k in range(segs.shape[0] + arcs.shape[0]):
        hit, gap, nx, ny = _primitive(k, px, py, segs, arcs, half_delta)
        if hit and gap < half_delta:
            fx, fy = _normal_and_friction(gap, nx, ny, u, v, half_delta, beta_over_m, mu, dt, capped)
            ax += fx
            ay += fy
    return ax, ay


@inline
def _normal_and_friction(gap, nx, ny, u, v, half_delta, beta_over_m, mu, dt, capped):
    """Eq. 25 plus Eq. 26 for one contact, per unit real mass."""
    an = beta_over_m * (half_delta - gap)  # |F_n| / m
    vn = u * nx + v * ny
    tx = u - vn * nx
    ty = v - vn * ny
    vt = math.sqrt(tx * tx + ty * ty)
    if vt == 0.0 or mu == 0.0:
        return an * nx, an * ny
    at = mu * an  # mu |F_n| / m
    if capped and at * dt > vt:
        at = vt / dt
    return an * nx - at * tx / vt, an * ny - at * ty / vt


@inline
def _primitive(k, px, py, segs, arcs, half_delta):
    """Wall primitive k (segments first, then arcs) as seen from (px, py): ``(hit, gap, nx, ny)``,
    the gap to the wall (m) and its normal into the water. ``hit`` where the point projects onto
    the primitive (half-open feet, so that a smooth coast hands each point to one primitive) and
    lies less than Delta/2 behind it: farther behind a wall is the far side of an island."""
    ns = segs.shape[0]
    if k < ns:
        x0 = segs[k, 0]
        y0 = segs[k, 1]
        dx = segs[k, 2] - x0
        dy = segs[k, 3] - y0
        t = ((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy)
        if t < 0.0 or t >= 1.0 and not (k == ns - 1 and t <= 1.0):
            return False, 0.0, 0.0, 0.0
        nx = segs[k, 4]
        ny = segs[k, 5]
        gap = (px - x0) * nx + (py - y0) * ny
        return gap > -half_delta, gap, nx, ny
    a = k - ns
    rx = px - arcs[a, 0]
    ry = py - arcs[a, 1]
    r = math.sqrt(rx * rx + ry * ry)
    if r == 0.0 or not _angle_in_range(math.atan2(ry, rx), arcs[a, 3], arcs[a, 4]):
        return False, 0.0, 0.0, 0.0
    s = arcs[a, 5]
    gap = s * (r - arcs[a, 2])
    return gap > -half_delta, gap, s * rx / r, s * ry / r


@inline
def implicit_wall_terms(px, py, u, v, u_prev, v_prev, segs, arcs, half_delta, beta_over_m, mu, dt, v_floor, newton):
    """Wall acceleration at the end of an implicit step as ``c + B w`` (see the module docstring).

    ``(u, v)`` is the lagged velocity w_k; a contact acts while ``Delta/2 - d - dt w_k.n > 0``.
    Friction below the tangential speed ``v_floor`` (m s^-1) is ``-mu |F_n| w_t / v_floor`` (a
    stiff dashpot: rest to within v_floor), above it Eq. 26. As ``c + B w``: with ``newton`` its
    tangent at w_k, else the lagged coefficient ``mu |F_n| / max(|w_t,k|, v_floor)`` times
    ``w_t`` (Picard).

    Newton's tangent along the wall is zero while the contact slides and ``-mu |F_n| / v_floor``
    at rest; following the zero tangent across rest overshoots by the whole friction impulse.
    So a contact that is sliding but was at rest, or moving the other way, at the previous
    iterate ``(u_prev, v_prev)`` is predicted to stick: its model is the rest law itself (the
    active-set prediction of semi-smooth Newton methods for contact), and the next iterate lands
    at rest if friction can hold it or slides on if it cannot. That model differs from the
    acceleration at w_k by ``(fx, fy)``, returned too: ``c + B w_k + f`` is always the wall
    acceleration at w_k. Returns ``(cx, cy, b11, b12, b21, b22, fx, fy)``, m s^-2 and s^-1.
    """
    cx = 0.0
    cy = 0.0
    b11 = 0.0
    b12 = 0.0
    b21 = 0.0
    b22 = 0.0
    fx = 0.0
    fy = 0.0
    for k in range(segs.shape[0] + arcs.shape[0]):
        hit, gap, nx, ny = _primitive(k, px, py, segs, arcs, half_delta)
        if not hit:
            continue
        vn = u * nx + v * ny
        an = beta_over_m * (half_delta - gap - dt * vn)  # |F_n| / m at the end of the step
        if an <= 0.0:
            continue
        # spring: beta/m (Delta/2 - d) n - dt beta/m (w.n) n
        cx += beta_over_m * (half_delta - gap) * nx
        cy += beta_over_m * (half_delta - gap) * ny
        kn = dt * beta_over_m
        b11 -= kn * nx * nx
        b12 -= kn * nx * ny
        b21 -= kn * ny * nx
        b22 -= kn * ny * ny
        if mu > 0.0:
            tx = u - vn * nx
            ty = v - vn * ny
            vt = math.sqrt(tx * tx + ty * ty)
            kt = mu * an / max(vt, v_floor)  # F_t / m = -kt w_t
            if newton:
                pxx = 1.0 - nx * nx  # I - n n^T, the projection on the wall's tangent
                pxy = -nx * ny
                pyy = 1.0 - ny * ny
                st_prev = -ny * u_prev + nx * v_prev  # tangential speeds along t = (-ny, nx)
                st = -ny * u + nx * v
                if vt > v_floor and (abs(st_prev) <= v_floor or st * st_prev < 0.0):
                    # Predicted to stick: the model is the rest law -mu an / v_floor w_t, and the
                    # difference from Eq. 26 at w_k goes to (fx, fy).
                    kz = mu * an / v_floor
                    b11 -= kz * pxx
                    b12 -= kz * pxy
                    b21 -= kz * pxy
                    b22 -= kz * pyy
                    fx += -kt * tx + kz * tx
                    fy += -kt * ty + kz * ty
                    continue
                # The tangent of -mu an(w) w_t / max(|w_t|, v_floor), an(w) = beta/m (Delta/2 - d - dt w.n):
                # along t, zero while sliding and -mu an / v_floor at rest; through the spring,
                # mu dt beta/m (w_t / max(|w_t|, v_floor)) n^T. As c + B w, exact at w_k.
                q = mu * kn / max(vt, v_floor)
                rest = mu * an / v_floor if vt <= v_floor else 0.0
                m11 = q * tx * nx - rest * pxx
                m12 = q * tx * ny - rest * pxy
                m21 = q * ty * nx - rest * pxy
                m22 = q * ty * ny - rest * pyy
                b11 += m11
                b12 += m12
                b21 += m21
                b22 += m22
                cx += -kt * tx - (m11 * u + m12 * v)
                cy += -kt * ty - (m21 * u + m22 * v)
                continue
            b11 -= kt * (1.0 - nx * nx)
            b12 += kt * nx * ny
            b21 += kt * ny * nx
            b22 -= kt * (1.0 - ny * ny)
    return cx, cy, b11, b12, b21, b22, fx, fy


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
