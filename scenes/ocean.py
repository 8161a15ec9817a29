"""The ocean under the ice: at rest (the paper's), a uniform current, or a gyre.

The water drag acts on the ice's velocity relative to the current, ``U_w - u``. With a current,
``tilt = "geostrophic"`` (the default) adds the sea-surface tilt that balances the current's own
Coriolis force, ``-m f k x U_w``, so that the Coriolis term acts on ``u - U_w``: MITgcm's and
CICE's (``ssh_stress = 'geostrophic'``) practice and Mehlmann et al.'s (2021) benchmark. At rest
the two choices are the same.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .errors import SceneError, check_keys, choice, number, point

KINDS = ("rest", "uniform", "gyre")
TILTS = ("geostrophic", "none")
SENSES = ("clockwise", "counterclockwise")
SPEED_LIMIT = {"lo": -10, "hi": 10, "unit": "m s^-1"}


@dataclass(frozen=True)
class Ocean:
    """The ocean current, steady.

    Attributes
    ----------
    kind : {"rest", "uniform", "gyre"}
        ``"gyre"``: solid-body rotation about ``center``, speed ``speed`` at distance ``radius``
        (Mehlmann et al. 2021: 0.01 m s^-1 at 256 km, clockwise, about the box's centre).
    u, v : float
        A uniform current, m s^-1.
    center : (float, float) or None
        A gyre's centre, m.
    radius : float or None
        The distance at which a gyre's speed is ``speed``, m.
    speed : float or None
        A gyre's speed at ``radius``, m s^-1.
    sense : {"clockwise", "counterclockwise"}
        A gyre's sense of rotation.
    tilt : {"geostrophic", "none"}
        Whether the sea-surface tilt balances the current's Coriolis force.
    """

    kind: str = "rest"
    u: float = 0.0
    v: float = 0.0
    center: tuple[float, float] | None = None
    radius: float | None = None
    speed: float | None = None
    sense: str = "clockwise"
    tilt: str = "geostrophic"

    @property
    def at_rest(self) -> bool:
        return self.kind == "rest"

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "ocean") -> Ocean:
        if not isinstance(table, Mapping):
            raise SceneError(path, table, "must be a table")
        kind = choice(table.get("kind", "rest"), f"{path}.kind", KINDS)
        keys = {"rest": set(), "uniform": {"u", "v"}, "gyre": {"center", "radius", "speed", "sense"}}[kind]
        check_keys(table, {"kind", "tilt", *keys}, path)
        tilt = choice(table.get("tilt", "geostrophic"), f"{path}.tilt", TILTS)
        if kind == "uniform":
            return cls(
                kind=kind,
                u=number(table.get("u", 0.0), f"{path}.u", **SPEED_LIMIT),
                v=number(table.get("v", 0.0), f"{path}.v", **SPEED_LIMIT),
                tilt=tilt,
            )
        if kind == "gyre":
            for k in ("center", "radius", "speed"):
                if k not in table:
                    raise SceneError(
                        f"{path}.{k}",
                        None,
                        'is required with kind = "gyre": center [x, y] (m), radius (m) and speed (m s^-1) at it',
                    )
            return cls(
                kind=kind,
                center=point(table["center"], f"{path}.center"),
                radius=number(table["radius"], f"{path}.radius", lo=0, lo_open=True, unit="m"),
                speed=number(table["speed"], f"{path}.speed", lo=0, hi=10, unit="m s^-1"),
                sense=choice(table.get("sense", "clockwise"), f"{path}.sense", SENSES),
                tilt=tilt,
            )
        return cls(tilt=tilt)

    def velocity(self, x, y):
        """The current ``(U_w, V_w)`` at points ``(x, y)`` (m), m s^-1, arrays of the points' shape."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        shape = np.broadcast(x, y).shape
        if self.kind == "gyre":
            omega = self.speed / self.radius * (1.0 if self.sense == "counterclockwise" else -1.0)
            return -omega * (y - self.center[1]), omega * (x - self.center[0])
        return np.full(shape, self.u), np.full(shape, self.v)

    def max_speed(self, bounds: tuple[float, float, float, float]) -> float:
        """The largest current speed over the box ``(x0, x1, y0, y1)``, m s^-1."""
        if self.kind != "gyre":
            return math.hypot(self.u, self.v)
        x0, x1, y0, y1 = bounds
        cx, cy = self.center
        r = max(math.hypot(x - cx, y - cy) for x in (x0, x1) for y in (y0, y1))
        return self.speed * r / self.radius

    def to_dict(self) -> dict:
        out: dict = {"kind": self.kind, "tilt": self.tilt}
        if self.kind == "uniform":
            out.update(u=self.u, v=self.v)
        elif self.kind == "gyre":
            out.update(center=list(self.center), radius=self.radius, speed=self.speed, sense=self.sense)
        return out
