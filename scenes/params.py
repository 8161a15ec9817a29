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

from .errors import SceneError, check_keys, number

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
WIND_LIMITS: dict[str, dict] = {
    "speed": {"lo": 0, "hi": 100, "unit": "m s^-1"},
    "zeta_deg": {"lo": -360, "hi": 360, "unit": "deg"},
}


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
    """

    rho: float = 910.0
    f: float = 1.44e-4
    C_a: float = 0.0126
    C_w: float = 0.652
    h_ice: float = 1.0
    alpha_deg: float = 22.5
    beta_deg: float = 22.5
    sin_phi: float = 0.3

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
        check_keys(table, set(PHYSICS_LIMITS), path)
        return cls(**_numbers(table, path, PHYSICS_LIMITS, defaults=cls().__dict__))

    @staticmethod
    def defaulted(table: Mapping) -> tuple[str, ...]:
        """The keys of ``[physics]`` that ``table`` leaves to the paper's values."""
        return tuple(k for k in PHYSICS_LIMITS if k not in table)


@dataclass(frozen=True)
class Wind:
    """Geostrophic wind, uniform and steady.

    Attributes
    ----------
    speed : float
        Wind speed |V_a|, m s^-1 (paper: 9.3).
    zeta_deg : float
        Direction the wind blows towards, degrees counter-clockwise from the x axis
        (east); paper: 45, i.e. towards the north-east.
    """

    speed: float
    zeta_deg: float

    @property
    def zeta(self) -> float:
        return math.radians(self.zeta_deg)

    @property
    def U(self) -> float:
        """East component U_a, m s^-1."""
        return self.speed * math.cos(self.zeta)

    @property
    def V(self) -> float:
        """North component V_a, m s^-1."""
        return self.speed * math.sin(self.zeta)

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "wind") -> Wind:
        """Validate ``[wind]``: ``speed`` is required (0.0 for calm air) and, unless the air is
        calm, ``zeta_deg`` too; a scene never blows the paper's gale unasked."""
        check_keys(table, set(WIND_LIMITS), path)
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


def wind_drag(physics: PhysicalParams, wind: Wind) -> tuple[float, float]:
    """Air stress on the ice, Eq. 2 in the component form of Eqs. 4-5, N m^-2.

    ``tau_a = C_a (U_a cos a - V_a sin a, U_a sin a + V_a cos a)``; it does not depend on the
    ice velocity (Eq. 2 assumes |v| << |V_a|).
    """
    ca, sa = math.cos(physics.alpha), math.sin(physics.alpha)
    return (physics.C_a * (wind.U * ca - wind.V * sa), physics.C_a * (wind.U * sa + wind.V * ca))
