"""The SPH cost estimate (``sph.numerics.estimate``, also ``sph.Simulation.estimate``): the numbers
``comparisons.budget`` gave before the estimate moved into the method, pinned."""

import pytest

import scenes
import sph
from comparisons import budget
from sph import numerics

OVERRIDES = [(), ("sph.dt=auto",), ("sph.dt=600", "sph.threads=1"), ("sph.cutoff=4",)]
#: What comparisons.budget's own SPH estimate returned for these scenes before it moved (commit 1c4f3d3).
BEFORE = {
    ("corner_coast", ()): {
        "count": 840,
        "what": "particles",
        "bytes": 604800.0,
        "steps": 38444.0,
        "seconds": 10.0108176,
        "lengths": {"ice.spacing": 7100.0},
    },
    ("corner_coast", ("sph.dt=auto",)): {
        "count": 840,
        "what": "particles",
        "bytes": 604800.0,
        "steps": 12815.0,
        "seconds": 3.337026,
        "lengths": {"ice.spacing": 7100.0},
    },
    ("corner_coast", ("sph.dt=600", "sph.threads=1")): {
        "count": 840,
        "what": "particles",
        "bytes": 604800.0,
        "steps": 1368.0,
        "seconds": 0.3562272,
        "lengths": {"ice.spacing": 7100.0},
    },
    ("corner_coast", ("sph.cutoff=4",)): {
        "count": 840,
        "what": "particles",
        "bytes": 1075200.0,
        "steps": 38444.0,
        "seconds": 17.797009066666664,
        "lengths": {"ice.spacing": 7100.0},
    },
    ("straight_coast", ()): {
        "count": 256,
        "what": "particles",
        "bytes": 184320.0,
        "steps": 30498.0,
        "seconds": 2.42032128,
        "lengths": {"ice.spacing": 7000.0},
    },
    ("straight_coast", ("sph.dt=auto",)): {
        "count": 256,
        "what": "particles",
        "bytes": 184320.0,
        "steps": 1017.0,
        "seconds": 0.08070912,
        "lengths": {"ice.spacing": 7000.0},
    },
    ("straight_coast", ("sph.dt=600", "sph.threads=1")): {
        "count": 256,
        "what": "particles",
        "bytes": 184320.0,
        "steps": 120.0,
        "seconds": 0.009523199999999999,
        "lengths": {"ice.spacing": 7000.0},
    },
    ("straight_coast", ("sph.cutoff=4",)): {
        "count": 256,
        "what": "particles",
        "bytes": 327680.0,
        "steps": 30498.0,
        "seconds": 4.302793386666666,
        "lengths": {"ice.spacing": 7000.0},
    },
    ("strait", ()): {
        "count": 900,
        "what": "particles",
        "bytes": 648000.0,
        "steps": 34370.0,
        "seconds": 9.58923,
        "lengths": {"ice.spacing": 5000.0},
    },
    ("strait", ("sph.dt=auto",)): {
        "count": 900,
        "what": "particles",
        "bytes": 648000.0,
        "steps": 11457.0,
        "seconds": 3.196503,
        "lengths": {"ice.spacing": 5000.0},
    },
    ("strait", ("sph.dt=600", "sph.threads=1")): {
        "count": 900,
        "what": "particles",
        "bytes": 648000.0,
        "steps": 864.0,
        "seconds": 0.241056,
        "lengths": {"ice.spacing": 5000.0},
    },
    ("strait", ("sph.cutoff=4",)): {
        "count": 900,
        "what": "particles",
        "bytes": 1152000.0,
        "steps": 34370.0,
        "seconds": 17.04752,
        "lengths": {"ice.spacing": 5000.0},
    },
}


@pytest.mark.parametrize("name", ["corner_coast", "straight_coast", "strait"])
@pytest.mark.parametrize("overrides", OVERRIDES)
def test_estimate_is_the_budgets_before_the_move(name, overrides):
    scene = scenes.load(name, list(overrides)).for_method("sph")
    table = scene.numerics("sph")
    ours = numerics.estimate(scene, table)
    assert ours == BEFORE[name, overrides]
    assert sph.Simulation.estimate(scene, table) == ours
    assert budget.estimator("sph")(scene, table) == ours  # the budget dispatches to it


def test_estimate_refuses_bad_numerics_by_name():
    scene = scenes.load("straight_coast")
    with pytest.raises(scenes.SceneError) as err:
        numerics.estimate(scene, {"C": -1})
    assert err.value.field == "sph.C"
