"""Summary metrics computed from output fields: boxes, moving fraction, probe day means."""

import numpy as np

import scenes
from comparisons import metrics
from comparisons.runner import RunResult


def _result(fields, t):
    scene = scenes.load("corner_coast")
    n = fields["x"].shape[1]
    return RunResult(
        scene=scene,
        method="sph",
        params={},
        t=np.asarray(t, float),
        fields=fields,
        area=np.full(n, 7100.0**2),
        status="ok",
        reason="",
        steps=1,
        wall_time_s=0.0,
    )


def test_box_means_and_moving_fraction_by_hand():
    x = np.array([[110e3, 120e3, 10e3, -5e3]])
    y = np.array([[200e3, 200e3, 200e3, 400e3]])
    u = np.array([[0.0, 0.0, -0.03, 0.0]])
    v = np.array([[0.004, 0.008, 0.04, 0.15]])
    r = _result({"x": x, "y": y, "u": u, "v": v}, [0.0])
    boxes = metrics.box_summary(r)
    assert boxes["jammed"]["n"] == 2
    assert np.isclose(boxes["jammed"]["v_mean"], 0.006) and np.isclose(boxes["jammed"]["speed_mean"], 0.006)
    assert np.isclose(boxes["west"]["speed_mean"], 0.05)
    assert boxes["tongue"]["n"] == 1 and np.isclose(boxes["tongue"]["v_mean"], 0.15)
    assert metrics.moving_fraction(r) == 0.5


def test_mass_weights_and_empty_cells():
    x = np.array([[110e3, 120e3, 125e3]])
    y = np.full((1, 3), 200e3)
    v = np.array([[0.01, 0.02, 5.0]])
    fields = {
        "x": x,
        "y": y,
        "u": np.zeros((1, 3)),
        "v": v,
        "rho": np.array([[700.0, 700.0, 0.0]]),
        "mass": np.array([[1.0, 3.0, 0.0]]),
    }
    b = metrics.box_summary(_result(fields, [0.0]))["jammed"]
    assert b["n"] == 2 and np.isclose(b["v_mean"], (0.01 + 3 * 0.02) / 4)


def test_day_means_include_both_ends_of_each_day():
    t = np.arange(0, 3 * 86400 + 1, 3600.0)
    v = t / 86400.0
    means = metrics.day_means(t, v)
    assert len(means) == 3 and np.allclose(means, [0.5, 1.5, 2.5])


def _drifting(v_of_t, t):
    """Four particles moving together with velocity (0.02, v_of_t(t)) at each output."""
    t = np.asarray(t, float)
    v = np.repeat(np.array([v_of_t(s) for s in t])[:, None], 4, axis=1)
    x = np.tile(np.array([10e3, 20e3, 30e3, 40e3]), (len(t), 1))
    return _result({"x": x, "y": np.full_like(x, 100e3), "u": np.full_like(x, 0.02), "v": v}, t)


def test_steadiness_from_the_drift_of_the_mean_velocity_over_the_last_quarter():
    t = np.arange(0.0, 16 * 3600 + 1, 3600.0)  # last quarter: 12-16 h, five outputs
    flat = metrics.steadiness(_drifting(lambda s: 0.1, t))
    assert flat["steady"] is True and flat["steady_drift_m_s"] == 0.0
    assert np.isclose(flat["steady_speed_m_s"], np.hypot(0.02, 0.1))
    # Before the window anything goes: a spin-up does not matter.
    assert metrics.steadiness(_drifting(lambda s: 0.1 if s >= 12 * 3600 else 0.0, t))["steady"] is True
    # A trend of 5 % across the window (drift 2.5 % of the speed about the mean) is not steady, 2 % is.
    trend = lambda rel: lambda s: 0.1 * (1 + rel * max(0.0, s - 12 * 3600) / (4 * 3600))  # noqa: E731
    assert metrics.steadiness(_drifting(trend(0.05), t))["steady"] is False
    assert metrics.steadiness(_drifting(trend(0.02), t))["steady"] is True
    # A swing with no trend counts too (stick-slip episodes).
    swing = metrics.steadiness(_drifting(lambda s: 0.1 + 0.005 * (-1) ** int(s / 3600), t))
    # 0.105, 0.095, 0.105, 0.095, 0.105 m/s: mean 0.101, largest departure 0.006.
    assert swing["steady"] is False and np.isclose(swing["steady_drift_m_s"], 0.006)
    # Fewer than three outputs in the window: cannot tell.
    assert metrics.steadiness(_drifting(lambda s: 0.1, [0.0, 3600.0]))["steady"] is None


def test_steady_null_says_why_and_decided_says_nothing():
    short = metrics.steadiness(_drifting(lambda s: 0.1, [0.0, 3600.0]))
    assert short["steady"] is None
    assert "1 output(s) in the last quarter" in short["steady_reason"]
    assert "time.t_end of at least 8 time.output_interval" in short["steady_reason"]
    assert (
        metrics.steadiness(_drifting(lambda s: float("nan"), np.arange(0.0, 16 * 3600 + 1, 3600.0)))["steady_reason"]
        == "the velocities of the last quarter of the run are not finite"
    )
    t = np.arange(0.0, 16 * 3600 + 1, 3600.0)
    decided = metrics.steadiness(_drifting(lambda s: 0.1, t))
    assert decided["steady"] is True and decided["steady_reason"] is None
