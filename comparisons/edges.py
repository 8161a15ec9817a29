"""The ice edge: the outline of the ice field at an output time.

The ice coverage field ``c(x) = sum_j A_j W(x - r_j, h)`` (Gaussian of Eq. 14, h = Delta, A_j
the sea area particle j stands for) is about 1 inside the ice and falls through 1/2 at its
edge; the edge is its 1/2 contour. This is the SPH view of where the continuum ends, and it
treats floes the same way (A_j = pi r^2 / concentration), so SPH and DEM edges can be
compared. It is computed on a grid of spacing Delta/4 by depositing particle areas and
smoothing with the Gaussian (sigma = h / sqrt 2), which is the kernel sum to within the
grid's resolution.

A grid run (``params["lattice"]``) has a field of its own: the concentration ``rho / rho_0`` of
its cells, zero on land and in open water. Its edge is the 1/2 contour of that field on the cell
centres (linear between them), with no smoothing: the edge as the grid itself represents it.
``edge_width`` measures how sharp an edge is: the mean distance between its 0.1 and 0.9
contours (coverage for particles and floes, concentration for the grid).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from contourpy import contour_generator
from scipy.ndimage import gaussian_filter
from scipy.spatial import cKDTree

from .results import is_grid

GRID_PER_DELTA = 4


@dataclass(frozen=True)
class Outline:
    """Rings of the 1/2-coverage contour (each (M, 2), m) and what they enclose."""

    rings: list
    area: float
    min_x: float
    max_x: float
    min_y: float
    max_y: float


def smoothed_grids(
    x: np.ndarray,
    y: np.ndarray,
    weights: list[np.ndarray],
    h: float,
    period_y: float | None = None,
    y0: float = 0.0,
    bounds=None,
):
    """Kernel sums ``sum_j w_j W(x - r_j, h)`` of several weight arrays on one grid.

    Returns ``(gx, gy, [grid, ...])``, each grid of shape (ny, nx). ``bounds`` (x0, x1, y0, y1)
    fixes the grid; by default it covers the particles with a margin of 4 h.
    """
    cell = h / GRID_PER_DELTA
    pad = 4 * h
    if bounds is not None:
        xmin, xmax, ymin_b, ymax_b = bounds
    else:
        xmin, xmax = float(np.min(x)) - pad, float(np.max(x)) + pad
        ymin_b, ymax_b = float(np.min(y)) - pad, float(np.max(y)) + pad
    if period_y:
        ny = max(4, int(round(period_y / cell)))
        cell_y = period_y / ny
        ymin = y0
        yy = np.mod(y - y0, period_y)
    else:
        cell_y = cell
        ymin = ymin_b
        ny = int(np.ceil((ymax_b - ymin) / cell_y)) + 1
        yy = y - ymin
    nx = int(np.ceil((xmax - xmin) / cell)) + 1
    # Bilinear deposit onto the four nearest nodes, then the Gaussian (sigma = h / sqrt 2).
    fx = (x - xmin) / cell
    fy = yy / cell_y
    i0 = np.floor(fx).astype(int)
    j0 = np.floor(fy).astype(int)
    ax, ay = fx - i0, fy - j0
    grids = []
    sigma = (h / np.sqrt(2.0)) / np.array([cell_y, cell])
    mode = ("wrap", "constant") if period_y else "constant"
    for w in weights:
        grid = np.zeros((ny, nx))
        for di, wx in ((0, 1 - ax), (1, ax)):
            for dj, wy in ((0, 1 - ay), (1, ay)):
                ii = i0 + di
                jj = j0 + dj
                jj = np.mod(jj, ny) if period_y else jj
                ok = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
                np.add.at(grid, (jj[ok], ii[ok]), (w * wx * wy)[ok])
        grid /= cell * cell_y
        grids.append(gaussian_filter(grid, sigma=sigma, mode=mode, truncate=3.0 * np.sqrt(2.0)))
    gx = xmin + cell * np.arange(nx)
    gy = ymin + cell_y * np.arange(ny)
    return gx, gy, grids


def coverage_grid(
    x: np.ndarray,
    y: np.ndarray,
    area: np.ndarray,
    h: float,
    period_y: float | None = None,
    y0: float = 0.0,
    bounds=None,
):
    """The coverage field on a regular grid: returns (gx, gy, c) with c of shape (ny, nx)."""
    gx, gy, (cov,) = smoothed_grids(x, y, [area], h, period_y, y0, bounds)
    return gx, gy, cov


def coarse_fields(result, k: int, names=("u", "v", "p"), bounds=None):
    """Shepard-averaged fields on the coverage grid, NaN where the coverage is below 1/2.

    The same Gaussian and rule as the probes, so a coarse-grained DEM field and an SPH field
    are directly comparable. Returns ``(gx, gy, coverage, {name: grid})``.
    """
    scene = result.scene
    x, y = result.fields["x"][k], result.fields["y"][k]
    ok = np.isfinite(x) & np.isfinite(y)
    area = result.area[ok]
    present = [n for n in names if n in result.fields]
    weights = [area] + [area * result.fields[n][k][ok] for n in present]
    gx, gy, grids = smoothed_grids(
        x[ok], y[ok], weights, scene.ice.spacing, scene.domain.periodic_y, scene.domain.y0, bounds
    )
    cov = grids[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {n: np.where(cov >= 0.5, g / cov, np.nan) for n, g in zip(present, grids[1:])}
    return gx, gy, cov, out


def grid_concentration(result, k: int = -1):
    """A grid run's concentration ``rho / rho_0`` on its cell centres: ``(gx, gy, c)`` with c of
    shape (ny, nx), zero on land and where no ice is."""
    lat = result.params["lattice"]
    dx, nx, ny = lat["dx"], lat["nx"], lat["ny"]
    x, y = result.fields["x"][k], result.fields["y"][k]
    i = np.rint((x - lat["x0"]) / dx - 0.5).astype(int)
    j = np.rint((y - lat["y0"]) / dx - 0.5).astype(int)
    c = np.zeros((ny, nx))
    c[j, i] = result.fields["rho"][k] / result.params["rho_0"]
    return lat["x0"] + dx * (np.arange(nx) + 0.5), lat["y0"] + dx * (np.arange(ny) + 0.5), c


def field(result, k: int = -1):
    """The field whose contours are the ice edge: ``(gx, gy, c)``, c of shape (ny, nx)."""
    if is_grid(result):
        return grid_concentration(result, k)
    scene = result.scene
    x, y = result.fields["x"][k], result.fields["y"][k]
    ok = np.isfinite(x) & np.isfinite(y)
    return coverage_grid(x[ok], y[ok], result.area[ok], scene.ice.spacing, scene.domain.periodic_y, scene.domain.y0)


def contour_points(gx, gy, c, level: float) -> list[np.ndarray]:
    """Rings (or open lines) of the ``level`` contour of c, each (M, 2), m."""
    return [np.asarray(r) for r in contour_generator(gx, gy, c).lines(level) if len(r) > 1]


def _resample(lines: list[np.ndarray], step: float) -> np.ndarray:
    """Points along polylines at most ``step`` apart, so that a mean over them is a mean along
    the line's length."""
    out = []
    for line in lines:
        seg = np.hypot(*np.diff(line, axis=0).T)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        if s[-1] <= 0:
            continue
        t = np.linspace(0.0, s[-1], max(2, int(np.ceil(s[-1] / step)) + 1))
        out.append(np.column_stack([np.interp(t, s, line[:, 0]), np.interp(t, s, line[:, 1])]))
    return np.vstack(out) if out else np.zeros((0, 2))


def edge_width(result, k: int = -1, lo: float = 0.1, hi: float = 0.9, coast_clearance: float | None = None) -> float:
    """Mean distance between the ``lo`` and ``hi`` contours of the edge field, m (NaN if either is
    missing): the symmetric mean over both lines, resampled every Delta/8, of each point's
    distance to the other line. Points closer to the coast than ``coast_clearance`` (default 2
    Delta) are left out: along the coast the field falls to zero at the land, which is not the
    free edge."""
    scene = result.scene
    gx, gy, c = field(result, k)
    delta = scene.ice.spacing
    clear = 2 * delta if coast_clearance is None else coast_clearance
    pts = []
    for level in (lo, hi):
        p = _resample(contour_points(gx, gy, c, level), delta / 8)
        if scene.coast is not None and len(p):
            p = p[scene.coast.geometry.signed_distance(p[:, 0], p[:, 1]) > clear]
        pts.append(p)
    a, b = pts
    if not len(a) or not len(b):
        return float("nan")
    da, _ = cKDTree(b).query(a)
    db, _ = cKDTree(a).query(b)
    return float(0.5 * (da.mean() + db.mean()))


def outline(result, k: int = -1) -> Outline:
    gx, gy, cov = field(result, k)
    rings = [np.asarray(r) for r in contour_generator(gx, gy, cov).lines(0.5) if len(r) > 2]
    inside = cov >= 0.5
    cell_area = (gx[1] - gx[0]) * (gy[1] - gy[0])
    if rings:
        allpts = np.vstack(rings)
        mins, maxs = allpts.min(axis=0), allpts.max(axis=0)
    else:
        mins = maxs = np.array([np.nan, np.nan])
    return Outline(
        rings=rings,
        area=float(inside.sum() * cell_area),
        min_x=float(mins[0]),
        max_x=float(maxs[0]),
        min_y=float(mins[1]),
        max_y=float(maxs[1]),
    )


def edge_distance(ra, rb, ka: int = -1, kb: int = -1) -> float:
    """Symmetric mean distance between the ice-edge outlines of two runs at outputs ``ka``, ``kb``, m
    (NaN when either has no edge)."""
    pa = outline(ra, ka).rings
    pb = outline(rb, kb).rings
    if not pa or not pb:
        return float("nan")
    a, b = np.vstack(pa), np.vstack(pb)
    da, _ = cKDTree(b).query(a)
    db, _ = cKDTree(a).query(b)
    return 0.5 * float(da.mean() + db.mean())


def all_outlines(result) -> list[Outline]:
    return [outline(result, k) for k in range(len(result.t))]
