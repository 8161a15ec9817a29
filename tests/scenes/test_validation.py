"""Bad input is refused with one message naming the field; never with a traceback."""

import math
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import scenes

BAD = [
    ("physics.rho", -1.0),
    ("physics.rho", 0.0),
    ("physics.h_ice", 0.0),
    ("physics.h_ice", -2.0),
    ("ice.spacing", 0.0),
    ("ice.spacing", -7000.0),
    ("time.t_end", 0.0),
    ("time.t_end", -1.0),
    ("ice.concentration", 0.0),
    ("ice.concentration", 1.5),
    ("physics.C_w", math.nan),
    ("wind.speed", math.inf),
    ("physics.sin_phi", 1.0),
    ("physics.rho", True),
    ("physics.rho", "heavy"),
    ("physics.rhoo", 900.0),
    ("time.output_interval", 1e12),
]


@pytest.mark.parametrize("field,value", BAD)
def test_non_physical_values_are_refused(field, value):
    with pytest.raises(scenes.SceneError) as err:
        scenes.load("straight_coast", {field: value})
    assert err.value.field == field
    assert field in str(err.value)


def test_coast_with_one_point_is_refused():
    with pytest.raises(scenes.SceneError, match="coast.points"):
        scenes.load("corner_coast", {"coast.points": [[0.0, 0.0]]})


def test_self_crossing_coast_is_refused():
    pts = [[0.0, 0.0], [100e3, 100e3], [100e3, 0.0], [0.0, 100e3]]
    with pytest.raises(scenes.SceneError, match="crosses itself"):
        scenes.load("corner_coast", {"coast.points": pts})


def test_ice_region_over_land_is_clipped_and_refused_when_all_on_land():
    s = scenes.load("straight_coast", {"ice.region": {"kind": "rectangle", "x": [50e3, 150e3], "y": [0.0, 112e3]}})
    x = s.particle_sites()[:, 0]
    assert x.max() <= 112e3 - 3500.0 and s.n_on_land > 0 and s.n_dropped >= s.n_on_land
    with pytest.raises(scenes.SceneError, match="lies on land") as err:
        scenes.load("straight_coast", {"ice.region": {"kind": "rectangle", "x": [120e3, 150e3], "y": [0.0, 112e3]}})
    assert err.value.field == "ice.region"


def test_floe_on_land_is_refused():
    data, _ = scenes.read_table("straight_coast")
    data["ice"] = {"spacing": 7000.0, "floes": [{"x": 120e3, "y": 50e3, "diameter": 5000.0}]}
    with pytest.raises(scenes.SceneError, match="inside the coast") as err:
        scenes.Scene.from_dict(data)
    assert err.value.field == "ice.floes[0]"


def test_corner_radius_too_large_is_refused():
    with pytest.raises(scenes.SceneError, match="corner_radius"):
        scenes.load("corner_coast", {"coast.corner_radius": 200e3})


def test_unknown_section_is_refused():
    with pytest.raises(scenes.SceneError, match="unknown section"):
        scenes.load("straight_coast", ["weather.rain=1"])


def test_malformed_override_is_refused():
    with pytest.raises(scenes.SceneError, match="section.key=value"):
        scenes.load("straight_coast", ["sph.C"])


# -- property-based: any malformed value in any physical field --------------------------------

FIELDS = [
    "physics.rho",
    "physics.f",
    "physics.C_a",
    "physics.C_w",
    "physics.h_ice",
    "physics.alpha_deg",
    "physics.beta_deg",
    "physics.sin_phi",
    "wind.speed",
    "wind.zeta_deg",
    "ice.spacing",
    "ice.concentration",
    "ice.seed",
    "time.t_end",
    "time.output_interval",
    "coast.corner_radius",
    "coast.mu",
    "coast.corners",
    "coast.land",
    "domain.periodic_y",
]

junk = st.one_of(
    st.text(max_size=8),
    st.booleans(),
    st.none().map(lambda _: {"nested": 1}),
    st.lists(st.integers(), max_size=3),
    st.sampled_from([math.nan, math.inf, -math.inf]),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(field=st.sampled_from(FIELDS), value=junk)
def test_any_malformed_value_names_its_field(field, value):
    try:
        scenes.load("corner_coast" if field.startswith("coast") else "straight_coast", {field: value})
    except scenes.SceneError as err:
        assert err.field.startswith(field.split(".")[0])
        assert str(err)
    # Some junk is valid (e.g. a string "rounded" for coast.corners); then it must load.


@settings(max_examples=100, deadline=None)
@given(
    field=st.sampled_from(["physics.rho", "physics.h_ice", "ice.spacing", "time.t_end"]),
    value=st.floats(max_value=0.0, allow_nan=False),
)
def test_non_positive_sizes_always_refused(field, value):
    with pytest.raises(scenes.SceneError) as err:
        scenes.load("straight_coast", {field: value})
    assert err.value.field == field


@settings(max_examples=60, deadline=None)
@given(
    key=st.text(alphabet="abcdefghij._", min_size=1, max_size=12),
    value=st.text(alphabet="0123456789.e-[]x", max_size=6),
)
def test_random_overrides_never_raise_anything_else(key, value):
    try:
        scenes.load("straight_coast", [f"{key}={value}"])
    except scenes.SceneError as err:
        assert str(err)


@settings(max_examples=60, deadline=None)
@given(text=st.text(max_size=200))
def test_random_scene_files_are_refused_cleanly(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("scene") / "bad.toml"
    path.write_text(text)
    with pytest.raises(scenes.SceneError):
        scenes.load(str(path))


@pytest.mark.parametrize(
    "args",
    [
        ["analytic", "straight_coast", "--set", "physics.rho=-1"],
        ["analytic", "no_such_scene"],
        ["analytic", "straight_coast", "--set", "ice.concentration=2"],
        ["run", "straight_coast", "--method", "sph", "--set", "sph.C=-1"],
    ],
)
def test_cli_refuses_bad_input_with_status_2_and_no_traceback(args):
    proc = subprocess.run([sys.executable, "-m", "comparisons.cli", *args], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("broken-ice: error:")


def test_errors_survive_pickling():
    """Bad input raised in a worker process reaches the parent whole (field, value, allowed)."""
    import pickle

    from comparisons import cache, runner

    for err in (
        scenes.SceneError("physics.rho", -1.0, "must be > 0", source="a.toml"),
        scenes.ResourceError("run.max_hours", 30.0, "the run needs about 40 h"),
        runner.CheckpointError("x/checkpoint.npz", "checkpoint", "is corrupt"),
        cache.CacheError("x", "cache entry", "is corrupt"),
    ):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err)
        assert (back.field, back.value, back.allowed) == (err.field, err.value, err.allowed)
