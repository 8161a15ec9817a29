"""The discrete methods' cost estimates (dem.numerics): the numbers comparisons.budget gave."""

import pytest

import dem
import scenes
from comparisons import budget
from dem.rigid import PymunkSimulation

# What comparisons.budget's own estimates returned for the shipped scenes before they moved here.
BEFORE = {
    ("corner_coast", "dem"): {
        "count": 824,
        "what": "floes",
        "bytes": 1771600.0,
        "steps": 61701.0,
        "seconds": 19.05690344,
        "lengths": {"ice.floe_diameter": (4000.0, 10000.0)},
    },
    ("corner_coast", "pymunk"): {
        "count": 824,
        "what": "bodies",
        "bytes": 3048800.0,
        "steps": 82080.0,
        "seconds": 179.144192,
        "lengths": {"ice.floe_diameter": (4000.0, 10000.0)},
        "recorded": 824,
    },
    ("straight_coast", "dem"): {
        "count": 246,
        "what": "floes",
        "bytes": 1127100.0,
        "steps": 77938.0,
        "seconds": 6.92755188,
        "lengths": {"ice.floe_diameter": (4000.0, 10000.0)},
    },
    ("straight_coast", "pymunk"): {
        "count": 1230,
        "what": "bodies",
        "bytes": 4551000.0,
        "steps": 7200.0,
        "seconds": 24.0096,
        "lengths": {"ice.floe_diameter": (4000.0, 10000.0)},
        "recorded": 246,
    },
}
CLASSES = {"dem": dem.Simulation, "pymunk": PymunkSimulation}
OVERRIDES = {
    "dem": [{}, {"dt": 5.0, "coast_particle_spacing": 400.0}, {"coast_particle_diameter": 1500.0}],
    "pymunk": [{}, {"dt": 2.0, "periodic_copies": 3}],
}


@pytest.mark.parametrize("name", ["corner_coast", "straight_coast"])
@pytest.mark.parametrize("method", ["dem", "pymunk"])
def test_the_estimate_is_the_budgets(name, method):
    # BEFORE was taken at the paper's K1, the default until issue 29 (now dem.K1 = "auto").
    scene = scenes.load(name, {"dem.K1": 2.5e5} if method == "dem" else {}).for_method(method)
    for over in OVERRIDES[method]:
        numerics = {**scene.numerics(method), **over}
        mine = CLASSES[method].estimate(scene, numerics)
        assert mine == budget.estimator(method)(scene, numerics), over
    assert CLASSES[method].estimate(scene, scene.numerics(method)) == BEFORE[name, method]
    assert CLASSES[method].estimate(scene) == BEFORE[name, method]  # default: the scene's section


@pytest.mark.parametrize("name", ["corner_coast", "straight_coast"])
def test_the_estimate_steps_at_the_auto_stiffness(name):
    paper = dem.Simulation.estimate(scenes.load(name, {"dem.K1": 2.5e5}))
    auto = dem.Simulation.estimate(scenes.load(name))
    K1 = dem.numerics.auto_K1(scenes.load(name))
    assert auto["steps"] / paper["steps"] == pytest.approx((K1 / 2.5e5) ** 0.5, rel=1e-3)


def test_explicit_floes_are_counted_and_not_packed(two_floes):
    est = dem.Simulation.estimate(two_floes)
    assert est["count"] == 2 and est["lengths"] == {}
    assert est == budget.estimator("dem")(two_floes, two_floes.numerics("dem"))
