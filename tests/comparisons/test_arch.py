"""Arch or flow from a gate's flux series (comparisons/arch.py), on synthetic series whose answer
is known, and where an arch sits on a synthetic field."""

from types import SimpleNamespace

import numpy as np
import pytest

from comparisons import arch
from scenes import Gate

DAY = 86400.0
T = np.arange(0.0, 6 * DAY + 1, 3600.0)
PEAK = 2.0e6  # kg/s


def ramp_then(t, after):
    """Flux rising to PEAK at 6 h, then ``after(t)``."""
    return np.where(t <= 6 * 3600.0, PEAK * t / (6 * 3600.0), after(t))


def test_an_arch_is_found_and_dated():
    # decays on 3 h from 6 h: below 1 % of the peak (ln 100 * 3 h = 13.8 h) from 19.8 h on
    f = ramp_then(T, lambda t: PEAK * np.exp(-(t - 6 * 3600.0) / (3 * 3600.0)))
    v = arch.detect(T, f)
    assert v.regime == "arch" and v.t_break_s is None
    assert v.peak_kg_s == PEAK and v.threshold_kg_s == pytest.approx(0.01 * PEAK)
    expect = 6 * 3600.0 + np.log(100) * 3 * 3600.0
    assert expect <= v.t_arch_s < expect + 3600.0  # the first output below the threshold


def test_steady_flow_is_flow_and_the_sign_does_not_matter():
    f = ramp_then(T, lambda t: 0.3 * PEAK + 0.0 * t)
    assert arch.detect(T, f).regime == "flow"
    assert arch.detect(T, -f).regime == "flow"
    jam = -ramp_then(T, lambda t: PEAK * np.exp(-(t - 6 * 3600.0) / 3600.0))
    assert arch.detect(T, jam).regime == "arch"


def test_an_arch_that_breaks():
    # jammed from day 1 to day 3.5, then flowing again at half the peak
    f = ramp_then(T, lambda t: np.where((t > DAY) & (t < 3.5 * DAY), 1e-4 * PEAK, 0.5 * PEAK))
    v = arch.detect(T, f)
    assert v.regime == "arch" and v.t_arch_s == pytest.approx(DAY + 3600.0)
    assert v.t_break_s == pytest.approx(3.5 * DAY)


def test_an_arch_that_breaks_and_forms_again_is_dated_both_times():
    # jammed from day 1 to day 2.5, flowing to day 4, jammed again to the end (the implicit SPH on
    # nares_marquis at 5.3 m/s: docs/strait.md)
    jam = (T > DAY) & (T < 2.5 * DAY) | (T >= 4 * DAY)
    v = arch.detect(T, ramp_then(T, lambda t: np.where(jam, 1e-4 * PEAK, 0.5 * PEAK)))
    assert v.regime == "arch" and v.t_arch_s == pytest.approx(DAY + 3600.0)
    assert v.t_break_s == pytest.approx(2.5 * DAY) and v.t_rearch_s == pytest.approx(4 * DAY)
    assert "arched again from 4 d" in v.reason
    # a second jam shorter than a day at the end is not a second arch
    late = (T > DAY) & (T < 2.5 * DAY) | (T >= 5.5 * DAY)
    v = arch.detect(T, ramp_then(T, lambda t: np.where(late, 1e-4 * PEAK, 0.5 * PEAK)))
    assert v.t_break_s == pytest.approx(2.5 * DAY) and v.t_rearch_s is None


def test_a_jam_shorter_than_a_day_is_not_an_arch():
    # below the threshold for 23 h only, then flowing: flow
    f = ramp_then(T, lambda t: np.where((t >= 2 * DAY) & (t < 2 * DAY + 23 * 3600.0), 0.0, 0.4 * PEAK))
    assert arch.detect(T, f).regime == "flow"
    # a flux that stays at 2 % of the peak is not below 1 %: flow
    assert arch.detect(T, ramp_then(T, lambda t: 0.02 * PEAK + 0 * t)).regime == "flow"


def test_a_jam_still_forming_at_the_end_is_undecided_not_flow():
    # flowing, then below the threshold for the last 9 h: an arch cannot be ruled out
    end = T[-1] - 9 * 3600.0
    f = ramp_then(T, lambda t: np.where(t >= end, 1e-4 * PEAK, 0.4 * PEAK))
    v = arch.detect(T, f)
    assert v.regime == "undecided" and "last 9 h" in v.reason
    # the same jam held for a whole day before the end is an arch
    f = ramp_then(T, lambda t: np.where(t > T[-1] - DAY - 3600.0, 1e-4 * PEAK, 0.4 * PEAK))
    assert arch.detect(T, f).regime == "arch"


def test_too_short_or_empty_series_are_undecided():
    short = T[T <= 0.5 * DAY]
    assert arch.detect(short, ramp_then(short, lambda t: PEAK + 0 * t)).regime == "undecided"
    # 1.5 days of flow cannot rule out an arch: undecided; the same jam is an arch only with a whole day
    mid = T[T <= 1.5 * DAY]
    assert arch.detect(mid, ramp_then(mid, lambda t: 0.5 * PEAK + 0 * t)).regime == "undecided"
    assert arch.detect(T, np.zeros_like(T)).regime == "undecided"  # nothing reached the gate
    assert arch.detect(np.array([0.0]), np.array([1.0])).regime == "undecided"


def test_a_pack_that_never_flows_is_held_from_the_start_given_the_free_drift_flux():
    # the elliptical grid's Picard on the strait: a few kg/s at its first-day peak, which the rule
    # by the peak alone calls flow (it never falls to 1 % of its own peak)
    free = 6.3e6  # kg/s
    creep = 70.0 + 5.0 * np.sin(T / DAY)
    assert arch.detect(T, creep).regime == "flow"
    v = arch.detect(T, creep, free_flux=free)
    assert v.regime == "arch" and v.t_arch_s == 0.0 and v.t_break_s is None
    assert v.threshold_kg_s == pytest.approx(0.01 * free) and "held from the start" in v.reason
    # a pack that creeps, then flows past 1 % of the free-drift flux is judged by its peak as before
    later = np.where(T < 3 * DAY, 1e4, 1.5e6)
    assert arch.detect(T, later, free_flux=free) == arch.detect(T, later)
    # a flowing pack's verdict does not move
    f = ramp_then(T, lambda t: 0.3 * PEAK + 0.0 * t)
    assert arch.detect(T, f, free_flux=free) == arch.detect(T, f)
    # nothing reached the gate: undecided still; too short to tell: undecided still
    assert arch.detect(T, np.zeros_like(T), free_flux=free).regime == "undecided"
    mid = T <= 1.5 * DAY
    assert arch.detect(T[mid], creep[mid], free_flux=free).regime == "undecided"


def test_arch_position_is_the_downstream_face_of_the_ice_at_rest():
    """Ice at rest upstream (north) of a gate at y = 0 with its face 10 km (west half) and 20 km
    (east half) north of it; moving ice downstream of the gate is not the arch."""
    gate = Gate(name="g", a=(40e3, 0.0), b=(0.0, 0.0))  # left of a -> b is south
    xs, ys = np.meshgrid(np.arange(2.5e3, 40e3, 5e3), np.arange(-50e3, 100e3, 5e3))
    x, y = xs.ravel(), ys.ravel()
    face = np.where(x < 20e3, 10e3, 20e3)
    keep = (y >= face) | (y < -20e3)
    x, y = x[keep], y[keep]
    v = np.where(y < 0, -0.2, 0.0)  # the polynya's ice drifts south
    result = SimpleNamespace(
        fields={"x": x[None], "y": y[None], "u": 0 * v[None], "v": v[None]},
        params={},
        scene=SimpleNamespace(ice=SimpleNamespace(spacing=5e3)),
    )
    where = arch.position(result, gate, -1, flow_sign=1.0)
    assert where["distance_m"] == pytest.approx(15e3)
    assert (where["distance_min_m"], where["distance_max_m"]) == (10e3, 20e3)
    assert where["strips_at_rest"] == 1.0
    flowing = SimpleNamespace(**{**result.__dict__, "fields": {**result.fields, "v": np.full_like(v, -0.2)[None]}})
    assert arch.position(flowing, gate, -1, 1.0)["distance_m"] is None


def test_a_short_real_run_of_the_strait_is_judged_from_its_gates_csv(tmp_path):
    """The coarse strait (Delta = 10 km) for two days through SPH: the summary's verdict is decided
    and is the one recomputed from gates.csv alone (peak, threshold, regime, arch time)."""
    import pandas as pd

    import scenes
    from comparisons import metrics, output, runner
    from comparisons.figures.common import QUICK

    overrides = {**QUICK["strait"], "time.t_end": 2 * DAY}
    scene = scenes.load("strait", [f"{k}={v}" for k, v in overrides.items()])
    result = runner.execute(scene, "sph")
    summary = metrics.summarize(result)
    output.write_run(result, summary, tmp_path / "run", "test")
    table = pd.read_csv(tmp_path / "run" / "gates.csv")
    table = table[table.gate == "mouth"]
    t, f = table.t_s.to_numpy(), table.mass_flux_kg_s.to_numpy()
    again = arch.detect(t, f)
    item = summary["gates"]["mouth"]
    assert item["arch_regime"] in ("arch", "flow") and item["arch_regime"] == again.regime
    assert item["arch_peak_kg_s"] == pytest.approx(np.max(np.abs(f[t <= DAY])), rel=1e-12)
    assert item["arch_threshold_kg_s"] == pytest.approx(0.01 * item["arch_peak_kg_s"])
    assert item["t_arch_s"] == again.t_arch_s
    # ice reaches the mouth and crosses it down the channel (the positive side)
    assert item["mass_through_kg"] > 0 and item["mass_flux_peak_first_day_kg_s"] > 0
