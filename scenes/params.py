"""Physical parameters of Section 2 and the geostrophic wind.

Sign conventions (held by every method): x east, y north, k up, ``k x v = (-v, u)``;
northern hemisphere for f > 0, so Coriolis turns motion to the right. The momentum
balance per unit area is Eqs. 4-5 of Gutfraind & Savage (1997)::

    rho h du/dt = -h (dsigma_x/dx + dtau/dy) + rho h f v + C_a (U_a cos a - V_a sin a) + C_w (v sin b - u cos b)
    rho h dv/dt = -h (dtau/dx + dsigma_y/dy) - rho h f u + C_a (U_a sin a + V_a cos a) - C_w (v cos b + u sin b)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .errors import SceneError, check_keys, choice, number, point

#: The allowed range and unit of each key of ``[physics]`` and ``[wind]`` (keyword arguments of
#: :func:`scenes.errors.number`); docs/scenes.md lists them.
PHYSICS_LIMITS: dict[str, dict] = {
    "rho": {"lo": 0, "lo_open": True, "unit": "kg m^-3"},
    "f": {"lo": -1e-3, "hi": 1e-3, "unit": "s^-1"},
    "C_a": {"lo": 0, "unit": "kg m^-2 s^-1"},
    "C_w": {"lo": 0, "unit": "kg m^-2 s^-1"},
    "h_ice": {"lo": 0, "lo_open": True, "unit": "m"},
    "alpha_deg": {"lo": -90, "hi": 90, "unit": "deg"},
    "beta_deg": {"lo": -90, "hi": 90, "unit": "deg"},
    "sin_phi": {"lo": 0, "hi": 1, "lo_open": True, "hi_open": True},
}
#: The keys of quadratic drag (``drag = "quadratic"``), required with it and refused without it;
#: the field's values are MITgcm's, CICE's, SIMP's and veris's (docs/rheology.md, naming table).
QUADRATIC_LIMITS: dict[str, dict] = {
    "rho_a": {"lo": 0, "lo_open": True, "hi": 10, "unit": "kg m^-3"},
    "C_da": {"lo": 0, "lo_open": True, "hi": 0.1},
    "rho_w": {"lo": 0, "lo_open": True, "hi": 1e4, "unit": "kg m^-3"},
    "C_dw": {"lo": 0, "lo_open": True, "hi": 0.1},
}
DRAG_LAWS = ("linear", "quadratic")
WIND_LIMITS: dict[str, dict] = {
    "speed": {"lo": 0, "hi": 100, "unit": "m s^-1"},
    "zeta_deg": {"lo": -360, "hi": 360, "unit": "deg"},
}
WIND_KINDS = ("uniform", "vortex")
#: The keys of a moving vortex (``[wind] kind = "vortex"``), all required with it.
VORTEX_LIMITS: dict[str, dict] = {
    "peak_speed": {"lo": 0, "hi": 100, "unit": "m s^-1"},
    "radius": {"lo": 0, "lo_open": True, "unit": "m"},
    "convergence_deg": {"lo": -90, "hi": 90, "unit": "deg"},
}
VORTEX_POINTS = ("center", "center_velocity")


def _unused(key: str, table: Mapping) -> bool:
    """Whether a key of ``[physics]`` is unused by the laws ``table`` chooses (no warning for it)."""
    return key in ("C_a", "C_w") and table.get("drag") == "quadratic"


def _numbers(table: Mapping, path: str, limits: Mapping[str, dict], defaults: Mapping) -> dict:
    """Each key of ``limits`` read from ``table`` (else from ``defaults``) as a number in its range."""
    return {k: number(table.get(k, defaults.get(k)), f"{path}.{k}", **lim) for k, lim in limits.items()}


@dataclass(frozen=True)
class PhysicalParams:
    """Ice, air and water constants (Section 2 of the paper).

    Attributes
    ----------
    rho : float
        Density of solid ice, kg m^-3 (paper: 910). The pack density is ``rho`` times the
        ice concentration.
    f : float
        Coriolis parameter, s^-1 (paper: 1.44e-4; negative in the southern hemisphere).
    C_a : float
        Linear air drag coefficient, kg m^-2 s^-1 (paper: 0.0126), Eq. 2.
    C_w : float
        Linear water drag coefficient, kg m^-2 s^-1 (paper: 0.652), Eq. 3.
    h_ice : float
        Ice thickness, m (paper: 1).
    alpha_deg : float
        Air turning angle alpha, degrees, counter-clockwise (paper: 22.5).
    beta_deg : float
        Water turning angle beta, degrees (paper: 22.5).
    sin_phi : float
        Sine of the internal friction angle phi of the Mohr-Coulomb yield criterion,
        Eq. 6 (paper: 0.3).
    drag : {"linear", "quadratic"}
        The drag laws. ``"linear"`` (the paper's, Eqs. 2-3): ``tau_a = C_a R(alpha) U_a``,
        ``tau_w = C_w R(beta) (U_w - u)``. ``"quadratic"`` (the sea-ice field's):
        ``tau_a = A rho_a C_da |U_a| R(alpha) U_a``, ``tau_w = A rho_w C_dw |U_w - u| R(beta) (U_w - u)``
        with A the local concentration; then ``C_a`` and ``C_w`` are unused.
    rho_a, C_da, rho_w, C_dw : float or None
        Air density (kg m^-3), air-ice drag coefficient, water density (kg m^-3) and ice-water
        drag coefficient of quadratic drag; ``None`` with linear drag.
    """

    rho: float = 910.0
    f: float = 1.44e-4
    C_a: float = 0.0126
    C_w: float = 0.652
    h_ice: float = 1.0
    alpha_deg: float = 22.5
    beta_deg: float = 22.5
    sin_phi: float = 0.3
    drag: str = "linear"
    rho_a: float | None = None
    C_da: float | None = None
    rho_w: float | None = None
    C_dw: float | None = None

    @property
    def quadratic(self) -> bool:
        """Whether the drag is the field's quadratic law."""
        return self.drag == "quadratic"

    @property
    def alpha(self) -> float:
        """Air turning angle, radians."""
        return math.radians(self.alpha_deg)

    @property
    def beta(self) -> float:
        """Water turning angle, radians."""
        return math.radians(self.beta_deg)

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "physics") -> PhysicalParams:
        """Validate ``[physics]``; a key it does not give takes the paper's value (:meth:`defaulted`
        names them, and the scene announces them)."""
        check_keys(table, {*PHYSICS_LIMITS, "drag", *QUADRATIC_LIMITS}, path)
        values = _numbers(table, path, PHYSICS_LIMITS, defaults=cls().__dict__)
        drag = choice(table.get("drag", "linear"), f"{path}.drag", DRAG_LAWS)
        if drag == "quadratic":
            for k in QUADRATIC_LIMITS:
                if k not in table:
                    raise SceneError(
                        f"{path}.{k}",
                        None,
                        'is required with drag = "quadratic": give rho_a (kg m^-3), C_da, rho_w (kg m^-3) '
                        "and C_dw (the field's 1.3, 1.2e-3, 1026, 5.5e-3)",
                    )
            values.update(_numbers(table, path, QUADRATIC_LIMITS, defaults={}))
        else:
            extra = [k for k in QUADRATIC_LIMITS if k in table]
            if extra:
                raise SceneError(
                    f"{path}.{extra[0]}",
                    table[extra[0]],
                    'belongs to drag = "quadratic"; linear drag takes C_a and C_w (kg m^-2 s^-1)',
                )
        return cls(drag=drag, **values)

    def to_dict(self) -> dict:
        """The parameters as plain data; the quadratic-drag keys only when the drag is quadratic
        (a scene of the paper's law reads as it always has)."""
        out = dict(self.__dict__)
        if not self.quadratic:
            for k in ("drag", *QUADRATIC_LIMITS):
                del out[k]
        return out

    @staticmethod
    def defaulted(table: Mapping) -> tuple[str, ...]:
        """The keys of ``[physics]`` that ``table`` leaves to the paper's values."""
        return tuple(k for k in PHYSICS_LIMITS if k not in table and not _unused(k, table))


@dataclass(frozen=True)
class Wind:
    """The wind: the paper's uniform, steady geostrophic wind, or a moving vortex.

    Attributes
    ----------
    speed : float
        Wind speed |V_a|, m s^-1 (paper: 9.3); for a vortex, its peak speed.
    zeta_deg : float
        Direction the wind blows towards, degrees counter-clockwise from the x axis
        (east); paper: 45, i.e. towards the north-east. Unused by a vortex.
    kind : {"uniform", "vortex"}
        ``"vortex"``: a wind circling a centre that moves at a constant velocity,
        ``|U_a| = speed (r / radius) exp(1 - r / radius)`` (the peak ``speed`` at ``r = radius``),
        blowing along ``-R(convergence) (x - c) / r`` with ``R = [[cos, sin], [-sin, cos]]``:
        the moving anticyclone of Mehlmann et al. (2021) with speed 30/e m s^-1, radius 100 km
        and convergence 72 deg.
    radius : float or None
        Radius of the peak wind, m (vortex).
    center, center_velocity : (float, float) or None
        Centre at t = 0 (m) and its velocity (m s^-1) (vortex).
    convergence_deg : float or None
        Direction of a vortex's wind, degrees: the inward radial direction turned clockwise by
        this angle (0: straight into the centre; 90: circling it counter-clockwise; 72, Mehlmann's:
        circling counter-clockwise and converging).
    """

    speed: float
    zeta_deg: float
    kind: str = "uniform"
    radius: float | None = None
    center: tuple[float, float] | None = None
    center_velocity: tuple[float, float] | None = None
    convergence_deg: float | None = None

    @property
    def uniform(self) -> bool:
        """Whether the wind is the same everywhere and at all times."""
        return self.kind == "uniform"

    @property
    def zeta(self) -> float:
        return math.radians(self.zeta_deg)

    @property
    def U(self) -> float:
        """East component U_a, m s^-1 (a uniform wind's)."""
        self._require_uniform()
        return self.speed * math.cos(self.zeta)

    @property
    def V(self) -> float:
        """North component V_a, m s^-1 (a uniform wind's)."""
        self._require_uniform()
        return self.speed * math.sin(self.zeta)

    def _require_uniform(self) -> None:
        if not self.uniform:
            raise SceneError(
                "wind.kind",
                self.kind,
                'this method needs a uniform wind (kind = "uniform"); a vortex varies in space and time '
                "and is read through wind.velocity(x, y, t)",
            )

    def velocity(self, x, y, t: float = 0.0):
        """The wind ``(U_a, V_a)`` at points ``(x, y)`` (m) and time ``t`` (s), m s^-1, as arrays of
        the points' shape."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if self.uniform:
            u = self.speed * math.cos(self.zeta)
            v = self.speed * math.sin(self.zeta)
            return np.full(np.broadcast(x, y).shape, u), np.full(np.broadcast(x, y).shape, v)
        dx = x - (self.center[0] + self.center_velocity[0] * t)
        dy = y - (self.center[1] + self.center_velocity[1] * t)
        # |U_a| / r = (speed / radius) exp(1 - r / radius): finite at the centre, where the wind vanishes.
        k = self.speed / self.radius * np.exp(1.0 - np.hypot(dx, dy) / self.radius)
        c, s = math.cos(math.radians(self.convergence_deg)), math.sin(math.radians(self.convergence_deg))
        return -k * (c * dx + s * dy), -k * (-s * dx + c * dy)

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "wind") -> Wind:
        """Validate ``[wind]``: ``speed`` is required (0.0 for calm air) and, unless the air is
        calm, ``zeta_deg`` too; a scene never blows the paper's gale unasked. A vortex
        (``kind = "vortex"``) needs ``peak_speed``, ``radius``, ``center``, ``center_velocity``
        and ``convergence_deg``."""
        kind = choice(table.get("kind", "uniform") if isinstance(table, Mapping) else None, f"{path}.kind", WIND_KINDS)
        if kind == "vortex":
            check_keys(table, {"kind", *VORTEX_LIMITS, *VORTEX_POINTS}, path)
            for k in (*VORTEX_LIMITS, *VORTEX_POINTS):
                if k not in table:
                    raise SceneError(
                        f"{path}.{k}",
                        None,
                        'is required with kind = "vortex": peak_speed (m s^-1), radius (m), center [x, y] (m), '
                        "center_velocity [u, v] (m s^-1), convergence_deg (deg)",
                    )
            values = _numbers(table, path, VORTEX_LIMITS, defaults={})
            center = point(table["center"], f"{path}.center")
            moving = point(table["center_velocity"], f"{path}.center_velocity")
            if math.hypot(*moving) > 100:
                raise SceneError(f"{path}.center_velocity", list(moving), "must be slower than 100 m s^-1")
            return cls(
                speed=values["peak_speed"],
                zeta_deg=0.0,
                kind=kind,
                radius=values["radius"],
                center=center,
                center_velocity=moving,
                convergence_deg=values["convergence_deg"],
            )
        check_keys(table, {"kind", *WIND_LIMITS}, path)
        if "speed" not in table:
            raise SceneError(f"{path}.speed", None, "is required: the wind speed |V_a| (m s^-1); 0.0 for calm air")
        calm = number(table["speed"], f"{path}.speed", **WIND_LIMITS["speed"]) == 0.0
        if "zeta_deg" not in table and not calm:
            raise SceneError(
                f"{path}.zeta_deg",
                None,
                "is required with a wind: the direction it blows "
                "towards, degrees counter-clockwise from east (the paper's 45: north-east)",
            )
        return cls(**_numbers(table, path, WIND_LIMITS, defaults={"zeta_deg": 0.0}))

    def to_dict(self) -> dict:
        """The wind as plain data: a uniform wind as ``speed`` and ``zeta_deg`` alone."""
        if self.uniform:
            return {"speed": self.speed, "zeta_deg": self.zeta_deg}
        return {
            "kind": self.kind,
            "peak_speed": self.speed,
            "radius": self.radius,
            "center": list(self.center),
            "center_velocity": list(self.center_velocity),
            "convergence_deg": self.convergence_deg,
        }


def wind_drag(physics: PhysicalParams, wind: Wind) -> tuple[float, float]:
    """Air stress on the ice, Eq. 2 in the component form of Eqs. 4-5, N m^-2.

    ``tau_a = C_a (U_a cos a - V_a sin a, U_a sin a + V_a cos a)``; it does not depend on the
    ice velocity (Eq. 2 assumes |v| << |V_a|).
    """
    ca, sa = math.cos(physics.alpha), math.sin(physics.alpha)
    return (physics.C_a * (wind.U * ca - wind.V * sa), physics.C_a * (wind.U * sa + wind.V * ca))
