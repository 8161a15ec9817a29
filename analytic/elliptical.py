"""Hibler's (1979) elliptical viscous-plastic rheology with isotropic tensile strength, as the
sea-ice models code it, and the closed forms it implies.

Sign convention of this module: the field's (MITgcm, CICE, veris, SIMP), stress tension-positive
and vertically integrated (N m^-1), the force per unit area ``+div(sigma)``. Our Mohr-Coulomb
stresses of Eqs. 4-5 are compression-positive per unit thickness: ``sigma_x(ours) = -s11 / h``.

The law (docs/rheology.md has the sources, file and line)::

    P       = P_star h exp(-C_strength (1 - A))                          strength, N m^-1
    Delta   = sqrt((e11 + e22)^2 + e^-2 ((e11 - e22)^2 + 4 e12^2))        s^-1
            = sqrt((e11^2 + e22^2)(1 + e^-2) + 4 e^-2 e12^2 + 2 e11 e22 (1 - e^-2))
    zeta    = (1 + k_t) P / (2 Delta_reg),   eta = zeta / e^2             Pa s m (N s m^-1)
    P_r     = (1 - k_t) P Delta / Delta_reg                               replacement pressure
    s11     = zeta (e11 + e22) + eta (e11 - e22) - P_r / 2
    s22     = zeta (e11 + e22) - eta (e11 - e22) - P_r / 2
    s12     = 2 eta e12

``Delta_reg`` keeps zeta finite as Delta -> 0. Regularisations (``regularisation=``):

* ``"max"`` (default): ``max(Delta, delta_min)``, Hibler 1979; MITgcm's default, CICE's
  ``capping_method = 'max'`` (default), SIMP.
* ``"sqrt"``: ``sqrt(Delta^2 + delta_min^2)``, MITgcm with ``SEAICE_DELTA_SMOOTHREG`` in
  seaice_calc_viscosities.F (a smooth form for Newton/JFNK).
* ``"sum"``: ``Delta + delta_min``, CICE's ``capping_method = 'sum'`` (Kreyscher et al. 2000),
  MITgcm's EVP with ``SEAICE_DELTA_SMOOTHREG``, and veris (always).
* ``"tanh"``: ``delta_min / tanh(delta_min / Delta)``, i.e. ``zeta = zeta_max tanh(P (1 + k_t)
  / (2 Delta zeta_max))`` with ``zeta_max = (1 + k_t) P / (2 delta_min)`` (Lemieux & Tremblay
  2009; MITgcm's ``SEAICE_ZETA_SMOOTHREG`` with zeta_max = SEAICE_zetaMaxFac P).

Because the replacement pressure carries the same factor ``Delta / Delta_reg`` as zeta and eta,
every stress state lies on the ellipse scaled about the origin by ``Delta / Delta_reg <= 1``:
on the yield curve in plastic flow, inside it in viscous creep, zero for a rigid state. In
principal-stress space (``sigma_I = (s1 + s2) / 2``, ``sigma_II = (s2 - s1) / 2``) the yield
curve is the ellipse::

    ((sigma_I + (1 - k_t) P / 2) / ((1 + k_t) P / 2))^2 + (sigma_II / ((1 + k_t) P / (2 e)))^2 = 1

centred at ``-(1 - k_t) P / 2``, spanning ``-P <= sigma_I <= k_t P`` on the bulk axis with the
half-width ``(1 + k_t) P / (2 e)`` on the shear axis (Koenig Beatty & Holland 2010).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

REGULARISATIONS = ("max", "sqrt", "sum", "tanh")


def strength(h, A, *, P_star: float, C_strength: float):
    """Ice strength ``P = P_star h exp(-C_strength (1 - A))`` (Hibler 1979, Eq. 17), N m^-1.

    Parameters
    ----------
    h : float or array
        Mean ice thickness (volume per unit area), m.
    A : float or array
        Ice concentration, 0 <= A <= 1.
    P_star : float
        Strength per unit thickness of compact ice, N m^-2 (MITgcm, CICE, veris, SIMP: 2.75e4).
    C_strength : float
        Concentration e-folding constant, dimensionless (20 in all four).
    """
    return P_star * np.asarray(h, dtype=float) * np.exp(-C_strength * (1.0 - np.asarray(A, dtype=float)))


def deformation(e11, e22, e12, *, e: float):
    """The deformation rate Delta of the elliptical law, s^-1.

    ``Delta^2 = (e11 + e22)^2 + e^-2 ((e11 - e22)^2 + 4 e12^2)``: MITgcm's form (non-negative by
    construction), algebraically the ``(e11^2 + e22^2)(1 + e^-2) + 4 e^-2 e12^2
    + 2 e11 e22 (1 - e^-2)`` of Hibler 1979 and SIMP.

    Parameters
    ----------
    e11, e22, e12 : float or array
        Strain-rate components ``du/dx``, ``dv/dy``, ``(du/dy + dv/dx) / 2``, s^-1.
    e : float
        Ratio of the ellipse's axes, dimensionless (2 in the field).
    """
    e11, e22, e12 = (np.asarray(a, dtype=float) for a in (e11, e22, e12))
    return np.sqrt((e11 + e22) ** 2 + ((e11 - e22) ** 2 + 4.0 * e12**2) / (e * e))


def regularised_deformation(delta, *, delta_min: float, regularisation: str = "max"):
    """``Delta_reg`` for the named regularisation (module docstring), s^-1."""
    delta = np.asarray(delta, dtype=float)
    if regularisation == "max":
        return np.maximum(delta, delta_min)
    if regularisation == "sqrt":
        return np.sqrt(delta * delta + delta_min * delta_min)
    if regularisation == "sum":
        return delta + delta_min
    if regularisation == "tanh":
        with np.errstate(divide="ignore"):
            return np.where(delta > 0, delta_min / np.tanh(delta_min / np.where(delta > 0, delta, 1.0)), delta_min)
    raise ValueError(f"regularisation = {regularisation!r}; allowed: {', '.join(REGULARISATIONS)}")


# fmt: off
def viscosities(
    e11, e22, e12, h, A, *, P_star: float, C_strength: float, e: float, k_t: float, delta_min: float,
    regularisation: str = "max",
):
    # fmt: on
    """Bulk and shear viscosities and the replacement pressure: ``(zeta, eta, P_r)``.

    ``zeta = (1 + k_t) P / (2 Delta_reg)`` and ``eta = zeta / e^2`` in N s m^-1 (Pa s times m);
    ``P_r = (1 - k_t) P Delta / Delta_reg`` in N m^-1 (Kreyscher et al. 2000, with the tensile
    factor as MITgcm's ``press`` and CICE's ``rep_prs``).

    Parameters
    ----------
    e11, e22, e12 : float or array
        Strain rates, s^-1 (see :func:`deformation`).
    h, A : float or array
        Mean thickness (m) and concentration (see :func:`strength`).
    P_star, C_strength : float
        Strength constants (see :func:`strength`).
    e : float
        Ellipse axis ratio.
    k_t : float
        Tensile strength factor, 0 <= k_t < 1: isotropic tensile strength ``k_t P``.
    delta_min : float
        Regularisation scale of Delta, s^-1 (MITgcm 1e-10, CICE VP and veris 2e-9, CICE EVP 1e-11).
    regularisation : str
        One of ``"max"`` (default), ``"sqrt"``, ``"sum"``, ``"tanh"``.
    """
    P = strength(h, A, P_star=P_star, C_strength=C_strength)
    delta = deformation(e11, e22, e12, e=e)
    reg = regularised_deformation(delta, delta_min=delta_min, regularisation=regularisation)
    zeta = (1.0 + k_t) * P / (2.0 * reg)
    return zeta, zeta / (e * e), (1.0 - k_t) * P * delta / reg


# fmt: off
def stress(
    e11, e22, e12, h, A, *, P_star: float, C_strength: float, e: float, k_t: float, delta_min: float,
    regularisation: str = "max",
):
    # fmt: on
    """Stress ``(s11, s22, s12)`` of the elliptical law, N m^-1, tension positive.

    ``s11 = zeta (e11 + e22) + eta (e11 - e22) - P_r / 2``, ``s22`` with ``-eta``,
    ``s12 = 2 eta e12``. Arguments as :func:`viscosities`.
    """
    zeta, eta, P_r = viscosities(
        e11,
        e22,
        e12,
        h,
        A,
        P_star=P_star,
        C_strength=C_strength,
        e=e,
        k_t=k_t,
        delta_min=delta_min,
        regularisation=regularisation,
    )
    e11, e22, e12 = (np.asarray(a, dtype=float) for a in (e11, e22, e12))
    ep, em = e11 + e22, e11 - e22
    return zeta * ep + eta * em - 0.5 * P_r, zeta * ep - eta * em - 0.5 * P_r, 2.0 * eta * e12


def stress_tangent(
    e11: float,
    e22: float,
    e12: float,
    h: float,
    A: float,
    *,
    P_star: float,
    C_strength: float,
    e: float,
    k_t: float,
    delta_min: float,
    regularisation: str = "max",
) -> np.ndarray:
    """The consistent tangent ``d(s11, s22, s12) / d(e11, e22, e12)`` at one strain rate, N s m^-1.

    With ``q = P / Delta_reg`` the stress is ``q S(e)``, ``S = (1 + k_t) / 2 L e - (1 - k_t) / 2
    Delta (1, 1, 0)`` and ``L = [[1 + e^-2, 1 - e^-2, 0], [1 - e^-2, 1 + e^-2, 0], [0, 0, 2 e^-2]]``
    (the secant, Picard's matrix, is ``q (1 + k_t) / 2 L``), so::

        dsigma/de = q [(1 + k_t) / 2 L - (1 - k_t) / 2 (1, 1, 0) g^T] - (q / Delta_reg) r' S g^T

    with ``g = dDelta/de = (e11 + e22 + (e11 - e22) / e^2, e11 + e22 - (e11 - e22) / e^2,
    4 e12 / e^2) / Delta`` and ``r' = dDelta_reg/dDelta`` (max: 1 above delta_min, 0 below; sqrt:
    Delta / Delta_reg; sum: 1; tanh: ``(delta_min / Delta)^2 / sinh^2(delta_min / Delta)``). In
    plastic flow (max) the stress is homogeneous of degree 0 in e, so the tangent annihilates e:
    a Newton step moves the stress along the ellipse only. The replacement-pressure term makes the
    tangent discontinuous at Delta = 0 (g is a unit-cone direction there); Delta must be > 0.
    """
    ep, em = e11 + e22, e11 - e22
    ie2 = 1.0 / (e * e)
    delta = float(deformation(e11, e22, e12, e=e))
    if not delta > 0:
        raise ValueError("the tangent of the elliptical law is undefined at Delta = 0")
    reg = float(regularised_deformation(delta, delta_min=delta_min, regularisation=regularisation))
    if regularisation == "max":
        dreg = 1.0 if delta > delta_min else 0.0
    elif regularisation == "sqrt":
        dreg = delta / reg
    elif regularisation == "sum":
        dreg = 1.0
    else:
        x = delta_min / delta
        dreg = (x / math.sinh(x)) ** 2 if x < 700 else 0.0
    P = float(strength(h, A, P_star=P_star, C_strength=C_strength))
    q = P / reg
    L = np.array([[1 + ie2, 1 - ie2, 0.0], [1 - ie2, 1 + ie2, 0.0], [0.0, 0.0, 2 * ie2]])
    g = np.array([ep + em * ie2, ep - em * ie2, 4.0 * e12 * ie2]) / delta
    iso = np.array([1.0, 1.0, 0.0])
    S = 0.5 * (1.0 + k_t) * L @ np.array([e11, e22, e12]) - 0.5 * (1.0 - k_t) * delta * iso
    secant = 0.5 * (1.0 + k_t) * L - 0.5 * (1.0 - k_t) * np.outer(iso, g)
    return q * secant - (q / reg) * dreg * np.outer(S, g)


def principal_stresses(s11, s22, s12):
    """Principal stresses ``(sigma_1, sigma_2)`` with ``sigma_1 <= sigma_2`` (sigma_1 the more
    compressive), N m^-1."""
    s11, s22, s12 = (np.asarray(a, dtype=float) for a in (s11, s22, s12))
    mean = 0.5 * (s11 + s22)
    radius = np.hypot(0.5 * (s11 - s22), s12)
    return mean - radius, mean + radius


def yield_function(sigma_1, sigma_2, *, P, e: float, k_t: float):
    """``F`` of the shifted ellipse at principal stresses: 0 on the yield curve, < 0 inside.

    ``F = ((sigma_I + (1 - k_t) P / 2) / a)^2 + (sigma_II / b)^2 - 1`` with ``a = (1 + k_t) P / 2``,
    ``b = a / e``, ``sigma_I = (sigma_1 + sigma_2) / 2``, ``sigma_II = |sigma_2 - sigma_1| / 2``.
    """
    s1, s2, P = (np.asarray(x, dtype=float) for x in (sigma_1, sigma_2, P))
    a = 0.5 * (1.0 + k_t) * P
    sI = 0.5 * (s1 + s2)
    sII = 0.5 * np.abs(s2 - s1)
    return ((sI + 0.5 * (1.0 - k_t) * P) / a) ** 2 + (sII * e / a) ** 2 - 1.0


def yield_curve(*, P: float, e: float, k_t: float, n: int = 361):
    """The yield curve in principal-stress space: ``(sigma_1, sigma_2)`` arrays of n points, N m^-1.

    Parametrised by the angle t in [0, pi] from the tensile tip: ``sigma_I = -(1 - k_t) P / 2
    + (1 + k_t) P / 2 cos t``, ``sigma_II = (1 + k_t) P / (2 e) sin t``; ``sigma_1 = sigma_I -
    sigma_II <= sigma_2 = sigma_I + sigma_II`` (the half of the ellipse the other half mirrors
    across sigma_1 = sigma_2).
    """
    t = np.linspace(0.0, math.pi, n)
    a = 0.5 * (1.0 + k_t) * P
    sI = -0.5 * (1.0 - k_t) * P + a * np.cos(t)
    sII = a / e * np.sin(t)
    return sI - sII, sI + sII


def uniaxial_compressive_strength(*, P: float, e: float, k_t: float) -> float:
    """Largest compressive stress a free edge carries, N m^-1 (a positive magnitude).

    On a free face the stress normal to it vanishes, so one principal stress is 0; the other,
    sigma_c, lies on the ellipse with sigma_2 = 0, i.e. ``sigma_I = -sigma_II = sigma_c / 2``.
    With ``x = sigma_c / 2`` the ellipse gives ``(1 + e^2) x^2 + (1 - k_t) P x - k_t P^2 = 0``, whose
    negative root is::

        |sigma_c| = P ((1 - k_t) + sqrt((1 - k_t)^2 + 4 k_t (1 + e^2))) / (1 + e^2)

    (``2 P / (1 + e^2)`` for k_t = 0: 0.4 P at e = 2).
    """
    root = math.sqrt((1.0 - k_t) ** 2 + 4.0 * k_t * (1.0 + e * e))
    return P * ((1.0 - k_t) + root) / (1.0 + e * e)


def uniaxial_tensile_strength(*, P: float, e: float, k_t: float) -> float:
    """Largest uniaxial tension, N m^-1: the positive root of the same quadratic::

        sigma_t = P (sqrt((1 - k_t)^2 + 4 k_t (1 + e^2)) - (1 - k_t)) / (1 + e^2)

    (zero for k_t = 0; below the isotropic tensile strength k_t P).
    """
    root = math.sqrt((1.0 - k_t) ** 2 + 4.0 * k_t * (1.0 + e * e))
    return P * (root - (1.0 - k_t)) / (1.0 + e * e)


# ---------------------------------------------------------------------------------------------
# The one-cell channel of CICE-Consortium/CICE issue 687


@dataclass(frozen=True)
class ChannelParams:
    """The one-cell channel: ice in a channel one grid cell wide between no-slip walls, the wind
    along it (SI units; see :func:`channel_threshold_wind`)."""

    P: float
    e: float
    k_t: float
    delta_min: float
    width: float
    rho_a: float
    C_da: float
    rho_w: float
    C_dw: float
    A: float = 1.0
    alpha_deg: float = 0.0
    beta_deg: float = 0.0

    @property
    def air(self) -> float:
        """Along-channel air stress per wind speed squared, ``A rho_a C_da cos(alpha)``, kg m^-3."""
        return self.A * self.rho_a * self.C_da * math.cos(math.radians(self.alpha_deg))

    @property
    def water(self) -> float:
        """Along-channel water drag per speed squared, ``A rho_w C_dw cos(beta)``, kg m^-3."""
        return self.A * self.rho_w * self.C_dw * math.cos(math.radians(self.beta_deg))

    @property
    def plastic_drag(self) -> float:
        """Wall stress of plastic flow, ``(1 + k_t) P / (e Dy)``, N m^-2."""
        return (1.0 + self.k_t) * self.P / (self.e * self.width)

    @property
    def threshold_speed(self) -> float:
        """Ice speed at which Delta reaches delta_min, ``u* = e Dy delta_min / 2``, m s^-1."""
        return 0.5 * self.e * self.width * self.delta_min


def channel_threshold_wind(p: ChannelParams) -> float:
    """Wind speed above which the ice in the one-cell channel flows plastically, m s^-1.

    The channel runs along x, one cell of width Dy between no-slip walls. On the C grid the
    wall's ghost velocity is -u, so ``du/dy = -+2 u / Dy`` at the two walls, ``e12 = u / Dy``,
    ``e11 = e22 = 0`` and ``Delta = 2 u / (e Dy)``. The wall shear stress is
    ``(1 + k_t) P Delta / (2 e Delta_reg)`` on each wall (max regularisation), so the stress
    divergence is ``-(1 + k_t) P Delta / (e Dy Delta_reg)``: ``-(1 + k_t) P / (e Dy)`` when plastic
    (Delta >= delta_min), ``-2 (1 + k_t) P u / (e^2 Dy^2 delta_min)`` when viscous. The along-channel
    balance with quadratic drag (cross-channel forces go into the walls)::

        A rho_a C_da cos(alpha) U_a^2 = A rho_w C_dw cos(beta) u^2 + stress term

    at ``u* = e Dy delta_min / 2`` gives the threshold::

        U_a* = sqrt((A rho_w C_dw cos(beta) u*^2 + (1 + k_t) P / (e Dy)) / (A rho_a C_da cos(alpha)))

    (for A = 1, k_t = 0 and no turning, J.-F. Lemieux's ``uastar`` in the issue).
    """
    u = p.threshold_speed
    return math.sqrt((p.water * u * u + p.plastic_drag) / p.air)


def channel_speed(U_a: float, p: ChannelParams) -> float:
    """Steady ice speed in the one-cell channel for a wind U_a >= 0 along it, m s^-1.

    Above the threshold (plastic)::

        u = sqrt((A rho_a C_da cos(alpha) U_a^2 - (1 + k_t) P / (e Dy)) / (A rho_w C_dw cos(beta)))

    below it (viscous, ``B = (1 + k_t) P / (A rho_w C_dw cos(beta) e^2 Dy^2 delta_min)``)::

        u = -B + sqrt(B^2 + A rho_a C_da cos(alpha) U_a^2 / (A rho_w C_dw cos(beta)))

    (evaluated as ``q / (B + sqrt(B^2 + q))``: in the issue's parameters B is ~1e3 m s^-1 and u
    ~1e-6 m s^-1, where the printed form loses eight digits)
    continuous at U_a* with u = u*.
    """
    forcing = p.air * U_a * U_a
    if U_a >= channel_threshold_wind(p):
        return math.sqrt((forcing - p.plastic_drag) / p.water)
    B = (1.0 + p.k_t) * p.P / (p.water * p.e**2 * p.width**2 * p.delta_min)
    # -B + sqrt(B^2 + q) without the cancellation (B is some 1e8 times u at the field's values)
    q = forcing / p.water
    return q / (B + math.sqrt(B * B + q))


def channel_residual(u: float, U_a: float, p: ChannelParams) -> float:
    """Along-channel force per unit area at ice speed u >= 0, N m^-2, with the stress divergence from
    :func:`stress` (max regularisation) on the walls' e12 = -+u / Dy: zero at the steady speed."""
    kw = {"P_star": p.P, "C_strength": 0.0, "e": p.e, "k_t": p.k_t, "delta_min": p.delta_min}
    top = stress(0.0, 0.0, -u / p.width, 1.0, 1.0, **kw)[2]
    bottom = stress(0.0, 0.0, u / p.width, 1.0, 1.0, **kw)[2]
    return float(p.air * U_a * U_a - p.water * u * u + (top - bottom) / p.width)


# ---------------------------------------------------------------------------------------------
# The straight coast (Section 6.1.1 of Gutfraind & Savage 1997) with the elliptical law


@dataclass(frozen=True)
class EllipticalCoastSolution:
    """Steady shear flow along a straight coast with the elliptical law and quadratic drag.

    The coast frame of analytic/straight_coast.py: x from the free edge (x = 0) towards the land
    (coast at x = width), y along the coast; u = 0, d/dy = 0. Compact ice (A = 1) in plastic
    shear, its thickness set by the stress it must carry. Evaluate with :meth:`at`.

    Attributes
    ----------
    mu : float
        Friction coefficient of the elliptical law in pure shear, ``(1 + k_t) / (e (1 - k_t))``:
        ``|s12| = mu p`` with ``p = -s11`` (sin(phi) in Eq. 40).
    applicable : bool
        Whether the assumed state exists: the along-coast speed positive, the ice pushed onto the
        coast, and ``|dv/dx| >= e delta_min`` everywhere so the ice is plastic (the reason otherwise).
    """

    mu: float
    width: float
    applicable: bool
    reason: str
    _ode: object
    _params: dict

    def at(self, x):
        """``(v, dvdx, p, h)`` at distance x from the free edge (m): along-coast speed (m s^-1),
        its gradient (s^-1), mean compressive stress ``p = -s11`` (N m^-1) and thickness (m)."""
        x = np.asarray(x, dtype=float)
        p = self._ode.sol(x)[0] if self._ode is not None else np.full_like(x, np.nan)
        v, dvdp, F = _coast_terms(p, **self._params)
        h = 2.0 * p / ((1.0 - self._params["k_t"]) * self._params["P_star"])
        return v, dvdp * F, p, h


def _coast_terms(p, *, tax, tay, rho_w, C_dw, beta, f, rho_i, P_star, k_t, mu):
    """Along-coast speed v(p), dv/dp and the onshore force F = dp/dx at mean stress p."""
    c = rho_w * C_dw
    a = c * (math.cos(beta) + mu * math.sin(beta))
    S = tay - mu * tax
    dm_dp = 2.0 * rho_i / ((1.0 - k_t) * P_star)
    m = dm_dp * np.asarray(p, dtype=float)
    lin = mu * m * f
    v = (-lin + np.sqrt(lin * lin + 4.0 * a * S)) / (2.0 * a)
    dvdp = -mu * f * v / (2.0 * a * v + lin) * dm_dp
    F = tax + c * v * v * math.sin(beta) + m * f * v
    return v, dvdp, F


def straight_coast_elliptical(
    *,
    wind_speed: float,
    zeta_deg: float,
    width: float,
    rho_a: float,
    C_da: float,
    alpha_deg: float,
    rho_w: float,
    C_dw: float,
    beta_deg: float,
    f: float,
    rho_i: float,
    P_star: float,
    e: float,
    k_t: float,
    delta_min: float,
) -> EllipticalCoastSolution:
    """The straight coast of Eqs. 37-41 with the elliptical law and quadratic drag.

    Derivation (as Eqs. 37-41, in the field's tension-positive stress): with u = 0 and d/dy = 0
    the only strain rate is ``e12 = (dv/dx) / 2``, so the divergence vanishes and the stress sits
    on top of the (scaled) ellipse: ``s11 = s22 = -p``, ``p = (1 - k_t) P Delta / (2 Delta_reg)``,
    ``s12 = -mu p`` for dv/dx < 0, ``mu = (1 + k_t) / (e (1 - k_t))``, whatever the regularisation.
    The cross-shore (Eq. 37) and along-shore (Eq. 40) balances::

        dp/dx = tau_ax + rho_w C_dw v^2 sin(beta) + m f v          (m = rho_i h)
        tau_ay - rho_w C_dw v^2 cos(beta) = mu dp/dx

    give the pointwise quadratic for v (Eq. 41's analogue)::

        rho_w C_dw (cos(beta) + mu sin(beta)) v^2 + mu m f v - (tau_ay - mu tau_ax) = 0

    with ``tau_a = rho_a C_da |U_a| R(alpha) U_a``. Unlike Eq. 41, v is not uniform: in plastic
    flow (Delta >= delta_min) the ice strength must carry p, ``P = P_star h = 2 p / (1 - k_t)``
    at A = 1, so the mass in the Coriolis term grows with p and p obeys the autonomous ODE
    ``dp/dx = F(p)``, p(0) = 0 at the free edge, integrated here to round-off (DOP853).

    No steady state exists where ``|dv/dx| < e delta_min``: there the ice would be viscous, its
    stress ``p`` proportional to its shear rate, and the along-shore balance (which fixes v(x)
    pointwise) and the cross-shore balance (which fixes p) cannot both hold. In particular for
    f = 0 v is uniform, Delta = 0, and the replacement pressure makes a rigid state stress-free:
    the ice creeps onshore (convergence at rate ~delta_min, thickening by ridging) instead.
    """
    if not (0.0 <= k_t < 1.0 and e > 0 and P_star > 0 and delta_min > 0 and width > 0):
        raise ValueError("need 0 <= k_t < 1, e > 0, P_star > 0, delta_min > 0, width > 0")
    mu = (1.0 + k_t) / (e * (1.0 - k_t))
    z = math.radians(zeta_deg)
    tax, tay = quadratic_air_stress_components(wind_speed, z, rho_a, C_da, alpha_deg)
    params = {
        "tax": tax,
        "tay": tay,
        "rho_w": rho_w,
        "C_dw": C_dw,
        "beta": math.radians(beta_deg),
        "f": f,
        "rho_i": rho_i,
        "P_star": P_star,
        "k_t": k_t,
        "mu": mu,
    }
    if not tay - mu * tax > 0:
        return EllipticalCoastSolution(
            mu,
            width,
            False,
            "the wind does not drive the ice along the coast (tau_ay - mu tau_ax <= 0)",
            None,
            params,
        )
    if not _coast_terms(0.0, **params)[2] > 0:
        return EllipticalCoastSolution(
            mu,
            width,
            False,
            "the ice is not pushed onto the coast (dp/dx <= 0 at the free edge)",
            None,
            params,
        )
    ode = solve_ivp(
        lambda x, y: [_coast_terms(y[0], **params)[2]],
        (0.0, width),
        [0.0],
        method="DOP853",
        rtol=1e-13,
        atol=1e-12,
        dense_output=True,
    )
    sol = EllipticalCoastSolution(mu, width, True, "", ode, params)
    xs = np.linspace(0.0, width, 201)
    _, dvdx, p, _ = sol.at(xs)
    if np.any(p[1:] <= 0):
        return EllipticalCoastSolution(mu, width, False, "dp/dx changes sign across the strip", ode, params)
    shear_rate = np.abs(dvdx) / e
    if np.any(shear_rate < delta_min):
        where = xs[np.argmax(shear_rate < delta_min)]
        return EllipticalCoastSolution(
            mu,
            width,
            False,
            f"|dv/dx| / e < delta_min from x = {where:.0f} m: the ice there is not plastic, "
            "no steady state (it creeps onshore)",
            ode,
            params,
        )
    return sol


def quadratic_air_stress_components(
    speed: float, zeta: float, rho_a: float, C_da: float, alpha_deg: float
) -> tuple[float, float]:
    """``rho_a C_da |U_a| R(alpha) U_a`` for a wind of the given speed (m s^-1) blowing towards
    zeta (radians), N m^-2."""
    a = zeta + math.radians(alpha_deg)
    k = rho_a * C_da * speed * speed
    return k * math.cos(a), k * math.sin(a)
