"""Every registered method keeps the contract of :class:`comparisons.methods.Simulation`.

Parametrised over the one list of methods (:data:`scenes.methods.METHODS`), so a new method
falls under these tests by registering there. Each runs a short free drift (wind, water drag
and Coriolis on, four outputs after the first): the output contract, a checkpointed run
interrupted and resumed bit for bit, bad numerics refused naming the field, and the resource
estimate present and sane.
"""

import inspect
import math
import signal

import numpy as np
import pytest

import scenes
from comparisons import budget, formats, runner
from comparisons.fingerprint import ROUNDED
from comparisons.methods import Simulation, simulation_class
from scenes.methods import METHODS

SCENE, OVERRIDES = "free_drift", ["time.t_end=7200"]
ATTRIBUTES = ("method", "params", "n", "t", "steps", "status", "reason")
CALLS = ("advance", "fields", "state", "restore", "diagnostics")
#: what every method's fields hold (``area`` once per particle, the rest at every output)
REQUIRED = ("x", "y", "u", "v")


@pytest.fixture(scope="module")
def scene():
    return scenes.load(SCENE, OVERRIDES)


@pytest.fixture(scope="module")
def runs(scene):
    """One uninterrupted run per method, shared by the tests below."""
    return {}


def _run(runs, scene, method):
    if method not in runs:
        runs[method] = runner.execute(scene, method)
    return runs[method]


def _estimate_of(method):
    """The method's own ``Simulation.estimate`` (a class without one fails here)."""
    return simulation_class(method).estimate


def test_the_protocol_names_what_the_registry_checks():
    members = set(Simulation.__annotations__) | {n for n, _ in inspect.getmembers(Simulation, inspect.isfunction)}
    assert set(ATTRIBUTES) <= members and set(CALLS) <= members and "estimate" in members
    assert set(scenes.scene.METHOD_SECTIONS) == set(METHODS)


@pytest.mark.parametrize("method", sorted(METHODS))
def test_interface(scene, method):
    cls = simulation_class(method)
    assert cls.method == method
    sim = cls(scene, scene.numerics(method))
    for name in ATTRIBUTES:
        assert hasattr(sim, name), name
    for name in CALLS:
        assert callable(getattr(sim, name)), name
    assert sim.t == 0.0 and sim.steps == 0 and sim.status == "ok" and sim.reason == ""
    assert isinstance(sim.n, int) and sim.n > 0
    assert isinstance(sim.params, dict)
    assert isinstance(sim.diagnostics(), dict)


@pytest.mark.parametrize("method", sorted(METHODS))
def test_outputs_are_per_particle_arrays_in_si_units(scene, runs, method):
    result = _run(runs, scene, method)
    times = scene.for_method(method).time.output_times()
    assert result.status == "ok", result.reason
    assert np.array_equal(result.t, times)
    n = result.n
    assert n > 0 and result.area.shape == (n,) and np.all(result.area > 0)
    assert set(REQUIRED) <= set(result.fields)
    for name, values in result.fields.items():
        assert name in runner.SNAPSHOT_FIELDS and name in formats.VARIABLES, name  # a documented SI field
        assert values.shape == (len(times), n) and values.dtype == np.float64, name
        assert np.all(np.isfinite(values)), name
    moved = np.hypot(result.fields["u"][-1], result.fields["v"][-1])
    assert np.all(moved < 5.0)  # m/s: SI, not km or cm


class _StopAfter:
    """A progress callback that sends SIGINT after its first call, as Ctrl-C would mid-run."""

    def __init__(self):
        self.calls = 0

    def __call__(self, t, t_end, steps):
        self.calls += 1
        if self.calls == 1:
            signal.raise_signal(signal.SIGINT)


def _same(method, a, b):
    assert a.keys() == b.keys()
    for k in a:
        if k in ROUNDED.get(method, ()):  # a field the method does not reproduce run to run
            np.testing.assert_allclose(a[k], b[k], rtol=1e-9, err_msg=k)
        else:
            assert np.array_equal(a[k], b[k]), k


@pytest.mark.parametrize("method", sorted(METHODS))
def test_a_checkpointed_run_interrupted_and_resumed_ends_bit_for_bit(scene, runs, method, tmp_path):
    whole = _run(runs, scene, method)
    with pytest.raises(runner.Interrupted) as stop:
        runner.execute(scene, method, checkpoint_dir=tmp_path, progress=_StopAfter())
    assert stop.value.checkpoint == tmp_path / runner.CHECKPOINT_NAME and stop.value.checkpoint.exists()
    with np.load(stop.value.checkpoint) as saved:  # stopped part of the way, with outputs still to come
        assert 0 < len([k for k in saved.files if k.startswith("out") and k.endswith("__x")]) < len(whole.t)
    resumed = runner.execute(scene, method, checkpoint_dir=tmp_path, resume=True)
    assert (resumed.status, resumed.steps) == (whole.status, whole.steps)
    assert np.array_equal(resumed.t, whole.t)
    _same(method, resumed.fields, whole.fields)
    assert np.array_equal(resumed.area, whole.area)


@pytest.mark.parametrize("method", sorted(METHODS))
@pytest.mark.parametrize("bad, key", [({"no_such_key": 1.0}, "no_such_key"), ({"max_speed": -1.0}, "max_speed")])
def test_bad_numerics_are_refused_naming_the_field(scene, method, bad, key):
    numerics = {**scene.numerics(method), **bad}
    for build in (
        lambda: simulation_class(method)(scene, numerics),
        lambda: _estimate_of(method)(scene.for_method(method), numerics),
        lambda: runner.execute(scene, method, numerics),
    ):
        with pytest.raises(scenes.SceneError) as err:
            build()
        assert err.value.field == f"{method}.{key}"


@pytest.mark.parametrize("method", sorted(METHODS))
def test_the_estimate_is_present_and_sane(scene, runs, method):
    result = _run(runs, scene, method)
    est = _estimate_of(method)(scene.for_method(method), scene.numerics(method))
    assert isinstance(est["count"], int) and est["count"] > 0
    assert isinstance(est["what"], str) and est["what"].endswith("s")  # plural
    assert est.get("recorded", est["count"]) == result.n  # counted, not guessed, for a rectangle of ice
    assert math.isfinite(est["bytes"]) and est["bytes"] > 0
    if est.get("steps") is not None:  # an estimate, meant to tell minutes from days
        assert result.steps / 10 <= est["steps"] <= 10 * result.steps
    if est.get("seconds") is not None:
        assert math.isfinite(est["seconds"]) and est["seconds"] >= 0
    assert isinstance(est.get("lengths", {}), dict)
    demand = budget.estimate(scene, method)
    assert demand.who == method and demand.bytes >= est["bytes"]
