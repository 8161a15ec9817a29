"""Numba kernels for building a random disk packing: overlap relaxation and confinement.

Used by :mod:`dem.floes` to fill an ice region with non-overlapping disks. Random sequential
placement jams near an area fraction of 0.55, far below the 0.795 of the corner coast, so the
generator places all disks at once with shrunken radii ``s r`` and lets them grow (s -> 1)
while these kernels push overlapping pairs apart (Gauss-Seidel projection) and keep the disks
inside the region. The candidate pairs of each sweep come from :mod:`dem.neighbours`.
"""

from __future__ import annotations

import math

from numba import njit

from .jit import JIT
from .neighbours import candidate_pairs, separation


@njit(**JIT)
def separate(x, y, r, scale, margin, omega, period, y0, sweeps, px, py, open_edge, segments, arcs, vertices, tol):
    """Push overlapping disks apart in place and keep them in the region and off the coast.

    Each sweep moves every overlapping pair apart along the line of centres (Gauss-Seidel,
    over-relaxed by ``omega``, which converges much faster than plain projection in dense
    packings; docs/dem.md), then moves disks back inside the polygon (:func:`confine`) and at
    least their radius away from the coast (:func:`coast_distance`). Doing all three in one
    sweep keeps the constraints from undoing each other between calls.

    Parameters
    ----------
    x, y : ndarray
        Centres, m (modified).
    r : ndarray
        Full radii, m; the disks have radius ``scale * r``.
    scale : float
        Radius scale s in (0, 1].
    margin : float
        Pairs are pushed to ``(1 + margin)`` times contact distance, so a final pass leaves
        a gap against round-off.
    omega : float
        Over-relaxation factor of the pair push, in (0, 2).
    period : float
        Period in y (0: none); positions are wrapped into [y0, y0 + period).
    sweeps : int
        Largest number of sweeps; stops early when no pair overlaps.
    px, py, open_edge
        The region polygon, as in :func:`confine`.
    segments, arcs, vertices : ndarray
        The coast primitives of :class:`scenes.CoastGeometry` (empty arrays: no coast).
    tol : float
        Relative distance within which a disk counts as in place (see :func:`confine`).

    Returns
    -------
    float
        Largest pair overlap over the smaller (scaled) radius in the last sweep, or the
        largest relative intrusion into a wall if that is larger; 0 when all is in place.
    """
    n = x.shape[0]
    periodic = period > 0.0
    worst = 0.0
    for _ in range(sweeps):
        cell = 2.0 * scale * r.max() * (1.0 + margin) * (1.0 + 1e-12)
        pi, pj = candidate_pairs(x, y, cell, period, y0)
        worst = 0.0
        for q in range(pi.shape[0]):
            i = pi[q]
            j = pj[q]
            dx, dy = separation(x[i], y[i], x[j], y[j], period)
            contact = scale * (r[i] + r[j])
            target = contact * (1.0 + margin)
            d2 = dx * dx + dy * dy
            if d2 >= target * target:
                continue
            d = math.sqrt(d2)
            worst = max(worst, (contact - d) / (scale * min(r[i], r[j])))
            if d == 0.0:
                # Coincident centres: any fixed direction separates them.
                dx, dy, d = 1.0, 0.0, 1.0
            push = omega * (target - d)
            # The larger disk moves less, as if pushed by an overlap energy
            # shared in proportion to the other's area.
            wi = r[j] * r[j] / (r[i] * r[i] + r[j] * r[j])
            wj = 1.0 - wi
            x[i] -= push * wi * dx / d
            y[i] -= push * wi * dy / d
            x[j] += push * wj * dx / d
            y[j] += push * wj * dy / d
        if periodic:
            for i in range(n):
                y[i] -= period * math.floor((y[i] - y0) / period)
        for i in range(n):
            rr = scale * r[i]
            worst = max(worst, _confine_one(x, y, i, rr, px, py, open_edge, period, y0, tol))
            if segments.shape[0] + arcs.shape[0] > 0:
                worst = max(worst, _coast_one(x, y, i, rr, segments, arcs, vertices, tol))
        if worst <= 0.0:
            break
    return worst


@njit(**JIT)
def max_overlap(x, y, r, period, y0):
    """Largest overlap of any pair over the pair's smaller radius (0 when none touch).

    Returns
    -------
    (float, int)
        The ratio, and the number of overlapping pairs.
    """
    n = x.shape[0]
    if n < 2:
        return 0.0, 0
    pi, pj = candidate_pairs(x, y, 2.0 * r.max() * (1.0 + 1e-12), period, y0)
    worst = 0.0
    count = 0
    for q in range(pi.shape[0]):
        i = pi[q]
        j = pj[q]
        dx, dy = separation(x[i], y[i], x[j], y[j], period)
        ov = r[i] + r[j] - math.sqrt(dx * dx + dy * dy)
        if ov > 0.0:
            count += 1
            worst = max(worst, ov / min(r[i], r[j]))
    return worst, count


@njit(**JIT)
def confine(x, y, rr, px, py, open_edge, period, y0, tol):
    """Move disk centres so each disk of radius ``rr`` lies inside the polygon (px, py).

    A centre outside the polygon, or closer than its radius to a closed edge, is moved to
    ``rr`` from the nearest point of the closed edges, on the inside. Edges flagged open (the
    ends of a periodic strip) do not confine. A disk within ``tol`` (relative) of its place is
    left alone, so a confined disk is not moved again by round-off.

    Returns
    -------
    int
        Number of disks moved.
    """
    moved = 0
    for i in range(x.shape[0]):
        if _confine_one(x, y, i, rr[i], px, py, open_edge, period, y0, tol) > 0.0:
            moved += 1
    return moved


@njit(**JIT)
def _confine_one(x, y, i, rr, px, py, open_edge, period, y0, tol):
    """Confine disk i (see :func:`confine`); returns its relative intrusion (0 if in place)."""
    m = px.shape[0]
    area2 = 0.0
    for k in range(m):
        k1 = (k + 1) % m
        area2 += px[k] * py[k1] - px[k1] * py[k]
    orient = 1.0 if area2 > 0.0 else -1.0  # +1: counter-clockwise, inside on the left
    xi = x[i]
    yi = y[i]
    yt = yi
    if period > 0.0:
        # A centre exactly on a periodic end must not confuse the even-odd test.
        yt = min(max(yi, y0 + 1e-9 * period), y0 + period * (1.0 - 1e-9))
    inside = False
    best = math.inf
    qx = 0.0
    qy = 0.0
    enx = 0.0
    eny = 0.0
    for k in range(m):
        k1 = (k + 1) % m
        ax, ay, bx, by = px[k], py[k], px[k1], py[k1]
        if (ay > yt) != (by > yt):
            xc = (bx - ax) * (yt - ay) / (by - ay) + ax
            if xi < xc:
                inside = not inside
        if open_edge[k]:
            continue
        ex, ey = bx - ax, by - ay
        L2 = ex * ex + ey * ey
        t = ((xi - ax) * ex + (yi - ay) * ey) / L2
        t = min(1.0, max(0.0, t))
        fx, fy = ax + t * ex, ay + t * ey
        d = math.hypot(xi - fx, yi - fy)
        if d < best:
            best = d
            qx, qy = fx, fy
            L = math.sqrt(L2)
            enx, eny = -orient * ey / L, orient * ex / L  # inward normal of the edge
    if inside and best >= rr * (1.0 - tol):
        return 0.0
    if best > 0.0:
        dirx, diry = (xi - qx) / best, (yi - qy) / best
        if not inside:
            dirx, diry = -dirx, -diry
    else:
        dirx, diry = enx, eny
    x[i] = qx + dirx * rr
    y[i] = qy + diry * rr
    return (rr - best) / rr if inside else (rr + best) / rr


@njit(**JIT)
def coast_distance(px_, py_, segments, arcs, vertices):
    """Signed distance of a point from the coast (positive in the water), the nearest coast
    point and the unit normal into the water there; a port of
    :meth:`scenes.CoastGeometry.signed_distance` for use inside the packing sweeps.

    Returns
    -------
    (d, qx, qy, nx, ny) : floats
    """
    best = math.inf
    sign = 1.0
    qx = qy = nx = ny = 0.0
    for k in range(segments.shape[0]):
        x0, y0, x1, y1, sx, sy = segments[k]
        dx, dy = x1 - x0, y1 - y0
        t = ((px_ - x0) * dx + (py_ - y0) * dy) / (dx * dx + dy * dy)
        t = min(1.0, max(0.0, t))
        fx, fy = x0 + t * dx, y0 + t * dy
        ex, ey = px_ - fx, py_ - fy
        d = math.hypot(ex, ey)
        if d < best:
            best = d
            sign = 1.0 if ex * sx + ey * sy >= 0.0 else -1.0
            qx, qy, nx, ny = fx, fy, sx, sy
    for k in range(arcs.shape[0]):
        cx, cy, R, th0, span, s_arc = arcs[k]
        ex, ey = px_ - cx, py_ - cy
        rho = math.hypot(ex, ey)
        theta = math.atan2(ey, ex)
        if (theta - th0) % (2.0 * math.pi) >= span or rho == 0.0:
            continue
        d = abs(rho - R)
        if d < best:
            best = d
            sign = 1.0 if s_arc * (rho - R) >= 0.0 else -1.0
            qx, qy = cx + R * ex / rho, cy + R * ey / rho
            nx, ny = s_arc * ex / rho, s_arc * ey / rho
    for k in range(vertices.shape[0]):
        vx, vy, sx, sy = vertices[k]
        ex, ey = px_ - vx, py_ - vy
        d = math.hypot(ex, ey)
        if d <= best * (1.0 + 1e-12) + 1e-9:
            best = d
            sign = 1.0 if ex * sx + ey * sy >= 0.0 else -1.0
            qx, qy, nx, ny = vx, vy, sx, sy
    return sign * best, qx, qy, nx, ny


@njit(**JIT)
def _coast_one(x, y, i, rr, segments, arcs, vertices, tol):
    """Move disk i to at least ``rr`` from the coast; returns its relative intrusion."""
    d, qx, qy, nx, ny = coast_distance(x[i], y[i], segments, arcs, vertices)
    if d >= rr * (1.0 - tol):
        return 0.0
    ex, ey = x[i] - qx, y[i] - qy
    e = math.hypot(ex, ey)
    if e > 0.0:
        # Along the line to the nearest point (exact at segment ends and arcs), into the water.
        sgn = 1.0 if d >= 0.0 else -1.0
        nx, ny = sgn * ex / e, sgn * ey / e
    x[i] = qx + nx * rr
    y[i] = qy + ny * rr
    return (rr - d) / rr
