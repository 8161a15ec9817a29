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


@strict_inline
def _row_span(cy, dy_row, ncy, ncx, lo, hi, periodic, cell_start):
    """The particles of row ``cy + dy_row`` of a particle's stencil, cells ``lo..hi``:
    ``(start, end, wraps)``, an empty span where an open grid has no such row."""
    ry, wraps = _stencil_row(cy + dy_row, ncy, periodic)
    if ry < 0:
        return 0, 0, 0
    row = ry * ncx
    return cell_start[row + lo], cell_start[row + hi + 1], wraps


@strict_inline
def _within(xi, yi, xj, yj, reach2):
    """Whether ``(xj, yj)`` is within the reach of ``(xi, yi)``."""
    dx = xi - xj
    dy = yi - yj
    return dx * dx + dy * dy < reach2


@strict_inline
def _stencil(i, pcell, ncx, m_x):
    """Particle ``i``'s sort-time cell row ``cy`` and its stencil's columns ``lo..hi``."""
    cx = pcell[i] % ncx
    return pcell[i] // ncx, max(cx - m_x, 0), min(cx + m_x, ncx - 1)


@parallel_strict
def _count_candidates(x, y, pcell, cell_start, ncx, ncy, m_x, m_y, reach2, periodic, period, counts):
    for i in prange(x.shape[0]):
        cy, lo, hi = _stencil(i, pcell, ncx, m_x)
        c = 0
        for dy_row in range(-m_y, m_y + 1):
            start, end, wraps = _row_span(cy, dy_row, ncy, ncx, lo, hi, periodic, cell_start)
            shift = wraps * period
            for j in range(start, end):
                if _within(x[i], y[i], x[j], y[j] + shift, reach2):
                    c += 1
        counts[i] = (c + LIST_PAD - 1) // LIST_PAD * LIST_PAD


@parallel_strict
def _fill_lists(x, y, pcell, cell_start, ncx, ncy, m_x, m_y, reach2, periodic, period, nl_start, nl, nl_img):
    for i in prange(x.shape[0]):
        cy, lo, hi = _stencil(i, pcell, ncx, m_x)
        k = np.int64(nl_start[i])
        for dy_row in range(-m_y, m_y + 1):
            start, end, wraps = _row_span(cy, dy_row, ncy, ncx, lo, hi, periodic, cell_start)
            shift = wraps * period
            for j in range(start, end):
                if _within(x[i], y[i], x[j], y[j] + shift, reach2):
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


# -- sorting -----------------------------------------------------------------------------------

@serial
def resort(x, y, u, v, ax, ay, rho, drho, order, x_ref, y_ref, pcell, cell_start_buf, keys, perm,
           scratch_f, scratch_i, grid_f, grid_i, prm):
    """Re-sort particles by cell (``prm``: the loop's ``sph.stepping.Params``).

    Returns ``(ok, cell_start)``: the CSR cell starts, a new larger buffer when the grid has
    grown, and ``ok = False`` when the grid would be unreasonably large (particles flung far).
    """
    if prm.periodic:
        wrap_y(y, prm.y0, prm.period)
    x_o, y_o, cell_x, cell_y, ncx, ncy, m_x, m_y = plan_grid(x, y, prm.reach, prm.periodic, prm.y0, prm.period)
    ncell = ncx * ncy
    if ncell > MAX_CELLS:
        return False, cell_start_buf
    grid_f[0] = x_o
    grid_f[1] = y_o
    grid_f[2] = cell_x
    grid_f[3] = cell_y
    grid_i[0] = ncx
    grid_i[1] = ncy
    grid_i[2] = m_y
    grid_i[3] = ncell
    grid_i[4] = m_x
    cell_keys(x, y, x_o, y_o, cell_x, cell_y, ncx, ncy, keys)
    if cell_start_buf.shape[0] < ncell + 1:
        cell_start_buf = np.empty(ncell + 1 + ncell // 4, dtype=np.int64)
    counting_sort(keys, ncell, perm, cell_start_buf[: ncell + 1])
    for a in (x, y, u, v, ax, ay, rho, drho):
        permute(a, perm, scratch_f)
    for i in range(perm.shape[0]):
        scratch_i[i] = order[perm[i]]
    for i in range(perm.shape[0]):
        order[i] = scratch_i[i]
        pcell[i] = keys[perm[i]]
        x_ref[i] = x[i]
        y_ref[i] = y[i]
    return True, cell_start_buf


@serial
def resort_and_relist(x, y, u, v, ax, ay, rho, drho, order, x_ref, y_ref, pcell, cell_start, keys, perm,
                      scratch_f, scratch_i, grid_f, grid_i, nl_start, nl, nl_img, nl_g, prm):
    """``resort``, then ``build_lists`` at the new sort: ``(ok, cell_start, nl, nl_img, nl_g)``,
    the lists untouched when ``ok`` is False. A loop permutes its other per-particle arrays
    with ``perm`` itself."""
    ok, cell_start = resort(x, y, u, v, ax, ay, rho, drho, order, x_ref, y_ref, pcell, cell_start, keys, perm,
                            scratch_f, scratch_i, grid_f, grid_i, prm)
    if ok:
        nl, nl_img, nl_g = build_lists(x_ref, y_ref, pcell, cell_start, grid_i, prm.reach, prm.periodic,
                                       prm.period, nl_start, nl, nl_img, nl_g)
    return ok, cell_start, nl, nl_img, nl_g
