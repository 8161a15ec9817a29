"""The places where methods report what the ice does: probes (points), boxes (rectangles) and
gates (line segments), the scene's ``[[probes]]``, ``[[boxes]]`` and ``[[gates]]``, validated."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from .errors import SceneError, check_keys, number, point, string


@dataclass(frozen=True)
class Probe:
    """A point where methods record u, v and P at every output time (m)."""

    name: str
    x: float
    y: float


@dataclass(frozen=True)
class Box:
    """A named rectangle ``x0 <= x < x1, y0 <= y < y1`` (m) where methods report the ice's mean
    motion at every output (``[[boxes]]``). An open side is given as a very large number."""

    name: str
    x: tuple[float, float]
    y: tuple[float, float]

    def contains(self, x, y):
        """Whether points lie inside (numpy arrays or scalars)."""
        return (x >= self.x[0]) & (x < self.x[1]) & (y >= self.y[0]) & (y < self.y[1])


@dataclass(frozen=True)
class Gate:
    """A line segment from ``a`` to ``b`` (m) across which methods' runs report the ice flux
    (``[[gates]]``): positive when the ice crosses it towards the left of a -> b."""

    name: str
    a: tuple[float, float]
    b: tuple[float, float]

    @property
    def normal(self) -> tuple[float, float]:
        """The unit normal the flux is counted along: a -> b turned left."""
        dx, dy = self.b[0] - self.a[0], self.b[1] - self.a[1]
        n = math.hypot(dx, dy)
        return -dy / n, dx / n

    @property
    def length(self) -> float:
        return math.hypot(self.b[0] - self.a[0], self.b[1] - self.a[1])


def _named_tables(items, section: str, noun: str, shape: str, keys: set[str], build) -> tuple:
    """An array of tables ``[[section]]`` (each a ``noun``) with unique names: each table (keys
    ``keys`` and ``name``, laid out as ``shape`` says) validated by ``build(item, path, name)``; a
    table without a name is called by the noun's initial and its number (``P1``, ``B2``, ``G1``)."""
    if not isinstance(items, list):
        raise SceneError(section, items, f"must be an array of tables [[{section}]] with {shape}")
    out = []
    for i, item in enumerate(items):
        path = f"{section}[{i}]"
        if not isinstance(item, Mapping):
            raise SceneError(path, item, f"must be a table with {shape}")
        check_keys(item, keys | {"name"}, path)
        name = string(item.get("name", f"{noun[0].upper()}{i + 1}"), f"{path}.name")
        out.append(build(item, path, name))
    names = [x.name for x in out]
    if len(set(names)) != len(names):
        raise SceneError(section, names, f"{noun} names must be unique")
    return tuple(out)


def _probe(item, path: str, name: str) -> Probe:
    for key in ("x", "y"):
        if key not in item:
            raise SceneError(f"{path}.{key}", None, "is required (m)")
    return Probe(name=name, x=number(item["x"], f"{path}.x", unit="m"), y=number(item["y"], f"{path}.y", unit="m"))


def _box(item, path: str, name: str) -> Box:
    sides = []
    for key in ("x", "y"):
        v = item.get(key)
        if not isinstance(v, list) or len(v) != 2:
            raise SceneError(f"{path}.{key}", v, "must be [lower, upper] in m")
        lo = number(v[0], f"{path}.{key}[0]", unit="m")
        hi = number(v[1], f"{path}.{key}[1]", unit="m")
        if not hi > lo:
            raise SceneError(f"{path}.{key}", v, "the upper end must exceed the lower")
        sides.append((lo, hi))
    return Box(name=name, x=sides[0], y=sides[1])


def _gate(item, path: str, name: str) -> Gate:
    for key in ("a", "b"):
        if key not in item:
            raise SceneError(f"{path}.{key}", None, "is required: an end point [x, y] (m)")
    a, b = point(item["a"], f"{path}.a"), point(item["b"], f"{path}.b")
    if a == b:
        raise SceneError(f"{path}.b", list(b), "must differ from a: a gate is a line segment")
    return Gate(name=name, a=a, b=b)


def read_probes(items) -> tuple[Probe, ...]:
    """``[[probes]]``: name, x, y (m)."""
    return _named_tables(items, "probes", "probe", "name, x, y", {"x", "y"}, _probe)


def read_boxes(items) -> tuple[Box, ...]:
    """``[[boxes]]``: name, x = [x0, x1], y = [y0, y1] (m)."""
    return _named_tables(items, "boxes", "box", "name, x = [x0, x1], y = [y0, y1]", {"x", "y"}, _box)


def read_gates(items) -> tuple[Gate, ...]:
    """``[[gates]]``: name, a = [x, y], b = [x, y] (m)."""
    return _named_tables(items, "gates", "gate", "name, a = [x, y], b = [x, y]", {"a", "b"}, _gate)
