"""Cell lists with cell-sorted particle storage, periodic in y when the scene is.

Particles are kept sorted by cell (row-major, x fastest), so the three x-adjacent cells of a
row are one contiguous range of indices and a pair loop streams through memory, which lets
LLVM vectorise it. Cells are at least ``rc + skin`` wide; particles are re-sorted when one has
moved more than ``skin / 2`` since the last sort. Cells are half the reach ``rc + skin`` wide,
so between sorts every neighbour within ``rc`` is still in the (2 m_x + 1) x (2 m_y + 1) cells
around a particle's sort-time cell (m = 2): a search area of 6.25 reach^2 against 9 reach^2
for cells a whole reach wide, 30 % fewer candidates.

Periodic y: the ``n_rows`` rows span exactly one period; a row index outside ``[0, n_rows)``
wraps with an image shift of a whole period. When the period is shorter than about three
cut-offs the same row is visited with different shifts, i.e. different periodic images, so
narrow strips (a few particle rows) are handled exactly. Positions are wrapped into the
period only when sorting, so a particle never jumps by a period between sorts.

The grid of an open domain is refitted to the particles' bounding box at every sort.

Neighbour lists (Verlet lists). At each sort the cells are scanned once per particle and the
candidates within the reach ``rc + skin`` are written to a flat list, one contiguous run per
particle (CSR: ``nl_start``), with the periodic image of each entry in ``nl_img``. The pair
passes then loop over that run: one long loop per particle (about 34 entries at the default
cut-off against five rows of about 12 candidates through the cells), 1.1 candidates per real
neighbour against 2.2 through the cells, at the price of gathered loads. Each run is padded
with the particle itself up to a multiple of ``LIST_PAD`` so the vectorised loop has no
scalar remainder; the self term adds exactly zero to every sum of the passes. Entries keep the
cell-scan order, so each particle's sums always run in the same order.
"""

from __future__ import annotations

import math

import numpy as np

from numba import prange

from .jit import parallel_strict, serial, strict_inline

MAX_CELLS = 50_000_000


CELLS_PER_REACH = 2

#: list runs are padded to a multiple of this: the stride of the vectorised pair loops (4 doubles
#: per ymm register, interleaved twice by LLVM)
LIST_PAD = 8


@serial
def plan_grid(x, y, reach, periodic, y0, period):
    """Grid geometry for the current positions.

    Returns ``(x_origin, y_origin, cell_x, cell_y, ncx, ncy, m_x, m_y)``; ``m_x`` columns and
    ``m_y`` rows are searched on each side of a particle's cell. ``ncx * ncy`` may exceed :data:`MAX_CELLS` when the
    particles have spread absurdly far; the caller treats that as an instability.
    """
    n = x.shape[0]
    xmin = 1e300
    xmax = -1e300
    ymin = 1e300
    ymax = -1e300
    for i in range(n):
        xmin = min(xmin, x[i])
        xmax = max(xmax, x[i])
        ymin = min(ymin, y[i])
        ymax = max(ymax, y[i])
    cell = reach / CELLS_PER_REACH
    m_x = CELLS_PER_REACH
    ncx = int((xmax - xmin) / cell) + 1
    x_origin = xmin
    if periodic:
        ncy = max(1, int(period / cell))
        cell_y = period / ncy
        y_origin = y0
        m_y = int(math.ceil(reach / cell_y * (1 - 1e-12)))
    else:
        ncy = int((ymax - ymin) / cell) + 1
        cell_y = cell
        y_origin = ymin
        m_y = CELLS_PER_REACH
    return x_origin, y_origin, cell, cell_y, ncx, ncy, m_x, m_y


@serial
def wrap_y(y, y0, period):
    """Wrap positions into [y0, y0 + period)."""
    for i in range(y.shape[0]):
        y[i] = y0 + (y[i] - y0) - period * math.floor((y[i] - y0) / period)
        if y[i] >= y0 + period:  # round-off at the top edge
            y[i] -= period


@serial
def cell_keys(x, y, x_origin, y_origin, cell_x, cell_y, ncx, ncy, keys):
    for i in range(x.shape[0]):
        cx = min(ncx - 1, max(0, int((x[i] - x_origin) / cell_x)))
        cy = min(ncy - 1, max(0, int((y[i] - y_origin) / cell_y)))
        keys[i] = cy * ncx + cx


@serial
def counting_sort(keys, ncell, perm, cell_start):
    """Stable counting sort: ``perm[new] = old``; ``cell_start`` (ncell + 1) is CSR."""
    cell_start[:] = 0
    for i in range(keys.shape[0]):
        cell_start[keys[i] + 1] += 1
    for c in range(ncell):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    for i in range(keys.shape[0]):
        k = keys[i]
        perm[fill[k]] = i
        fill[k] += 1


@serial
def permute(a, perm, scratch):
    """``a <- a[perm]`` in place through ``scratch``."""
    for i in range(perm.shape[0]):
        scratch[i] = a[perm[i]]
    for i in range(perm.shape[0]):
        a[i] = scratch[i]


@strict_inline
def _stencil_row(ry, ncy, periodic):
    """Cell row ``ry`` of the stencil brought into the grid: ``(row, wraps)``, with ``wraps``
    the periodic image it was taken from (``y + wraps * period``); ``row = -1`` when an open
    grid has no such row."""
    if periodic:
        wraps = ry // ncy
        return ry - wraps * ncy, wraps
    if ry < 0 or ry >= ncy:
        return -1, 0
    return ry, 0


@parallel_strict
def _count_candidates(x, y, pcell, cell_start, ncx, ncy, m_x, m_y, reach2, periodic, period, counts):
    n = x.shape[0]
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        cx = pcell[i] % ncx
        cy = pcell[i] // ncx
        lo = max(cx - m_x, 0)
        hi = min(cx + m_x, ncx - 1)
        c = 0
        for dy_row in range(-m_y, m_y + 1):
            ry, wraps = _stencil_row(cy + dy_row, ncy, periodic)
            if ry < 0:
                continue
            shift = wraps * period
            row = ry * ncx
            for j in range(cell_start[row + lo], cell_start[row + hi + 1]):
                dx = xi - x[j]
                dy = yi - (y[j] + shift)
                if dx * dx + dy * dy < reach2:
                    c += 1
        counts[i] = (c + LIST_PAD - 1) // LIST_PAD * LIST_PAD


@parallel_strict
def _fill_lists(x, y, pcell, cell_start, ncx, ncy, m_x, m_y, reach2, periodic, period, nl_start, nl, nl_img):
    n = x.shape[0]
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        cx = pcell[i] % ncx
        cy = pcell[i] // ncx
        lo = max(cx - m_x, 0)
        hi = min(cx + m_x, ncx - 1)
        k = np.int64(nl_start[i])
        for dy_row in range(-m_y, m_y + 1):
            ry, wraps = _stencil_row(cy + dy_row, ncy, periodic)
            if ry < 0:
                continue
            shift = wraps * period
            row = ry * ncx
            for j in range(cell_start[row + lo], cell_start[row + hi + 1]):
                dx = xi - x[j]
                dy = yi - (y[j] + shift)
                if dx * dx + dy * dy < reach2:
                    nl[k] = j
                    nl_img[k] = wraps
                    k += 1
        end = np.int64(nl_start[i + 1])
        while k < end:
            nl[k] = i
            nl_img[k] = 0
            k += 1


@serial
def build_lists(x, y, pcell, cell_start, grid_i, reach, periodic, period, nl_start, nl, nl_img, nl_g):
    """Neighbour lists of the sorted particles at positions ``(x, y)`` (the sort-time ones).

    Entry ``k`` of particle ``i``'s run ``nl_start[i] : nl_start[i + 1]`` is a particle ``nl[k]``
    within ``reach`` of ``i``, seen through the periodic image ``y + nl_img[k] * period``;
    ``nl_g`` (float64, same length) is room for the passes' per-entry kernel gradient factor.
    Returns ``(nl, nl_img, nl_g)``: new, larger buffers when the lists have outgrown the old ones.
    """
    ncx = grid_i[0]
    ncy = grid_i[1]
    m_y = grid_i[2]
    m_x = grid_i[4]
    n = x.shape[0]
    reach2 = reach * reach
    _count_candidates(x, y, pcell, cell_start, ncx, ncy, m_x, m_y, reach2, periodic, period, nl_start[1:])
    nl_start[0] = 0
    for i in range(n):
        nl_start[i + 1] += nl_start[i]
    total = nl_start[n]
    if nl.shape[0] < total:
        nl = np.empty(total + total // 8, dtype=nl.dtype)
        nl_img = np.empty(total + total // 8, dtype=nl_img.dtype)
        nl_g = np.empty(total + total // 8, dtype=nl_g.dtype)
    _fill_lists(x, y, pcell, cell_start, ncx, ncy, m_x, m_y, reach2, periodic, period, nl_start, nl, nl_img)
    return nl, nl_img, nl_g


def neighbour_counts(x, y, rc, period=None):
    """Brute-force count of neighbours within rc (numpy; for tests)."""
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    if period:
        dy = dy - period * np.round(dy / period)
    return (dx * dx + dy * dy < rc * rc).sum(axis=1) - 1
