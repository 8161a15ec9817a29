"""The SPH step as a user would first write it: numpy arrays, a k-d tree, ``np.bincount``.

The same equations as ``sph.kernels`` (Eqs. 19, 24, 9, 8, 7, 22-23 corrected, 25-26), written
pair-wise over the list of pairs within the cut-off that ``scipy.spatial.cKDTree`` returns,
each pair used for both particles. It is the baseline of the benchmarks and the plain
formula the compiled passes are tested against: both must give the same accelerations to
round-off. Periodic y needs a period of at least twice the cut-off (one image).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree


def _pairs(x, y, rc, period):
    if period:
        x0 = x.min()
        span = x.max() - x0
        pts = np.column_stack([x - x0, np.mod(y, period)])
        tree = cKDTree(pts, boxsize=[4 * span + 4 * rc, period])
    else:
        tree = cKDTree(np.column_stack([x, y]))
    pairs = tree.query_pairs(rc, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dx = x[i] - x[j]
    dy = y[i] - y[j]
    if period:
        dy = dy - period * np.round(dy / period)
    return i, j, dx, dy


def _scatter(n, i, j, vi, vj):
    """Sum pair values into particles: ``vi`` to i, ``vj`` to j."""
    return np.bincount(i, weights=vi, minlength=n) + np.bincount(j, weights=vj, minlength=n)


def evaluate(x, y, u, v, rho, prm, segs, arcs, dt):
    """Density rate, pressure, viscosity and acceleration at one state (numpy).

    ``prm`` is the ``sph.stepping.Params`` of a simulation. Returns a dict of arrays
    ``drho, p, eta, ax, ay``.
    """
    n = len(x)
    h = prm.h
    rc = math.sqrt(prm.cut2) * h
    i, j, dx, dy = _pairs(x, y, rc, prm.period if prm.periodic else None)
    w = np.exp(-(dx * dx + dy * dy) / (h * h)) / (math.pi * h * h)
    g = -2.0 * w / (h * h)  # grad_i W_ij = g (r_i - r_j)
    m = prm.mass
    # Eq. 24 and Eq. 19.
    # For j both the velocity difference and the kernel gradient change sign.
    du = u[j] - u[i]
    dv = v[j] - v[i]
    vi, vj = m / rho[i], m / rho[j]
    dudx = _scatter(n, i, j, vj * du * g * dx, vi * du * g * dx)
    dudy = _scatter(n, i, j, vj * du * g * dy, vi * du * g * dy)
    dvdx = _scatter(n, i, j, vj * dv * g * dx, vi * dv * g * dx)
    dvdy = _scatter(n, i, j, vj * dv * g * dy, vi * dv * g * dy)
    exy = 0.5 * (dvdx + dudy)
    drho = -rho * (dudx + dvdy)
    # Eq. 9, Eq. 8, Eq. 7.
    p = np.where(rho > prm.rho_0, prm.gamma * (rho - prm.rho_0) / (prm.rho_max - rho), 0.0)
    shear = np.sqrt((dudx - dvdy) ** 2 + 4 * exy**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(p * prm.sin_phi < prm.eta_max * shear, p * prm.sin_phi / shear, prm.eta_max)
    sxx = (p - eta * (dudx - dvdy)) / rho**2
    syy = (p + eta * (dudx - dvdy)) / rho**2
    txy = (-2 * eta * exy) / rho**2
    # Eqs. 22-23, symmetric stress divergence.
    gx, gy = g * dx, g * dy
    a_s = sxx[i] + sxx[j]
    a_t = txy[i] + txy[j]
    a_y = syy[i] + syy[j]
    ax = -m * _scatter(n, i, j, a_s * gx + a_t * gy, -(a_s * gx + a_t * gy))
    ay = -m * _scatter(n, i, j, a_t * gx + a_y * gy, -(a_t * gx + a_y * gy))
    if prm.has_coriolis:
        ax += prm.f * v
        ay -= prm.f * u
    if prm.has_wind:
        ax += prm.tau_ax_h / rho
        ay += prm.tau_ay_h / rho
    if prm.has_drag:
        k = prm.cw_h / rho
        ax += k * (v * prm.sin_b - u * prm.cos_b)
        ay -= k * (v * prm.cos_b + u * prm.sin_b)
    if prm.has_walls:
        wx, wy = _walls(x, y, u, v, prm, segs, arcs, dt)
        ax += wx
        ay += wy
    return {"drho": drho, "p": p, "eta": eta, "ax": ax, "ay": ay}


def _walls(x, y, u, v, prm, segs, arcs, dt):
    ax = np.zeros_like(x)
    ay = np.zeros_like(x)
    contacts = []
    for k, (x0, y0, x1, y1, nx, ny) in enumerate(segs):
        dx, dy = x1 - x0, y1 - y0
        t = ((x - x0) * dx + (y - y0) * dy) / (dx * dx + dy * dy)
        last = k == len(segs) - 1
        on = (t >= 0) & ((t < 1) | (last & (t <= 1)))
        gap = (x - x0) * nx + (y - y0) * ny
        contacts.append((on & (gap < prm.half_delta), gap, np.full_like(x, nx), np.full_like(x, ny)))
    for cx, cy, R, th0, span, s in arcs:
        rx, ry = x - cx, y - cy
        r = np.hypot(rx, ry)
        on = (np.mod(np.arctan2(ry, rx) - th0, 2 * math.pi) < span) & (r > 0)
        gap = s * (r - R)
        with np.errstate(divide="ignore", invalid="ignore"):
            contacts.append((on & (gap < prm.half_delta), gap, s * rx / r, s * ry / r))
    for on, gap, nx, ny in contacts:
        an = np.where(on, prm.beta_over_m * (prm.half_delta - gap), 0.0)
        vn = u * nx + v * ny
        tx, ty = u - vn * nx, v - vn * ny
        vt = np.hypot(tx, ty)
        at = prm.mu * an
        if prm.capped:
            at = np.where(at * dt > vt, vt / dt, at)
        with np.errstate(divide="ignore", invalid="ignore"):
            fx = np.where(on, an * nx - np.where(vt > 0, at * tx / vt, 0.0), 0.0)
            fy = np.where(on, an * ny - np.where(vt > 0, at * ty / vt, 0.0), 0.0)
        ax += fx
        ay += fy
    return ax, ay
