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

from .errors import check_keys, number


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
    def from_mapping(cls, table: Mapping, path: str = "physics") -> "PhysicalParams":
        defaults = cls()
        check_keys(table, set(cls.__dataclass_fields__), path)
        get = lambda k: table.get(k, getattr(defaults, k))  # noqa: E731
        return cls(
            rho=number(get("rho"), f"{path}.rho", lo=0, lo_open=True, unit="kg m^-3"),
            f=number(get("f"), f"{path}.f", lo=-1e-3, hi=1e-3, unit="s^-1"),
            C_a=number(get("C_a"), f"{path}.C_a", lo=0, unit="kg m^-2 s^-1"),
            C_w=number(get("C_w"), f"{path}.C_w", lo=0, unit="kg m^-2 s^-1"),
            h_ice=number(get("h_ice"), f"{path}.h_ice", lo=0, lo_open=True, unit="m"),
            alpha_deg=number(get("alpha_deg"), f"{path}.alpha_deg", lo=-90, hi=90, unit="deg"),
            beta_deg=number(get("beta_deg"), f"{path}.beta_deg", lo=-90, hi=90, unit="deg"),
            sin_phi=number(get("sin_phi"), f"{path}.sin_phi", lo=0, hi=1, lo_open=True,
                           hi_open=True),
        )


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

    speed: float = 9.3
    zeta_deg: float = 45.0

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
    def from_mapping(cls, table: Mapping, path: str = "wind") -> "Wind":
        defaults = cls()
        check_keys(table, set(cls.__dataclass_fields__), path)
        return cls(
            speed=number(table.get("speed", defaults.speed), f"{path}.speed", lo=0, hi=100,
                         unit="m s^-1"),
            zeta_deg=number(table.get("zeta_deg", defaults.zeta_deg), f"{path}.zeta_deg",
                            lo=-360, hi=360, unit="deg"),
        )


def wind_drag(physics: PhysicalParams, wind: Wind) -> tuple[float, float]:
    """Air stress on the ice, Eq. 2 in the component form of Eqs. 4-5, N m^-2.

    ``tau_a = C_a (U_a cos a - V_a sin a, U_a sin a + V_a cos a)``; it does not depend on the
    ice velocity (Eq. 2 assumes |v| << |V_a|).
    """
    ca, sa = math.cos(physics.alpha), math.sin(physics.alpha)
    return (physics.C_a * (wind.U * ca - wind.V * sa),
            physics.C_a * (wind.U * sa + wind.V * ca))
