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
"""

from __future__ import annotations

import math

import numpy as np

from .jit import serial

MAX_CELLS = 50_000_000


CELLS_PER_REACH = 2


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


def neighbour_counts(x, y, rc, period=None):
    """Brute-force count of neighbours within rc (numpy; for tests)."""
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    if period:
        dy = dy - period * np.round(dy / period)
    return (dx * dx + dy * dy < rc * rc).sum(axis=1) - 1
