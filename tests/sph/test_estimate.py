"""The SPH cost estimate (``sph.numerics.estimate``, also ``sph.Simulation.estimate``): the numbers
``comparisons.budget`` gave before the estimate moved into the method, pinned."""

import json
from pathlib import Path

import pytest

import scenes
import sph
from comparisons import budget
from sph import numerics

OVERRIDES = [(), ("sph.dt=auto",), ("sph.dt=600", "sph.threads=1"), ("sph.cutoff=4",)]
#: What comparisons.budget's own SPH estimate returned for these scenes before it moved (commit 1c4f3d3),
#: keyed by (scene, overrides); the numbers live in estimate_before.json beside this file.
BEFORE = {
    (row["scene"], tuple(row["overrides"])): row["estimate"]
    for row in json.loads(Path(__file__).with_name("estimate_before.json").read_text())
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
