"""Bad [dem] and [pymunk] values are refused with a SceneError naming the field."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

import dem
import scenes
from dem.numerics import DEMNumerics, PymunkNumerics

BAD_DEM = [
    ("K1", -1.0),
    ("K1", 0.0),
    ("K1", "stiff"),
    ("K1", True),
    ("e", 0.0),
    ("e", 1.5),
    ("mu", -0.1),
    ("KT0_over_K1", -1.0),
    ("gamma_t", -0.5),
    ("dt", "fast"),
    ("dt", 0.0),
    ("dt", -5.0),
    ("dt_fraction", 0.5),
    ("dt_fraction", 0.0),
    ("max_fill", 0.95),
    ("max_fill", 0.0),
    ("coast_particle_diameter", -1.0),
    ("coast_particle_spacing", 1e9),
    ("max_speed", 0.0),
    ("max_contacts", 2),
    ("max_contacts", 8.0),
    ("threads", -1),
    ("stiffness", 1.0),
]
BAD_PYMUNK = [
    ("dt", 0.0),
    ("dt", "auto"),
    ("iterations", 0),
    ("collision_slop", "big"),
    ("collision_slop", -1.0),
    ("periodic_copies", 4),
    ("periodic_copies", 1),
    ("e", 1.2),
    ("mu", 0.0),
    ("max_fill", 0.9),
    ("arc_segment_deg", 0.0),
    ("damping", 0.9),
]


@pytest.mark.parametrize("key,value", BAD_DEM)
def test_bad_dem_values_are_refused(key, value):
    scene = scenes.load("two_floes", {f"dem.{key}": value})
    with pytest.raises(scenes.SceneError) as err:
        dem.Simulation(scene, scene.numerics("dem"))
    assert err.value.field == f"dem.{key}"
    assert f"dem.{key}" in str(err.value)


@pytest.mark.parametrize("key,value", BAD_PYMUNK)
def test_bad_pymunk_values_are_refused(key, value):
    scene = scenes.load("two_floes", {f"pymunk.{key}": value})
    with pytest.raises(scenes.SceneError) as err:
        PymunkNumerics.from_scene(scene)
    assert err.value.field == f"pymunk.{key}"


def test_defaults_are_the_papers_but_the_stiffness():
    # K1 defaults to "auto" (tests/dem/test_stiffness.py); the paper's value is a number away.
    num = DEMNumerics.from_scene(scenes.load("corner_coast", {"dem.K1": 2.5e5}))
    assert (num.K1, num.e, num.mu) == (2.5e5, 0.7, 0.3)
    assert num.K2 == pytest.approx(2.5e5 / 0.49)
    assert num.KT0 == pytest.approx(2.5e5 / 3)
    num = DEMNumerics.from_scene(scenes.load("corner_coast"))
    assert num.K1_mode == "auto" and (num.e, num.mu) == (0.7, 0.3)
    assert num.coast_particle_diameter == 2000.0  # half the smallest floe diameter
    pm = PymunkNumerics.from_scene(scenes.load("corner_coast"))
    assert pm.slop_for(2000.0) == pytest.approx(20.0)


def test_params_are_json_and_resolved(two_floes):
    sim = dem.Simulation(two_floes, {"K1": 1e6})
    params = json.loads(json.dumps(sim.params))
    assert params["K1"] == 1e6 and params["K2"] == pytest.approx(1e6 / 0.49)
    assert params["n_floes"] == 2 and params["dt"] == "auto"
    assert params["dt_s"] <= 0.02 * params["contact_period_s"] * (1 + 1e-12)


def test_cli_refuses_a_bad_value_with_one_message():
    exe = Path(sys.executable).with_name("broken-ice")
    proc = subprocess.run(
        [str(exe), "run", "two_floes", "--method", "dem", "--set", "dem.K1=-1"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "dem.K1" in proc.stderr and "Traceback" not in proc.stderr
