"""The grid's physics terms against the closed forms: Eq. 9 and its slope (``grid.eos``) against
``analytic``'s sound speed and inverse, the face coefficients (``grid.forcing``) and the Coulomb
coast's coefficient (``grid.walls``) against their formulas."""

import math

import pytest

import analytic
from grid import eos, forcing, walls

GAMMA, RHO_0, RHO_MAX = 8e4, 910.0, 1001.0


@pytest.mark.parametrize("rho", [911.0, 950.0, 1000.0])
def test_the_slope_of_eq9_is_the_analytic_sound_speed_squared(rho):
    c = analytic.sound_speed(rho, gamma=GAMMA, rho_0=RHO_0, rho_max=RHO_MAX)
    assert eos.slope(rho, GAMMA, RHO_0, RHO_MAX) == pytest.approx(c * c, rel=1e-12)


@pytest.mark.parametrize("p", [1.0, 1e4, 1e6])
def test_eq9_inverts_to_the_analytic_density(p):
    rho = analytic.density_for_pressure(p, gamma=GAMMA, rho_0=RHO_0, rho_max=RHO_MAX)
    assert eos.pressure(rho, GAMMA, RHO_0, RHO_MAX) == pytest.approx(p, rel=1e-10)
    assert eos.pressure(0.9 * RHO_0, GAMMA, RHO_0, RHO_MAX) == 0.0


def test_the_face_coefficients():
    assert forcing.face_mass(900.0, 0.0, 1.0) == 450.0
    assert forcing.ice_fraction(2 * RHO_0, 0.5 * RHO_0, RHO_0) == 0.75  # compressed ice covers, no more
    assert forcing.water_drag(0.5, 0.6, 0.25) == (0.3, 0.125)
    assert forcing.coriolis(910.0, 1.46e-4) == 910.0 * 1.46e-4
    assert forcing.wind(0.5, 0.1) == 0.05


def test_the_coulomb_coast_holds_mu_sigma_nn_capped_by_the_stiffest_ice():
    mu, kmax = 0.5, 2.0 * 1e11 / 7000.0
    assert walls.coulomb_coefficient(1e4, 0.1, mu, kmax) == pytest.approx(mu * 1e4 / 0.1)
    assert walls.coulomb_coefficient(1e4, -0.1, mu, kmax) == pytest.approx(mu * 1e4 / 0.1)
    assert walls.coulomb_coefficient(1e4, 0.0, mu, kmax) == kmax  # not sliding: sticks
    assert walls.coulomb_coefficient(-1e4, 0.1, mu, kmax) == 0.0  # pulled off the coast: free
    assert walls.coulomb_coefficient(0.0, 0.0, mu, kmax) == 0.0
    assert not math.isnan(walls.coulomb_coefficient(1e4, 1e-30, mu, kmax))
