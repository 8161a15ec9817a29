"""The initial floe field and the fixed coast particles of the discrete methods.

Floes (Section 6.2 of Gutfraind & Savage 1997): disks with diameters uniform in
``scene.ice.floe_diameter`` (4-10 km), filling the scene's ice region without overlap at the
scene's concentration. The number of floes is the expected count

    N = round(c A / E[pi d^2 / 4]),   E[d^2] = (d_min^2 + d_min d_max + d_max^2) / 3,

which for the corner coast (c = 0.795, A = 142 x 298.2 km^2, d in 4-10 km) is 824, the
paper's number (a region only a few floes across may not hold N; then fewer are tried, down
to 77.5 % of N). The achieved concentration ``sum(pi r^2) / A`` differs from c by the scatter
of the drawn diameters and is reported.

Placement (random sequential placement jams near 0.55, below the 0.8 needed): all N centres
are drawn uniformly in the region, the radii are shrunk to ``s r`` with s = 0.5, and s grows
geometrically to 1 over 20 stages. At each stage Gauss-Seidel sweeps, over-relaxed by 1.8,
push overlapping pairs apart (:func:`dem.packing.separate`), move disks back inside the region
(:func:`dem.packing.confine`) and at least their radius away from the coast
(:func:`dem.packing.coast_distance`, a port of the scene's signed distance), all within each
sweep so the constraints do not undo each other. A last phase at s = 1 pushes pairs to a gap of
1e-6 of their contact distance until no pair overlaps and every disk is inside, so the field
starts without contact; it is then checked with the scene's own signed distance. Everything is
driven by one ``numpy.random.Generator`` seeded with ``scene.ice.seed``: the field is a
function of the scene. In a periodic strip distances use the minimum image in y and the
region's ends on the period boundaries do not confine. Explicit ``scene.ice.floes`` are used
as given.

Coast particles (Fig. 10b, "fixed particles which model the solid surface"): disks of radius
r_c at points along the coast ``spacing`` apart, their centres moved r_c onto the land side
along the local normal, so their water-side surfaces lie on the coast line (at a sharp corner
pointing into the water, those closer than r_c to the other side's line take that depth as
their radius, so none stands into the water). Neighbours
overlap (spacing < diameter) so the wall is nearly smooth. A periodic scene gets one period of
particles, equally spaced so the pattern wraps seamlessly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from scenes import Scene, SceneError
from scenes.coast import CoastGeometry
from scenes.ice import points_in_polygon

from .packing import confine, max_overlap, separate

GROWTH_START = 0.5  # initial radius scale s
GROWTH_STAGES = 20
ROUNDS_PER_STAGE = 40  # calls of SWEEPS_PER_ROUND sweeps at most per stage
SWEEPS_PER_ROUND = 10
STAGE_TOLERANCE = 1e-2  # largest overlap over radius accepted before growing again
OMEGA = 1.8  # over-relaxation of the pair push
FINAL_ROUNDS = 400
FINAL_MARGIN = 1e-6  # final gap between neighbours, relative to their contact distance


@dataclass(frozen=True)
class FloeField:
    """Initial floes (SI units), in the order every output keeps.

    Attributes
    ----------
    x, y, r, u, v : ndarray
        Centres (m), radii (m) and velocities (m s^-1).
    concentration : float
        Achieved area fraction ``sum(pi r^2) / region area``.
    target_concentration : float
        The fraction asked for, ``min(ice.concentration, max_fill)``.
    region_area : float
        Area of the ice region, m^2.
    n_target : int
        The expected count asked for; ``n`` is smaller when a small region could not hold it.
    """

    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    u: np.ndarray
    v: np.ndarray
    concentration: float
    target_concentration: float
    region_area: float
    n_target: int

    @property
    def n(self) -> int:
        return int(self.x.shape[0])


def expected_floe_area(d_min: float, d_max: float) -> float:
    """Mean area of a disk with diameter uniform in [d_min, d_max], m^2."""
    return math.pi * (d_min * d_min + d_min * d_max + d_max * d_max) / 12.0


def floe_count(concentration: float, area: float, d_min: float, d_max: float) -> int:
    """Expected number of floes covering ``concentration`` of ``area``."""
    return int(round(concentration * area / expected_floe_area(d_min, d_max)))


def region_polygon(scene: Scene) -> np.ndarray:
    """The ice region as polygon vertices, shape (K, 2), m."""
    ice = scene.ice
    if ice.region_kind == "rectangle":
        x0, x1, y0, y1 = ice.region
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
    return np.asarray(ice.region, dtype=float)


def _open_edges(poly: np.ndarray, period: float, y0: float) -> np.ndarray:
    """Edges lying on a periodic boundary y = y0 or y0 + period (they do not confine)."""
    flags = np.zeros(len(poly), dtype=np.bool_)
    if period <= 0:
        return flags
    tol = 1e-9 * period
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        for level in (y0, y0 + period):
            if abs(a[1] - level) <= tol and abs(b[1] - level) <= tol:
                flags[k] = True
    return flags


def generate(scene: Scene, max_fill: float, field: str = "dem.max_fill") -> FloeField:
    """The seeded floe field of a scene (see the module docstring).

    Parameters
    ----------
    scene : Scene
    max_fill : float
        Largest area fraction asked of the packing.
    field : str
        Name of the numerics key to blame if the packing fails.

    Raises
    ------
    SceneError
        When the region cannot hold the floes without overlap.
    """
    ice = scene.ice
    if ice.floes:
        x = np.array([f.x for f in ice.floes], dtype=float)
        y = np.array([f.y for f in ice.floes], dtype=float)
        r = np.array([f.diameter / 2 for f in ice.floes], dtype=float)
        u = np.array([f.u for f in ice.floes], dtype=float)
        v = np.array([f.v for f in ice.floes], dtype=float)
        area = ice.area()
        return FloeField(x, y, r, u, v, float(np.sum(np.pi * r * r) / area), ice.concentration, area, len(x))

    d_min, d_max = ice.floe_diameter
    area = ice.area()
    target = min(ice.concentration, max_fill)
    n = floe_count(target, area, d_min, d_max)
    if n < 1:
        raise SceneError(
            "ice.region",
            ice.to_dict()["region"],
            f"holds no floe of diameter {d_min:g}-{d_max:g} m at concentration {target:g}",
        )
    period = scene.domain.periodic_y or 0.0
    y0 = scene.domain.y0
    if period and d_max >= period / 2:
        raise SceneError(
            "domain.periodic_y",
            period,
            f"must exceed twice the largest floe diameter ({2 * d_max:g} m) for the minimum image",
        )
    poly = region_polygon(scene)
    open_edge = _open_edges(poly, period, y0)
    geometry = scene.coast.geometry if scene.coast is not None else None
    # A region only a few floes across cannot hold as much as a large one (its walls leave
    # gaps): if the packing fails, fewer floes are tried, in at most ten attempts down to
    # 77.5 % of N.
    failure = ""
    tries = sorted({max(1, n - math.ceil(k * n / 40)) for k in range(10)}, reverse=True)
    for n_try in tries:
        placed, failure = _pack(
            np.random.default_rng(ice.seed), n_try, d_min, d_max, poly, open_edge, period, y0, geometry
        )
        if placed is not None:
            x, y, r = placed
            u = np.full(n_try, float(ice.velocity[0]))
            v = np.full(n_try, float(ice.velocity[1]))
            return FloeField(x, y, r, u, v, float(np.sum(np.pi * r * r) / area), target, area, n)
    raise SceneError(
        field,
        max_fill,
        f"could not place {n} floes (nor down to {n_try}) at concentration {target:g} "
        f"without overlap ({failure}); lower it or ice.concentration",
    )


def _pack(rng, n, d_min, d_max, poly, open_edge, period, y0, geometry):
    """Grow n random disks into the polygon (see the module docstring).

    Returns ((x, y, r), "") on success, (None, why) when overlaps or intrusions remain.
    """
    r = rng.uniform(d_min, d_max, n) / 2.0
    x, y = _random_points(rng, n, poly, geometry)
    px, py = np.ascontiguousarray(poly[:, 0]), np.ascontiguousarray(poly[:, 1])
    segments, arcs, vertices = _coast_primitives(geometry)
    args = (period, y0, SWEEPS_PER_ROUND, px, py, open_edge, segments, arcs, vertices)
    for s in np.geomspace(GROWTH_START, 1.0, GROWTH_STAGES):
        for _ in range(ROUNDS_PER_STAGE):
            if separate(x, y, r, s, 0.0, OMEGA, *args, 1e-6) < STAGE_TOLERANCE:
                break
    for _ in range(FINAL_ROUNDS):
        # Pushed to a small positive gap: the field starts without contact.
        if separate(x, y, r, 1.0, FINAL_MARGIN, OMEGA, *args, 1e-9) <= 0.0:
            break
    worst, count = max_overlap(x, y, r, period, y0)
    gap = (geometry.signed_distance(x, y) - r * (1 - 1e-6)).min() if geometry is not None else 0.0
    outside = confine(x.copy(), y.copy(), r * (1 - 1e-6), px, py, open_edge, period, y0, 0.0)
    if count or gap < 0 or outside:
        return None, (
            f"{count} pairs overlap, by up to {worst:.2g} of a radius; {outside} outside "
            f"the region; coast intrusion {max(0.0, -gap):.3g} m"
        )
    return (x, y, r), ""


def _coast_primitives(geometry: CoastGeometry | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if geometry is None:
        return np.zeros((0, 6)), np.zeros((0, 6)), np.zeros((0, 4))
    return (
        np.ascontiguousarray(geometry.segments, dtype=float),
        np.ascontiguousarray(geometry.arcs, dtype=float),
        np.ascontiguousarray(geometry.vertices, dtype=float),
    )


def _random_points(
    rng: np.random.Generator, n: int, poly: np.ndarray, geometry: CoastGeometry | None
) -> tuple[np.ndarray, np.ndarray]:
    """n points uniform in the polygon and on the water side of the coast."""
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    out = np.empty((0, 2))
    while len(out) < n:
        pts = rng.uniform(lo, hi, size=(2 * n, 2))
        keep = points_in_polygon(pts, poly)
        if geometry is not None:
            keep &= geometry.signed_distance(pts[:, 0], pts[:, 1]) > 0
        out = np.vstack([out, pts[keep]])
    out = out[:n]
    return np.ascontiguousarray(out[:, 0]), np.ascontiguousarray(out[:, 1])


# -- the coast ------------------------------------------------------------------------------


def _dedupe(points: np.ndarray, tol: float) -> np.ndarray:
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.hypot(*np.diff(points, axis=0).T) > tol
    return points[keep]


def _water_normals(points: np.ndarray, land: str, closed: bool = False) -> np.ndarray:
    """Unit normals pointing into the water at polyline points (central differences; a closed
    coast's points wrap round)."""
    t = np.empty_like(points)
    t[1:-1] = points[2:] - points[:-2]
    if closed:
        t[0] = points[1] - points[-1]
        t[-1] = points[0] - points[-2]
    else:
        t[0] = points[1] - points[0]
        t[-1] = points[-1] - points[-2]
    t /= np.hypot(t[:, 0], t[:, 1])[:, None]
    side = 1.0 if land == "right" else -1.0
    return side * np.column_stack([-t[:, 1], t[:, 0]])


def periodic_coast_piece(
    geometry: CoastGeometry, land: str, y0: float, period: float, spacing: float
) -> tuple[np.ndarray, np.ndarray]:
    """One period of the coast, equally spaced in arc length so it wraps seamlessly.

    Returns
    -------
    points, normals : ndarray, shape (M, 2)
        Points from the crossing of y = y0 onwards (the crossing of y0 + period excluded)
        and their water normals.

    Raises
    ------
    SceneError
        If the coast does not cross y0 and y0 + period exactly once each.
    """
    fine = _dedupe(geometry.sample(spacing / 16.0), 1e-9 * spacing)
    normals = _water_normals(fine, land)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(fine, axis=0).T))])
    crossings = []
    for level in (y0, y0 + period):
        dy = fine[:, 1] - level
        idx = np.flatnonzero((dy[:-1] <= 0) != (dy[1:] <= 0))
        if len(idx) != 1:
            raise SceneError(
                "coast.points",
                [list(map(float, p)) for p in geometry.segments[:, :2]],
                f"a periodic scene needs a coast crossing y = {level:g} m exactly once (it crosses {len(idx)} times)",
            )
        k = idx[0]
        w = (level - fine[k, 1]) / (fine[k + 1, 1] - fine[k, 1])
        crossings.append(s[k] + w * (s[k + 1] - s[k]))
    s_a, s_b = crossings
    m = max(1, int(math.ceil(abs(s_b - s_a) / spacing)))
    sk = s_a + (s_b - s_a) * np.arange(m) / m
    px = np.interp(sk, s, fine[:, 0])
    py = np.interp(sk, s, fine[:, 1])
    nx = np.interp(sk, s, normals[:, 0])
    ny = np.interp(sk, s, normals[:, 1])
    nn = np.hypot(nx, ny)
    return np.column_stack([px, py]), np.column_stack([nx / nn, ny / nn])


#: The smallest coast particle kept at a sharp corner, over r_c (:func:`coast_particles`).
CORNER_PARTICLE_MIN = 0.25


def coast_particles(scene: Scene, diameter: float, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fixed particles along the coast (Fig. 10b): centres (x, y) and radii, m.

    The centres sit ``diameter / 2`` on the land side of points ``spacing`` apart along the
    coast, so the particles' water-side surfaces follow the coast line. Empty arrays when the
    scene has no coast. In a periodic scene y is wrapped into the period.
    """
    if scene.coast is None:
        empty = np.zeros(0)
        return empty, empty.copy(), empty.copy()
    rc = diameter / 2.0
    period = scene.domain.periodic_y
    centres, radii = [], []
    for coast in scene.coasts:
        g = coast.geometry
        if period:
            pts, nrm = periodic_coast_piece(g, coast.land, scene.domain.y0, period, spacing)
        else:
            pts = _dedupe(g.sample(spacing), 1e-6 * spacing)
            if coast.closed and len(pts) > 1 and np.hypot(*(pts[-1] - pts[0])) <= 1e-6 * spacing:
                pts = pts[:-1]
            nrm = _water_normals(pts, coast.land, coast.closed)
        c = pts - rc * nrm
        r = np.full(len(c), rc)
        if coast.corners == "sharp":
            # Near a sharp corner that points into the water the centres lie closer than r_c to
            # the other side's line, and a disk of r_c would stand into the water there, where
            # the packing (which keeps floes off the coast line) may have put a floe. Such a
            # particle takes its depth below the coast as its radius (the corner is rounded off
            # a little), or is left out when that is a small part of r_c (its neighbours cover
            # it). Rounded corners need neither: their particles follow the arc.
            depth = -g.signed_distance(c[:, 0], c[:, 1])
            r = np.where(depth >= rc * (1.0 - 1e-6), rc, depth)
        keep = r >= CORNER_PARTICLE_MIN * rc
        centres.append(c[keep])
        radii.append(r[keep])
    centres = np.vstack(centres)
    cx, cy = np.ascontiguousarray(centres[:, 0]), np.ascontiguousarray(centres[:, 1])
    if period:
        cy = scene.domain.y0 + np.mod(cy - scene.domain.y0, period)
    return cx, cy, np.ascontiguousarray(np.concatenate(radii))


def coast_polyline(scene: Scene, max_arc_angle: float, copies: int = 1) -> list[np.ndarray]:
    """The coast as polylines of straight pieces (rounded corners as chords), m.

    ``max_arc_angle`` (radians) bounds the angle a chord spans. In a periodic scene the piece
    of one period is repeated ``copies`` times end to end (centred on the scene's period) and
    extended by one more period at each end, as one polyline.
    """
    period = scene.domain.periodic_y
    if period:
        g = scene.coast.geometry
        # Sampled finely enough for any corner, then straight runs are merged.
        piece, _ = periodic_coast_piece(
            g,
            scene.coast.land,
            scene.domain.y0,
            period,
            spacing=min(period / 64, scene.ice.floe_diameter[0] / 4),
        )
        half = copies // 2 + 1
        reps = [piece + np.array([0.0, k * period]) for k in range(-half, half + 1)]
        end = piece[:1] + np.array([0.0, (half + 1) * period])
        return [_merge_straight(np.vstack(reps + [end]))]
    return [_polyline(coast.geometry, max_arc_angle) for coast in scene.coasts]


def _polyline(g: CoastGeometry, max_arc_angle: float) -> np.ndarray:
    """One coast as straight pieces, rounded corners as chords spanning at most ``max_arc_angle``;
    a closed coast ends where it starts."""
    ns = len(g.segments)
    arc_at = {(k % ns if g.closed else k): j for j, (k, _) in enumerate(g.arc_order)}
    pts = []
    for i, (x0, y0, _, _, _, _) in enumerate(g.segments):
        pts.append([x0, y0])
        j = arc_at.get((i + 1) % ns if g.closed else i + 1)
        if j is None:
            continue
        cx, cy, R, th0, span, _ = g.arcs[j]
        if R == 0.0:
            continue
        n = max(1, int(math.ceil(span / max_arc_angle)))
        t = th0 + span * np.arange(n + 1) / n
        if g.arc_order[j][1] < 0:  # a right turn runs clockwise
            t = t[::-1]
        pts.extend(np.column_stack([cx + R * np.cos(t), cy + R * np.sin(t)])[:-1].tolist())
    if g.closed:
        pts.append(pts[0])
    else:
        last = g.segments[-1]
        pts.append([last[2], last[3]])
    return _dedupe(np.asarray(pts, dtype=float), 1e-6)


def _merge_straight(points: np.ndarray) -> np.ndarray:
    """Drop interior points where the polyline runs straight on."""
    keep = [0]
    for k in range(1, len(points) - 1):
        a = points[keep[-1]]
        b, c = points[k], points[k + 1]
        cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        scale = np.hypot(*(b - a)) * np.hypot(*(c - b))
        if abs(cross) > 1e-12 * scale:
            keep.append(k)
    keep.append(len(points) - 1)
    return points[keep]
