"""The coast: polylines of straight segments joined by corners rounded with a radius, or sharp.

Geometry only; how a method turns it into forces is the method's business (SPH walls,
Eqs. 25-26; DEM fixed particles; the grid's land mask). A coast is described by its vertices
and by which side of the polyline is land, walking from the first vertex to the last. It is
open (a coast line with two ends: the shipped scenes) or closed (``closed = true``: the last
vertex joins the first, with a corner there too; an island, land inside, or a basin, land
outside, for which ``land = "inside"`` or ``"outside"`` may be said instead of a side). A scene
may have several coasts (``[[coasts]]``); they must not cross, and a :class:`CoastSet` holds
them with one geometry of all their primitives.

Each corner is either

* rounded: a circular arc of radius ``corner_radius`` tangent to both segments (Fig. 2 of
  the paper, whose corners have radius Delta), or
* sharp: the two segments meet at the vertex.

The geometry is compiled into primitives that every method can loop over:

``segments`` (Ns, 6)
    ``x0, y0, x1, y1, nx, ny`` with ``n`` the unit normal pointing into the water.
``arcs`` (Na, 6)
    ``cx, cy, R, theta0, span, s``: the points ``c + R (cos t, sin t)`` for t in
    ``[theta0, theta0 + span)``. ``s = +1`` when the water lies outside the circle (a corner
    of land poking into the sea, convex seen from the ice), ``s = -1`` when it lies inside
    (a concave corner, a bay seen from the ice). A sharp convex corner is an arc of radius
    0: a point contact over the wedge of directions between the two segment normals.
``vertices`` (Nv, 4)
    ``x, y, nx, ny``: sharp concave corners with their pseudo-normal (bisector of the
    segment normals), used only to tell which side of the coast a point is on.

A point's *gap* to a primitive is its distance from it, positive on the water side, and is
defined only where the point projects onto the primitive: for a segment the foot must lie
in ``[0, 1)`` of its length (``[0, 1]`` for the last), for an arc the direction must lie in
its half-open angular range. The half-open ranges make the rounded coast, which is smooth,
hand each nearby point to exactly one primitive.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from .errors import SceneError, check_keys, choice, number, point

CORNERS = ("rounded", "sharp")
LAND_SIDES = ("right", "left")
CLOSED_LAND = ("inside", "outside")
#: What the coast does to the ice along it: Coulomb friction with ``mu`` (the paper's walls, Eq. 26),
#: no slip (the ice at the coast is at rest: the sea-ice models' default) or free slip (no
#: tangential stress).
BOUNDARIES = ("friction", "no_slip", "free_slip")


@dataclass(frozen=True)
class Coast:
    """A coast line.

    Attributes
    ----------
    points : tuple of (x, y)
        Polyline vertices, m. At least two, not crossing itself.
    land : {"right", "left"}
        Side of the polyline, walking from the first point to the last, that is land.
    corners : {"rounded", "sharp"}
        How consecutive segments are joined.
    corner_radius : float
        Radius of the rounded corners, m (the paper: Delta, the particle spacing).
    mu : float
        Coulomb friction coefficient of the coast, Eq. 26 (the paper: sin(phi)).
    closed : bool
        Whether the last point joins the first (an island or a basin).
    boundary : {"friction", "no_slip", "free_slip"}
        The wall law: Coulomb friction with ``mu`` (the default), no slip or free slip.
    """

    points: tuple[tuple[float, float], ...]
    land: str = "right"
    corners: str = "rounded"
    corner_radius: float = 0.0
    mu: float = 0.3
    closed: bool = False
    boundary: str = "friction"
    _geometry: CoastGeometry = field(default=None, init=False, repr=False, compare=False)

    @classmethod
    def from_mapping(cls, table: Mapping, *, default_radius: float, default_mu: float, path: str = "coast") -> Coast:
        check_keys(table, {"points", "land", "corners", "corner_radius", "mu", "closed", "boundary"}, path)
        if "points" not in table:
            raise SceneError(f"{path}.points", None, "is required: a list of [x, y] vertices (m)")
        pts = table["points"]
        closed = table.get("closed", False)
        if not isinstance(closed, bool):
            raise SceneError(f"{path}.closed", closed, "must be true (the last point joins the first) or false")
        least = 3 if closed else 2
        if not isinstance(pts, list) or len(pts) < least:
            raise SceneError(
                f"{path}.points",
                pts,
                f"must be a list of at least {least} [x, y] points (m)" + (" for a closed coast" if closed else ""),
            )
        points = tuple(point(p, f"{path}.points[{i}]") for i, p in enumerate(pts))
        if closed and points[0] == points[-1]:
            points = points[:-1]  # the closing point may be repeated
        land = table.get("land", "right")
        if closed and land in CLOSED_LAND:
            # Walking a counter-clockwise loop, its inside is on the left.
            ccw = _signed_area(points) > 0
            land = "left" if (land == "inside") == ccw else "right"
        elif land in CLOSED_LAND:
            raise SceneError(
                f"{path}.land",
                land,
                '"inside" and "outside" need closed = true; an open coast '
                'has land on the "right" or "left", walking from its first point',
            )
        coast = cls(
            points=points,
            closed=closed,
            land=choice(land, f"{path}.land", LAND_SIDES + (CLOSED_LAND if closed else ())),
            corners=choice(table.get("corners", "rounded"), f"{path}.corners", CORNERS),
            corner_radius=number(
                table.get("corner_radius", default_radius),
                f"{path}.corner_radius",
                lo=0,
                lo_open=True,
                unit="m",
            ),
            mu=number(table.get("mu", default_mu), f"{path}.mu", lo=0, hi=10),
            boundary=choice(table.get("boundary", "friction"), f"{path}.boundary", BOUNDARIES),
        )
        if coast.boundary != "friction" and "mu" in table:
            raise SceneError(
                f"{path}.mu", table["mu"], f'is the friction of boundary = "friction", not of "{coast.boundary}"'
            )
        if coast.boundary == "free_slip":
            # No tangential stress is Coulomb friction with mu = 0 (the SPH walls read it so).
            coast = replace(coast, mu=0.0)
        object.__setattr__(coast, "_geometry", build_geometry(coast, path))
        return coast

    @property
    def geometry(self) -> CoastGeometry:
        if self._geometry is None:
            object.__setattr__(self, "_geometry", build_geometry(self, "coast"))
        return self._geometry

    def to_dict(self) -> dict:
        out = {
            "points": [list(p) for p in self.points],
            "land": self.land,
            "corners": self.corners,
            "corner_radius": self.corner_radius,
            "mu": self.mu,
        }
        if self.closed:
            out["closed"] = True
        if self.boundary != "friction":
            out["boundary"] = self.boundary
        return out

    @property
    def coasts(self) -> tuple[Coast, ...]:
        return (self,)

    def corner_points(self) -> list[tuple[float, float]]:
        """The vertices where the coast turns (every vertex of a closed coast), m."""
        return [tuple(map(float, p)) for p in (self.points if self.closed else self.points[1:-1])]


class CoastSet:
    """Several coasts seen as one: a geometry of all their primitives (every method loops over
    primitives, so walls, land masks and signed distances need nothing else), and the coasts
    themselves for what goes coast by coast (DEM coast particles, drawings). All share one
    friction coefficient: the methods' walls have one."""

    def __init__(self, coasts: tuple[Coast, ...]):
        self.coasts = tuple(coasts)
        self.mu = self.coasts[0].mu
        self.boundary = self.coasts[0].boundary
        parts = [c.geometry for c in self.coasts]
        self.geometry = CoastGeometry(
            segments=np.ascontiguousarray(np.vstack([g.segments for g in parts])),
            arcs=np.ascontiguousarray(np.vstack([g.arcs for g in parts])),
            vertices=np.ascontiguousarray(np.vstack([g.vertices for g in parts])),
            pieces=tuple(parts),
        )

    def to_dict(self) -> list[dict]:
        return [c.to_dict() for c in self.coasts]

    def corner_points(self) -> list[tuple[float, float]]:
        return [p for c in self.coasts for p in c.corner_points()]


def _signed_area(points) -> float:
    """The shoelace area of a closed polygon, m^2 (positive counter-clockwise)."""
    pts = np.asarray(points, dtype=float)
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


@dataclass(frozen=True, eq=False)
class CoastGeometry:
    """Primitives of a coast (see the module docstring for the column meanings)."""

    segments: np.ndarray
    arcs: np.ndarray
    vertices: np.ndarray
    arc_order: tuple = ()  # (vertex index, turn angle) of each arc, in arc order
    closed: bool = False
    pieces: tuple = ()  # a CoastSet's geometry: the geometries of its coasts

    @cached_property
    def length(self) -> float:
        """Total length of the walls, m."""
        seg = np.hypot(self.segments[:, 2] - self.segments[:, 0], self.segments[:, 3] - self.segments[:, 1]).sum()
        return float(seg + (self.arcs[:, 2] * self.arcs[:, 4]).sum())

    def signed_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance of each point from the coast, positive on the water side, m.

        The nearest point of the whole coast decides; its side is told by the normal of
        the primitive it lies on, or the pseudo-normal of a sharp vertex.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        y = np.atleast_1d(np.asarray(y, dtype=float))
        best = np.full(x.shape, np.inf)
        sign = np.ones(x.shape)
        for x0, y0, x1, y1, nx, ny in self.segments:
            dx, dy = x1 - x0, y1 - y0
            t = np.clip(((x - x0) * dx + (y - y0) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
            px, py = x - (x0 + t * dx), y - (y0 + t * dy)
            d = np.hypot(px, py)
            # At an end point the side comes from the segment normal; at a sharp concave
            # vertex the pseudo-normal below takes over when it is as near.
            s = np.where(px * nx + py * ny >= 0, 1.0, -1.0)
            closer = d < best
            best = np.where(closer, d, best)
            sign = np.where(closer, s, sign)
        for cx, cy, R, th0, span, s_arc in self.arcs:
            px, py = x - cx, y - cy
            r = np.hypot(px, py)
            inside = _in_range(np.arctan2(py, px), th0, span)
            d_on = np.abs(r - R)
            # Outside the angular range the nearest arc point is one of its ends.
            e0 = np.hypot(px - R * math.cos(th0), py - R * math.sin(th0))
            e1 = np.hypot(px - R * math.cos(th0 + span), py - R * math.sin(th0 + span))
            d = np.where(inside, d_on, np.minimum(e0, e1))
            s = np.where(s_arc * (r - R) >= 0, 1.0, -1.0)
            closer = (d < best) & inside
            best = np.where(closer, d, best)
            sign = np.where(closer, s, sign)
        for vx, vy, nx, ny in self.vertices:
            px, py = x - vx, y - vy
            d = np.hypot(px, py)
            closer = d <= best * (1 + 1e-12) + 1e-9
            s = np.where(px * nx + py * ny >= 0, 1.0, -1.0)
            best = np.where(closer, d, best)
            sign = np.where(closer, s, sign)
        return sign * best

    def lines(self, spacing: float) -> list[np.ndarray]:
        """``sample`` of each coast (a closed coast ends where it starts), for drawing."""
        if self.pieces:
            return [line for g in self.pieces for line in g.lines(spacing)]
        pts = self.sample(spacing)
        return [np.vstack([pts, pts[:1]]) if self.closed else pts]

    def sample(self, spacing: float) -> np.ndarray:
        """Points along the coast, in order from the first vertex to the last, at most
        ``spacing`` apart; shape (M, 2), m. A closed coast goes once round from its first
        segment's start (not repeated at the end)."""
        if self.pieces:
            raise ValueError(
                "a geometry of several coasts has no single order: sample each coast (CoastSet.coasts) or use lines()"
            )
        ns = len(self.segments)
        arc_at = {k % ns if self.closed else k: j for j, (k, _) in enumerate(self.arc_order)}
        pieces = []
        for i, (x0, y0, x1, y1, _, _) in enumerate(self.segments):
            n = max(1, int(math.ceil(math.hypot(x1 - x0, y1 - y0) / spacing)))
            t = np.arange(n) / n
            pieces.append(np.column_stack([x0 + t * (x1 - x0), y0 + t * (y1 - y0)]))
            j = arc_at.get((i + 1) % ns if self.closed else i + 1)
            if j is None:
                continue
            cx, cy, R, th0, span, _ = self.arcs[j]
            if R == 0.0:
                continue
            n = max(1, int(math.ceil(R * span / spacing)))
            t = th0 + span * np.arange(n + 1) / n
            if self.arc_order[j][1] < 0:  # a right turn runs clockwise
                t = t[::-1]
            pieces.append(np.column_stack([cx + R * np.cos(t), cy + R * np.sin(t)]))
        if not self.closed:
            last = self.segments[-1]
            pieces.append(np.array([[last[2], last[3]]]))
        out = np.vstack(pieces)
        if self.closed and np.allclose(out[-1], out[0]):
            out = out[:-1]
        return out

    def water_normal_near(self, x: float, y: float) -> tuple[float, float]:
        """Unit normal into the water at the coast point nearest (x, y)."""
        eps = 1.0
        gx = (self.signed_distance(x + eps, y) - self.signed_distance(x - eps, y))[0] / (2 * eps)
        gy = (self.signed_distance(x, y + eps) - self.signed_distance(x, y - eps))[0] / (2 * eps)
        n = math.hypot(gx, gy) or 1.0
        return gx / n, gy / n


def _in_range(theta: np.ndarray, th0: float, span: float) -> np.ndarray:
    """Whether angles lie in the half-open range [th0, th0 + span), modulo 2 pi."""
    return np.mod(theta - th0, 2 * math.pi) < span


def _left(dx: float, dy: float) -> tuple[float, float]:
    return -dy, dx


def build_geometry(coast: Coast, path: str = "coast") -> CoastGeometry:
    """Compile a coast into segments, arcs and sharp vertices, validating it on the way."""
    pts = np.asarray(coast.points, dtype=float)
    ring = np.vstack([pts, pts[:1]]) if coast.closed else pts
    d = np.diff(ring, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    nseg = len(d)
    for i, L in enumerate(lengths):
        if L <= 0:
            raise SceneError(
                f"{path}.points[{(i + 1) % len(pts)}]",
                [float(v) for v in ring[i + 1]],
                "repeats the previous point; consecutive points must differ",
            )
    _check_simple(ring, path, coast.closed)
    dirs = d / lengths[:, None]
    # Water normal: left of the direction of travel when land is on the right.
    side = 1.0 if coast.land == "right" else -1.0
    normals = np.array([_left(*u) for u in dirs]) * side

    starts = ring[:-1].copy()
    ends = ring[1:].copy()
    arcs, vertices, arc_order = [], [], []
    R = coast.corner_radius
    corners = range(len(pts)) if coast.closed else range(1, len(pts) - 1)
    for k in corners:
        a, b = (k - 1) % nseg, k  # the segments before and after vertex k
        d1, d2 = dirs[a], dirs[b]
        turn = math.atan2(d1[0] * d2[1] - d1[1] * d2[0], float(d1 @ d2))  # > 0: left turn
        if abs(turn) < 1e-12:
            continue
        if abs(turn) > math.pi - 1e-6:
            raise SceneError(
                f"{path}.points[{k}]",
                [float(v) for v in pts[k]],
                "turns back on itself (a 180 degree corner)",
            )
        left1 = np.array(_left(*d1))
        # The circle of a rounded corner lies on the inner side of the turn; it is land
        # when land lies on that side.
        inner_is_land = (turn < 0) == (coast.land == "right")
        s = 1.0 if inner_is_land else -1.0
        if coast.corners == "rounded":
            tangent = R * math.tan(abs(turn) / 2)
            if tangent > 0.5 * lengths[a] + 1e-9 * lengths[a] or (tangent > 0.5 * lengths[b] + 1e-9 * lengths[b]):
                raise SceneError(
                    f"{path}.corner_radius",
                    R,
                    f"too large for the corner at points[{k}]: the arc would need "
                    f"{tangent:g} m of each segment, more than half of it",
                )
            t1 = pts[k] - tangent * d1
            t2 = pts[k] + tangent * d2
            centre = t1 + (R if turn > 0 else -R) * left1
            ends[a] = t1
            starts[b] = t2
            a1 = math.atan2(*(t1 - centre)[::-1])
            a2 = math.atan2(*(t2 - centre)[::-1])
            th0 = a1 if turn > 0 else a2
            arcs.append([centre[0], centre[1], R, th0, abs(turn), s])
            arc_order.append((k, turn))
        elif inner_is_land:
            # Sharp convex corner: a point contact over the wedge of water directions,
            # which runs counter-clockwise from the first normal to the second for a left
            # turn and from the second to the first for a right turn, spanning |turn|.
            n1, n2 = normals[a], normals[b]
            first = n1 if turn > 0 else n2
            arcs.append([pts[k][0], pts[k][1], 0.0, math.atan2(first[1], first[0]), abs(turn), 1.0])
            arc_order.append((k, turn))
        else:
            n = normals[a] + normals[b]
            n = n / np.hypot(*n)
            vertices.append([pts[k][0], pts[k][1], n[0], n[1]])
    if coast.closed and arc_order and arc_order[0][0] == 0:
        # The corner at the first vertex follows the last segment: keep arcs in walking order.
        arcs.append(arcs.pop(0))
        arc_order.append(arc_order.pop(0))
    segments = np.column_stack([starts, ends, normals])
    return CoastGeometry(
        segments=np.ascontiguousarray(segments, dtype=float),
        arcs=np.asarray(arcs, dtype=float).reshape(-1, 6),
        vertices=np.asarray(vertices, dtype=float).reshape(-1, 4),
        arc_order=tuple(arc_order),
        closed=coast.closed,
    )


def _check_simple(pts: np.ndarray, path: str, closed: bool = False) -> None:
    """Refuse a polyline whose non-adjacent segments touch or cross (``pts`` of a closed coast
    end with its first point again, whose last and first segments are adjacent)."""
    n = len(pts) - 1
    for i in range(n):
        for j in range(i + 2, n):
            if closed and i == 0 and j == n - 1:
                continue
            if _segments_intersect(pts[i], pts[i + 1], pts[j], pts[j + 1]):
                raise SceneError(
                    f"{path}.points",
                    [[float(a), float(b)] for a, b in pts],
                    f"the coast crosses itself: segment {i} (points[{i}]-points[{i + 1}]) "
                    f"meets segment {j} (points[{j}]-points[{j + 1}])",
                )


def _segments_intersect(a, b, c, d) -> bool:
    def orient(p, q, r):
        v = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        return 0 if abs(v) < 1e-12 * max(1.0, abs(q[0] - p[0]) + abs(q[1] - p[1])) ** 2 else (1 if v > 0 else -1)

    def on(p, q, r):
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 != o2 and o3 != o4:
        return True
    return (
        (o1 == 0 and on(a, b, c)) or (o2 == 0 and on(a, b, d)) or (o3 == 0 and on(c, d, a)) or (o4 == 0 and on(c, d, b))
    )


def check_apart(coasts, path: str = "coasts") -> None:
    """Refuse coasts that touch or cross one another."""
    rings = [
        np.vstack([np.asarray(c.points), np.asarray(c.points)[:1]]) if c.closed else np.asarray(c.points)
        for c in coasts
    ]
    for a in range(len(rings)):
        for b in range(a + 1, len(rings)):
            for i in range(len(rings[a]) - 1):
                for j in range(len(rings[b]) - 1):
                    if _segments_intersect(rings[a][i], rings[a][i + 1], rings[b][j], rings[b][j + 1]):
                        raise SceneError(
                            f"{path}[{b}].points",
                            [[float(v) for v in p] for p in rings[b]],
                            f"coast {b} meets coast {a} (its segment {j} crosses segment {i} of "
                            f"coast {a}); coasts must not touch or cross",
                        )
