"""The initial ice field: where the ice is, how dense, how it moves at t = 0.

Two ways to say where the ice is:

* a ``region`` (a rectangle or a polygon) with a particle ``spacing`` Delta and an areal
  ``concentration``. SPH puts one particle on each site of a square lattice
  ``(x_min + (i + 1/2) Delta, y_min + (j + 1/2) Delta)`` inside the region; DEM fills the same
  region with random disks of diameters in ``floe_diameter`` to the concentration;
* an explicit list of ``floes`` (centre, diameter, velocity), for small validation scenes
  such as a two-floe collision. SPH places a particle at each floe centre.

Sites on land are refused; sites on the water side but closer than Delta/2 to the coast are
dropped (a particle of imaginary diameter Delta would start inside the wall), and the
number dropped is reported.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .errors import SceneError, check_keys, choice, integer, number, point

REGION_KINDS = ("rectangle", "polygon")


@dataclass(frozen=True)
class Floe:
    """One explicitly placed floe: centre (m), diameter (m), velocity (m s^-1)."""

    x: float
    y: float
    diameter: float
    u: float = 0.0
    v: float = 0.0


@dataclass(frozen=True)
class IceField:
    """The ice at t = 0.

    Attributes
    ----------
    spacing : float
        Particle spacing Delta, m (the paper: 7 km straight coast, 7.1 km corner coast).
        SPH uses it as the lattice spacing and smoothing length scale.
    concentration : float
        Areal fraction covered by ice, in (0, 1]. The pack density is ``rho`` times it.
    region_kind : {"rectangle", "polygon", ""}
        Empty when the ice is given as explicit floes.
    region : tuple
        ``(x_min, x_max, y_min, y_max)`` for a rectangle; the vertices for a polygon (m).
    velocity : (float, float)
        Initial velocity of all lattice ice, m s^-1.
    floe_diameter : (float, float)
        Range of the uniform distribution of floe diameters for discrete methods, m
        (the paper: 4-10 km).
    seed : int
        Seed of the random floe field.
    floes : tuple of Floe
        Explicit floes (used instead of a region).
    thickness_amplitude : float
        Amplitude of a sine perturbation of the floe thickness, m: the thickness at (x, y) is
        ``physics.h_ice + thickness_amplitude (sin(kx x) + sin(ky y))`` (Mehlmann et al. 2021:
        0.005 m on 0.3 m, kx = 6e-5, ky = 3e-5 m^-1). 0 (the default): uniform.
    thickness_wavenumbers : (float, float)
        ``(kx, ky)`` of that perturbation, m^-1.
    """

    spacing: float
    concentration: float = 1.0
    region_kind: str = "rectangle"
    region: tuple = ()
    velocity: tuple[float, float] = (0.0, 0.0)
    floe_diameter: tuple[float, float] = (4000.0, 10000.0)
    seed: int = 1997
    floes: tuple[Floe, ...] = ()
    thickness_amplitude: float = 0.0
    thickness_wavenumbers: tuple[float, float] = (0.0, 0.0)

    KEYS = (
        "spacing",
        "concentration",
        "region",
        "velocity",
        "floe_diameter",
        "seed",
        "floes",
        "thickness_amplitude",
        "thickness_wavenumbers",
    )

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "ice") -> IceField:
        check_keys(table, set(cls.KEYS), path)
        if "spacing" not in table:
            raise SceneError(f"{path}.spacing", None, "is required: the particle spacing Delta (m)")
        spacing = number(table["spacing"], f"{path}.spacing", lo=0, lo_open=True, unit="m")
        conc = number(table.get("concentration", 1.0), f"{path}.concentration", lo=0, hi=1, lo_open=True)
        vel = point(table.get("velocity", [0.0, 0.0]), f"{path}.velocity")
        dmin, dmax = point(table.get("floe_diameter", [4000.0, 10000.0]), f"{path}.floe_diameter")
        if not 0 < dmin <= dmax:
            raise SceneError(
                f"{path}.floe_diameter", [dmin, dmax], "must be [d_min, d_max] with 0 < d_min <= d_max (m)"
            )
        seed = integer(table.get("seed", 1997), f"{path}.seed", lo=0, hi=2**32 - 1)
        floes = tuple(_floe(f, f"{path}.floes[{i}]") for i, f in enumerate(table.get("floes", [])))
        if "floes" in table and not isinstance(table["floes"], list):
            raise SceneError(f"{path}.floes", table["floes"], "must be a list of floe tables")
        if "region" in table and floes:
            raise SceneError(f"{path}.floes", "...", "give either a region or explicit floes, not both")
        amplitude = number(table.get("thickness_amplitude", 0.0), f"{path}.thickness_amplitude", lo=0, unit="m")
        waves = table.get("thickness_wavenumbers", [0.0, 0.0])
        if not isinstance(waves, (list, tuple)) or len(waves) != 2:
            raise SceneError(f"{path}.thickness_wavenumbers", waves, "must be a pair [kx, ky] of numbers (m^-1)")
        waves = tuple(
            number(w, f"{path}.thickness_wavenumbers[{i}]", lo=0, hi=1.0, unit="m^-1") for i, w in enumerate(waves)
        )
        if "thickness_wavenumbers" in table and amplitude == 0.0:
            raise SceneError(f"{path}.thickness_amplitude", None, "must be given (m) with thickness_wavenumbers")
        kind, region = "", ()
        if "region" in table:
            kind, region = _region(table["region"], f"{path}.region")
        elif not floes:
            raise SceneError(f"{path}.region", None, "is required unless explicit floes are given")
        return cls(
            spacing=spacing,
            concentration=conc,
            region_kind=kind,
            region=region,
            velocity=vel,
            floe_diameter=(dmin, dmax),
            seed=seed,
            floes=floes,
            thickness_amplitude=amplitude,
            thickness_wavenumbers=waves,
        )

    def thickness(self, x, y, h_ice: float):
        """The floe thickness at points (x, y), m: ``h_ice`` plus the sine perturbation."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        kx, ky = self.thickness_wavenumbers
        return h_ice + self.thickness_amplitude * (np.sin(kx * x) + np.sin(ky * y))

    def _lattice_shape(self) -> tuple[float, float, int, int]:
        """Lower-left corner (m) and site counts (nx, ny) of the lattice over the region's bounds."""
        x0, x1, y0, y1 = self.bounds()
        d = self.spacing
        # A small tolerance keeps the last site of a region that is a whole number of
        # spacings wide (112 km / 7 km = 16) against round-off.
        return x0, y0, int(math.floor((x1 - x0) / d + 1e-9)), int(math.floor((y1 - y0) / d + 1e-9))

    def site_count(self) -> int:
        """Sites :meth:`lattice` builds before keeping those inside a polygon (the floes for
        explicit floes), computed without building them."""
        if self.floes:
            return len(self.floes)
        _, _, nx, ny = self._lattice_shape()
        return nx * ny

    def lattice(self) -> np.ndarray:
        """Square-lattice sites inside the region (or the floe centres), shape (N, 2), m."""
        if self.floes:
            return np.array([[f.x, f.y] for f in self.floes], dtype=float)
        d = self.spacing
        x0, y0, nx, ny = self._lattice_shape()
        xs = x0 + (np.arange(nx) + 0.5) * d
        ys = y0 + (np.arange(ny) + 0.5) * d
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        sites = np.column_stack([gx.ravel(), gy.ravel()])
        if self.region_kind == "polygon":
            sites = sites[points_in_polygon(sites, np.asarray(self.region))]
        return sites

    def initial_velocity(self, n: int) -> np.ndarray:
        """Velocity of each site of :meth:`lattice`, shape (N, 2), m s^-1."""
        if self.floes:
            return np.array([[f.u, f.v] for f in self.floes], dtype=float)
        return np.tile(np.asarray(self.velocity, dtype=float), (n, 1))

    def area(self) -> float:
        """Area of the region, m^2 (sum of floe disk areas for explicit floes)."""
        if self.floes:
            return float(sum(np.pi * f.diameter**2 / 4 for f in self.floes))
        if self.region_kind == "rectangle":
            x0, x1, y0, y1 = self.region
            return (x1 - x0) * (y1 - y0)
        p = np.asarray(self.region)
        return float(0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(p[:, 1], np.roll(p[:, 0], -1))))

    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the ice at t = 0, m."""
        if self.floes:
            xs = [f.x - f.diameter / 2 for f in self.floes] + [f.x + f.diameter / 2 for f in self.floes]
            ys = [f.y - f.diameter / 2 for f in self.floes] + [f.y + f.diameter / 2 for f in self.floes]
            return min(xs), max(xs), min(ys), max(ys)
        if self.region_kind == "rectangle":
            return tuple(self.region)
        p = np.asarray(self.region)
        return float(p[:, 0].min()), float(p[:, 0].max()), float(p[:, 1].min()), float(p[:, 1].max())

    def to_dict(self) -> dict:
        out = {
            "spacing": self.spacing,
            "concentration": self.concentration,
            "velocity": list(self.velocity),
            "floe_diameter": list(self.floe_diameter),
            "seed": self.seed,
        }
        if self.thickness_amplitude:
            out["thickness_amplitude"] = self.thickness_amplitude
            out["thickness_wavenumbers"] = list(self.thickness_wavenumbers)
        if self.floes:
            out["floes"] = [dict(x=f.x, y=f.y, diameter=f.diameter, u=f.u, v=f.v) for f in self.floes]
        elif self.region_kind == "rectangle":
            x0, x1, y0, y1 = self.region
            out["region"] = {"kind": "rectangle", "x": [x0, x1], "y": [y0, y1]}
        else:
            out["region"] = {"kind": "polygon", "points": [list(p) for p in self.region]}
        return out


def _floe(table, path: str) -> Floe:
    if not isinstance(table, Mapping):
        raise SceneError(path, table, "must be a table with x, y, diameter and optionally u, v")
    check_keys(table, {"x", "y", "diameter", "u", "v"}, path)
    for key in ("x", "y", "diameter"):
        if key not in table:
            raise SceneError(f"{path}.{key}", None, "is required")
    return Floe(
        x=number(table["x"], f"{path}.x", unit="m"),
        y=number(table["y"], f"{path}.y", unit="m"),
        diameter=number(table["diameter"], f"{path}.diameter", lo=0, lo_open=True, unit="m"),
        u=number(table.get("u", 0.0), f"{path}.u", lo=-100, hi=100, unit="m s^-1"),
        v=number(table.get("v", 0.0), f"{path}.v", lo=-100, hi=100, unit="m s^-1"),
    )


def _region(table, path: str) -> tuple[str, tuple]:
    if not isinstance(table, Mapping):
        raise SceneError(path, table, "must be a table with kind = 'rectangle' or 'polygon'")
    kind = choice(table.get("kind", "rectangle"), f"{path}.kind", REGION_KINDS)
    if kind == "rectangle":
        check_keys(table, {"kind", "x", "y"}, path)
        for key in ("x", "y"):
            if key not in table:
                raise SceneError(f"{path}.{key}", None, f"is required: [{key}_min, {key}_max] (m)")
        x0, x1 = point(table["x"], f"{path}.x")
        y0, y1 = point(table["y"], f"{path}.y")
        if not x1 > x0:
            raise SceneError(f"{path}.x", [x0, x1], "must be [x_min, x_max] with x_max > x_min (m)")
        if not y1 > y0:
            raise SceneError(f"{path}.y", [y0, y1], "must be [y_min, y_max] with y_max > y_min (m)")
        return kind, (x0, x1, y0, y1)
    check_keys(table, {"kind", "points"}, path)
    pts = table.get("points")
    if not isinstance(pts, list) or len(pts) < 3:
        raise SceneError(f"{path}.points", pts, "must be a list of at least three [x, y] points (m)")
    return kind, tuple(point(p, f"{path}.points[{i}]") for i, p in enumerate(pts))


def points_in_polygon(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule point-in-polygon test, vectorised over points."""
    x, y = pts[:, 0], pts[:, 1]
    inside = np.zeros(len(pts), dtype=bool)
    xj, yj = poly[-1]
    for xi, yi in poly:
        crosses = (yi > y) != (yj > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = (xj - xi) * (y - yi) / (yj - yi) + xi
        inside ^= crosses & (x < xc)
        xj, yj = xi, yi
    return inside
