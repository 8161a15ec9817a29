"""The rheology a scene names: the law every continuum (SPH, the grid) implements in its own
rheology module. The discrete methods (DEM, pymunk) have no continuum law and ignore it.

``[rheology] kind`` is one of

* ``"mohr_coulomb"`` (the default): the paper's cohesionless Mohr-Coulomb viscous-plastic law,
  Eqs. 6-9, with the friction ``physics.sin_phi`` and Eq. 9's pressure of the pack density. Every
  scene without a ``[rheology]`` section runs it, unchanged.
* ``"elliptical"``: Hibler's (1979) elliptical yield curve with the strength
  ``P = P_star h exp(-C_strength (1 - A))`` (h the mean thickness, A the concentration), an
  isotropic tensile strength ``k_t P`` (König Beatty & Holland 2010), the replacement pressure
  (Kreyscher et al. 2000) and a regularisation of the deformation rate by ``delta_min``.
  docs/rheology.md has the equations as implemented and the names MITgcm, CICE, SIMP and veris
  give these keys; :mod:`analytic.elliptical` has the closed forms.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .errors import SceneError, check_keys, choice, number

KINDS = ("mohr_coulomb", "elliptical")
#: How Delta is kept from zero (analytic.elliptical.REGULARISATIONS, written again here because
#: scenes/ imports no method): max(Delta, dmin), sqrt(Delta^2 + dmin^2), Delta + dmin, dmin / tanh(dmin / Delta).
REGULARISATIONS = ("max", "sqrt", "sum", "tanh")

#: Range and unit of each number of ``[rheology]`` (keyword arguments of scenes.errors.number);
#: the defaults are the field's (MITgcm, CICE, SIMP and veris agree on P_star, C_strength, e, k_t;
#: delta_min is CICE's deltaminVP, SIMP's and veris's).
RHEOLOGY_LIMITS: dict[str, dict] = {
    "P_star": {"lo": 0, "lo_open": True, "hi": 1e7, "unit": "N m^-2"},
    "C_strength": {"lo": 0, "hi": 100},
    "e": {"lo": 0, "lo_open": True, "hi": 100},
    "k_t": {"lo": 0, "hi": 1, "hi_open": True},
    "delta_min": {"lo": 0, "lo_open": True, "hi": 1e-2, "unit": "s^-1"},
}
ELLIPTICAL_DEFAULTS = {"P_star": 2.75e4, "C_strength": 20.0, "e": 2.0, "k_t": 0.0, "delta_min": 2e-9}


@dataclass(frozen=True)
class Rheology:
    """The continuum law of a scene.

    Attributes
    ----------
    kind : {"mohr_coulomb", "elliptical"}
    P_star : float
        Strength per unit thickness of compact ice, N m^-2 (MITgcm SEAICE_strength, CICE Pstar,
        SIMP P_star, veris pStar: 2.75e4).
    C_strength : float
        Concentration e-folding constant (SEAICE_cStar, Cstar, c_eos, cStar: 20).
    e : float
        Ratio of the ellipse's axes (SEAICE_eccen, e_yieldcurve, e, PlasDefCoeff: 2).
    k_t : float
        Tensile factor, the tensile strength is k_t P (SEAICE_tensilFac, Ktens, T*/P*,
        tensileStrFac: 0), in [0, 1).
    delta_min : float
        Regularisation of the deformation rate Delta, s^-1 (2e-9: CICE deltaminVP, SIMP, veris;
        MITgcm's default is 1e-10).
    regularisation : {"max", "sqrt", "sum", "tanh"}
        How Delta is kept from zero: ``max(Delta, delta_min)`` (Hibler 1979; MITgcm, CICE and
        SIMP by default), ``sqrt(Delta^2 + delta_min^2)``, ``Delta + delta_min`` (veris, CICE's
        'sum') or ``delta_min / tanh(delta_min / Delta)`` (Lemieux & Tremblay 2009).

    The numbers are those of the elliptical law; a Mohr-Coulomb rheology keeps the defaults and
    uses none of them (its friction is ``physics.sin_phi``).
    """

    kind: str = "mohr_coulomb"
    P_star: float = ELLIPTICAL_DEFAULTS["P_star"]
    C_strength: float = ELLIPTICAL_DEFAULTS["C_strength"]
    e: float = ELLIPTICAL_DEFAULTS["e"]
    k_t: float = ELLIPTICAL_DEFAULTS["k_t"]
    delta_min: float = ELLIPTICAL_DEFAULTS["delta_min"]
    regularisation: str = "max"

    KEYS = ("kind", *RHEOLOGY_LIMITS, "regularisation")

    @property
    def elliptical(self) -> bool:
        return self.kind == "elliptical"

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "rheology") -> Rheology:
        check_keys(table, set(cls.KEYS), path)
        kind = choice(table.get("kind", "mohr_coulomb"), f"{path}.kind", KINDS)
        given = [k for k in table if k != "kind"]
        if kind == "mohr_coulomb" and given:
            raise SceneError(
                f"{path}.{given[0]}",
                table[given[0]],
                'belongs to kind = "elliptical"; the Mohr-Coulomb law takes its friction from physics.sin_phi',
            )
        values = {
            k: number(table.get(k, ELLIPTICAL_DEFAULTS[k]), f"{path}.{k}", **lim) for k, lim in RHEOLOGY_LIMITS.items()
        }
        reg = choice(table.get("regularisation", "max"), f"{path}.regularisation", REGULARISATIONS)
        return cls(kind=kind, regularisation=reg, **values)

    def strength(self, h, A):
        """Ice strength ``P = P_star h exp(-C_strength (1 - A))``, N m^-1 (Hibler 1979, Eq. 17),
        of the mean thickness h (m) and the concentration A."""
        h = np.asarray(h, dtype=float)
        return self.P_star * h * np.exp(-self.C_strength * (1.0 - np.asarray(A, dtype=float)))

    def zeta_max(self, P: float) -> float:
        """The largest bulk viscosity of strength P, ``(1 + k_t) P / (2 delta_min)``, N s m^-1: what
        sets an explicit step's viscous limit and mEVP's stability bound."""
        return (1.0 + self.k_t) * P / (2.0 * self.delta_min)

    def to_dict(self) -> dict:
        return dict(self.__dict__)
