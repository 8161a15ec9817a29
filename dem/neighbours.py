"""Neighbour search of the discrete methods (numba): cell lists, stencils, Verlet lists.

Cell lists (:func:`cell_list`) sort points into cells by counting sort, each cell's points in
index order; in a periodic strip the cells span a whole number of rows per period and y
offsets take the nearest periodic image (:func:`separation`).

Verlet lists of the DEM (:func:`neighbour_lists`). Each floe lists the floes j > i and the
coast particles within contact distance plus a skin, found through cell lists; the lists are
rebuilt only once a floe has moved 0.45 skin from where they were built (:func:`lists_stale`),
so no pair outside them can overlap. Rows are sorted by partner, so a step meets its contacts,
opens their slots and sums their forces in one order whenever the lists were built: results do
not depend on the skin or on when lists were rebuilt, and a restored run rebuilds them without
changing a bit.

Candidate pairs of the floe packing (:func:`candidate_pairs`): every pair of points in the same
or neighbouring cells once, in the order of a sweep over the points and a half stencil (the
Gauss-Seidel sweeps of :mod:`dem.packing` move the disks in that order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .jit import JIT

#: no limit on the cells of :func:`cell_list` (the packing's cell size is its pair order)
NO_CELL_LIMIT = np.iinfo(np.int64).max


@njit(inline="always", **JIT)
def nearest_image_dy(dy, period):
    """``dy`` (m) reduced to its nearest periodic image in y when ``period > 0``."""
    if period > 0.0:
        dy -= period * math.floor(dy / period + 0.5)
    return dy


@njit(inline="always", **JIT)
def separation(xi, yi, xj, yj, period):
    """The offset ``(dx, dy)`` from point i to point j, m; nearest image in y when ``period > 0``.
    Scalars only: a call passing arrays costs reference counting."""
    return xj - xi, nearest_image_dy(yj - yi, period)


@njit(inline="always", **JIT)
def within_reach(xi, yi, ri, xj, yj, rj, skin, period):
    """Whether disks i and j are closer than contact distance plus ``skin`` (all m)."""
    dx, dy = separation(xi, yi, xj, yj, period)
    reach = ri + rj + skin
    return dx * dx + dy * dy < reach * reach


@njit(inline="always", **JIT)
def home_cell(xi, yi, x_lo, y_lo, cell, cell_y, nx, ny):
    """Cell ``(gx, gy)`` of a point of :func:`cell_list`'s grid (points outside go to the edge)."""
    return (min(nx - 1, max(0, int((xi - x_lo) / cell))), min(ny - 1, max(0, int((yi - y_lo) / cell_y))))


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
        gx, gy = home_cell(x[i], y[i], x_lo, y_lo, cell, cell_y, nx, ny)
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
def stencil_cells(gxi, gyi, nx, ny, periodic, cells):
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
def half_stencil(ny, periodic):
    """Cell offsets (ox, oy) that visit each neighbouring pair of cells once.

    The own cell (0, 0) pairs i with j > i; in a periodic strip with fewer than three rows
    the offsets that would repeat a row are left out.
    """
    if periodic and ny == 1:
        return np.array([[0, 0], [1, 0]])
    if periodic and ny == 2:
        return np.array([[0, 0], [0, 1], [1, 0], [1, 1]])
    return np.array([[0, 0], [0, 1], [1, -1], [1, 0], [1, 1]])


@njit(**JIT)
def candidate_pairs(x, y, cell, period, y0):
    """The pairs (i, j) of points in the same or neighbouring cells of width ``cell``, each once,
    in the order of a sweep over i and the half stencil.

    Returns ``(pi, pj)``; a pair of the own cell has j > i.
    """
    n = x.shape[0]
    periodic = period > 0.0
    x_lo, y_lo, cell, cell_y, nx, ny, start, items = cell_list(x, y, cell, period, y0, NO_CELL_LIMIT)
    gxs = np.empty(n, np.int64)
    gys = np.empty(n, np.int64)
    for i in range(n):
        gxs[i], gys[i] = home_cell(x[i], y[i], x_lo, y_lo, cell, cell_y, nx, ny)
    stencil = half_stencil(ny, periodic)
    pi = np.empty(0, np.int64)
    pj = np.empty(0, np.int64)
    # Pass 0 counts, pass 1 fills.
    for fill in range(2):
        m = 0
        for i in range(n):
            for o in range(stencil.shape[0]):
                gx = gxs[i] + stencil[o, 0]
                gy = gys[i] + stencil[o, 1]
                if gx >= nx:
                    continue
                if periodic:
                    gy = gy % ny
                elif gy < 0 or gy >= ny:
                    continue
                c = gx * ny + gy
                for k in range(start[c], start[c + 1]):
                    j = items[k]
                    if o == 0 and j <= i:
                        continue
                    if fill == 1:
                        pi[m] = i
                        pj[m] = j
                    m += 1
        if fill == 0:
            pi = np.empty(m, np.int64)
            pj = np.empty(m, np.int64)
    return pi, pj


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
    the order in which :func:`dem.contacts.compute_forces` meets contacts (and sums forces) does
    not depend on where the lists were built. The coast cell list ``cgrid`` must have cells at
    least ``r_max + r_coast_max + skin`` wide.

    Returns
    -------
    (index, work)
        ``index = (nb_start, nb_i, nb_j, cb_start, cb_i, cb_k, c_i, c_s, c_e, p_idx)``: the floe
        partners of i are ``nb_j[nb_start[i]:nb_start[i + 1]]`` and its coast particles
        ``cb_k[cb_start[i]:cb_start[i + 1]]``; ``nb_i``, ``cb_i`` the owner of each entry. The
        rest, and ``work`` (float arrays), are per-entry work arrays of
        :func:`dem.contacts.compute_forces`, allocated here so that a step allocates nothing.
    """
    n = x.shape[0]
    periodic = period > 0.0
    cx, cy, cr = coast
    c_xlo, c_ylo, c_cell, c_celly, c_nx, c_ny, c_start, c_items = cgrid
    x_lo, y_lo, cell, cell_y, nx, ny, start, items = cell_list(
        x, y, (2.0 * r.max() + skin) * (1.0 + 1e-12), period, y0, 4 * n + 64
    )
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
            gxi, gyi = home_cell(x[i], y[i], x_lo, y_lo, cell, cell_y, nx, ny)
            for q in range(stencil_cells(gxi, gyi, nx, ny, periodic, cells)):
                c = cells[q]
                for kk in range(start[c], start[c + 1]):
                    j = items[kk]
                    if j > i and within_reach(x[i], y[i], r[i], x[j], y[j], r[j], skin, period):
                        if fill == 1:
                            nb_i[fn] = i
                            nb_j[fn] = j
                        fn += 1
            if c_nx > 0:
                # The coast grid need not cover the floes: no clamping to its edge.
                gxi = int(math.floor((x[i] - c_xlo) / c_cell))
                yy = y[i] - c_ylo
                if periodic:
                    yy -= period * math.floor(yy / period)
                gyi = int(math.floor(yy / c_celly))
                for q in range(stencil_cells(gxi, gyi, c_nx, c_ny, periodic, cells)):
                    c = cells[q]
                    for kk in range(c_start[c], c_start[c + 1]):
                        k = c_items[kk]
                        if within_reach(x[i], y[i], r[i], cx[k], cy[k], cr[k], skin, period):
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
    index = (
        nb_start,
        nb_i,
        nb_j,
        cb_start,
        cb_i,
        cb_k,
        np.empty(size, np.int64),
        np.empty(size, np.int64),
        np.empty(size, np.int64),
        np.empty(size, np.int64),
    )
    work = (
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.empty(size),
    )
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
        dx, dy = separation(xr[i], yr[i], x[i], y[i], period)
        if dx * dx + dy * dy > lim2:
            return True
    return False
