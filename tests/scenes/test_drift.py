"""The one free-drift solve every method uses (``scenes.drift``)."""

import math

import pytest

import scenes
from scenes import PhysicalParams, Wind


def test_the_mass_per_area_is_keyword_only():
    """Neither a concentration nor a density can be passed by position where kg m^-2 is meant."""
    with pytest.raises(TypeError):
        scenes.free_drift_velocity(PhysicalParams(), Wind(), 910.0)


def test_without_coriolis_or_turning_the_drift_is_the_wind_stress_over_the_drag():
    p = PhysicalParams(f=0.0, beta_deg=0.0)
    w = Wind(10.0, 30.0)
    tx, ty = scenes.wind_drag(p, w)
    u, v = scenes.free_drift_velocity(p, w, mass_per_area=910.0)
    assert (u, v) == pytest.approx((tx / p.C_w, ty / p.C_w), rel=1e-12)


def test_heavier_ice_turns_further_right_in_the_north():
    p, w = PhysicalParams(), Wind(10.0, 0.0)
    light = scenes.free_drift_velocity(p, w, mass_per_area=100.0)
    heavy = scenes.free_drift_velocity(p, w, mass_per_area=2000.0)
    assert p.f > 0
    assert math.atan2(heavy[1], heavy[0]) < math.atan2(light[1], light[0])
