"""The SPH cost estimate (``sph.numerics.estimate``, also ``sph.Simulation.estimate``) is the one
``comparisons.budget`` gave before it moved into the method."""

import pytest

import scenes
import sph
from comparisons import budget
from sph import numerics


@pytest.mark.parametrize("name", ["corner_coast", "straight_coast", "strait"])
@pytest.mark.parametrize("overrides", [[], ["sph.dt=auto"], ["sph.dt=600", "sph.threads=1"], ["sph.cutoff=4"]])
def test_estimate_is_the_budgets(name, overrides):
    scene = scenes.load(name, overrides).for_method("sph")
    table = scene.numerics("sph")
    ours = numerics.estimate(scene, table)
    assert ours == budget.estimator("sph")(scene, table)
    assert sph.Simulation.estimate(scene, table) == ours


def test_estimate_refuses_bad_numerics_by_name():
    scene = scenes.load("straight_coast")
    with pytest.raises(scenes.SceneError) as err:
        numerics.estimate(scene, {"C": -1})
    assert err.value.field == "sph.C"
