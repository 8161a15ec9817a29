"""The contact stiffness: ``dem.K1 = "auto"`` keeps the largest overlap near 1 % of a radius, the
unloading and tangential springs and the step follow K1, and bad values are refused by name."""

import math

import pytest

import dem
import scenes
from dem.numerics import OVERLAP_TARGET, PAPER_K1, DEMNumerics, auto_K1, pressing_force


def pressed_pair(K1="auto", d=6000.0, t_end=40000.0):
    """Two floes at rest in a row against a straight coast, the wind blowing onto it (f = 0, no
    turning angles): the wind presses the pair against the coast with a known force."""
    data, label = scenes.read_table("two_floes")
    data["physics"].update({"C_a": 0.0126, "C_w": 0.652, "alpha_deg": 0.0, "beta_deg": 0.0})
    data["wind"] = {"speed": 9.3, "zeta_deg": 0.0}
    x = 20000.0
    data["coast"] = {"points": [[x, -1e5], [x, 1e5]], "land": "right"}
    data["ice"]["floes"] = [
        {"x": x - 1.5 * d, "y": 0.0, "diameter": d, "u": 0.0, "v": 0.0},
        {"x": x - 0.5 * d, "y": 0.0, "diameter": d, "u": 0.0, "v": 0.0},
    ]
    data["time"] = {"t_end": t_end, "output_interval": t_end / 10}
    scene = scenes.Scene.from_dict(data, source=label)
    sim = dem.Simulation(scene, {} if K1 == "auto" else {"K1": K1})
    sim.advance(t_end, 10**8)
    return scene, sim


def test_auto_stiffness_keeps_the_largest_overlap_near_its_target():
    scene, sim = pressed_pair()
    # The rule's force: the wind stress on the pair's along-wind extent (two diameters) times a
    # diameter; the coast carries the wind on both floes, pi/4 of it, loaded at once from rest.
    tau = 0.0126 * 9.3
    assert pressing_force(scene) == pytest.approx(tau * 12000.0 * 6000.0, rel=1e-3)
    assert sim.num.K1_mode == "auto"
    assert sim.num.K1 == pytest.approx(pressing_force(scene) / (OVERLAP_TARGET * 3000.0))
    assert sim.status == "ok" and max(abs(sim.kin[2]).max(), abs(sim.kin[3]).max()) < 1e-4  # at rest
    ratio = sim.diagnostics()["max_overlap_ratio"]
    assert 0.5 * OVERLAP_TARGET < ratio < 2.0 * OVERLAP_TARGET
    # Overlaps of the same loading go as 1 / K1.
    _, stiff = pressed_pair(K1=10 * sim.num.K1)
    assert stiff.diagnostics()["max_overlap_ratio"] == pytest.approx(ratio / 10, rel=0.3)


def test_auto_is_the_default_and_the_papers_value_a_number():
    scene = scenes.load("corner_coast")
    num = DEMNumerics.from_scene(scene)
    assert num.K1_mode == "auto" and num.K1 == auto_K1(scene)
    assert 30 * PAPER_K1 < num.K1 < 100 * PAPER_K1  # 73x on the corner coast
    paper = DEMNumerics.from_scene(scenes.load("corner_coast", {"dem.K1": PAPER_K1}))
    assert (paper.K1, paper.K1_mode) == (2.5e5, "fixed")
    # Nothing presses the floes together (no wind, no coast): the paper's value.
    assert DEMNumerics.from_scene(scenes.load("two_floes")).K1 == PAPER_K1
    assert DEMNumerics.from_scene(scenes.load("free_drift")).K1 == PAPER_K1


@pytest.mark.parametrize("factor", [3.0, 100.0])
def test_the_springs_and_the_step_follow_K1(two_floes, factor):
    soft = dem.Simulation(two_floes, {"K1": PAPER_K1})
    stiff = dem.Simulation(two_floes, {"K1": factor * PAPER_K1})
    assert stiff.num.K2 / soft.num.K2 == pytest.approx(factor)
    assert stiff.num.KT0 / soft.num.KT0 == pytest.approx(factor)
    assert stiff.num.K2 == pytest.approx(stiff.num.K1 / 0.49) and stiff.num.KT0 == pytest.approx(stiff.num.K1 / 3)
    assert soft.contact_period / stiff.contact_period == pytest.approx(math.sqrt(factor))
    # The step is dt_fraction of the period, rounded down to whole steps per output interval.
    interval = two_floes.time.output_interval
    for sim in (soft, stiff):
        raw = 0.02 * sim.contact_period
        assert sim.dt <= raw * (1 + 1e-12) and interval / sim.dt == pytest.approx(math.ceil(interval / raw))


@pytest.mark.parametrize("value", ["Auto", "stiff", "", float("nan"), float("inf"), 0.0, -2.5e5])
def test_bad_stiffness_is_refused_by_name(value):
    scene = scenes.load("corner_coast", {"dem.K1": value})
    with pytest.raises(scenes.SceneError) as err:
        DEMNumerics.from_scene(scene)
    assert err.value.field == "dem.K1"
