"""Each optional section of a scene behaves as docs/scenes.md says; the required ones are refused."""

import copy
import subprocess
import sys

import pytest

import scenes
from scenes.params import PHYSICS_LIMITS


def _without(name, *sections, **changes):
    data, _ = scenes.read_table(name)
    data = copy.deepcopy(data)
    for s in sections:
        data.pop(s, None)
    data.update(changes)
    return data


def test_a_scene_without_wind_is_refused_with_the_way_to_ask_for_calm_air():
    with pytest.raises(scenes.SceneError) as err:
        scenes.Scene.from_dict(_without("straight_coast", "wind"))
    assert err.value.field == "wind"
    assert "[wind] speed = 0.0" in str(err.value) and "calm air" in str(err.value)


def test_a_wind_needs_its_speed_and_unless_calm_its_direction():
    with pytest.raises(scenes.SceneError) as err:
        scenes.Scene.from_dict(_without("straight_coast", wind={"zeta_deg": 45.0}))
    assert err.value.field == "wind.speed" and "0.0 for calm air" in str(err.value)
    with pytest.raises(scenes.SceneError) as err:
        scenes.Scene.from_dict(_without("straight_coast", wind={"speed": 9.3}))
    assert err.value.field == "wind.zeta_deg"
    calm = scenes.Scene.from_dict(_without("straight_coast", wind={"speed": 0.0}))
    assert (calm.wind.speed, calm.wind.zeta_deg, calm.wind.U, calm.wind.V) == (0.0, 0.0, 0.0, 0.0)
    assert calm.notes == ()


def test_a_scene_without_physics_runs_with_the_papers_constants_and_says_which():
    s = scenes.Scene.from_dict(_without("straight_coast", "physics"))
    assert s.physics == scenes.PhysicalParams()
    assert s.physics == scenes.load("straight_coast").physics  # the shipped scene gives the paper's values
    (note,) = s.notes
    assert note.startswith("warning: the scene has no [physics] section")
    for key in PHYSICS_LIMITS:
        assert f"{key} = " in note
    assert "rho = 910 kg m^-3" in note and "C_w = 0.652 kg m^-2 s^-1" in note and "sin_phi = 0.3" in note


def test_physics_missing_some_keys_names_only_those():
    data = _without("straight_coast")
    del data["physics"]["C_w"], data["physics"]["h_ice"]
    s = scenes.Scene.from_dict(data)
    (note,) = s.notes
    assert "[physics] does not give C_w, h_ice" in note and "C_w = 0.652" in note and "h_ice = 1 m" in note
    assert "rho =" not in note


def test_a_scene_without_a_coast_drifts_in_open_water_and_says_so():
    s = scenes.Scene.from_dict(_without("straight_coast", "coast", "domain"))
    assert s.coast is None and s.coasts == ()
    assert s.notes == ("note: the scene has no coast ([coast] or [[coasts]]): the ice drifts in open water",)
    assert scenes.load("free_drift").notes == s.notes  # shipped without a coast on purpose


def test_the_quiet_defaults_leave_no_note():
    """[scene], [domain], [run], the arrays and the method sections default silently, as documented."""
    data = _without("corner_coast", "scene", "domain", "run", "probes", "boxes", "sph", "dem", "pymunk")
    s = scenes.Scene.from_dict(data, source="somewhere/my_corner.toml")
    assert s.notes == ()
    assert s.name == "my_corner" and s.description == ""
    assert s.domain == scenes.Domain()
    assert s.run == scenes.RunLimits() and s.run.max_hours == 24.0 and s.run.max_memory_gb is None
    assert s.probes == () and s.boxes == () and s.gates == ()
    assert all(s.numerics(m) == {} for m in ("sph", "dem", "pymunk", "grid"))


@pytest.mark.parametrize("section,field", [("ice", "ice"), ("time", "time")])
def test_ice_and_time_are_required(section, field):
    with pytest.raises(scenes.SceneError) as err:
        scenes.Scene.from_dict(_without("straight_coast", section))
    assert err.value.field == field and "is required" in str(err.value)


def test_every_shipped_scene_gives_every_physical_section():
    for name in scenes.available():
        s = scenes.load(name)
        assert not any(n.startswith("warning") for n in s.notes), (name, s.notes)


def test_the_command_line_says_the_notes(tmp_path):
    data, _ = scenes.read_table("straight_coast")
    path = tmp_path / "no_physics.toml"
    lines = []
    for section in ("wind", "domain", "coast", "ice", "time"):
        lines.append(f"[{section}]")
        for k, v in data[section].items():
            lines.append(f"{k} = {_toml(v)}")
    path.write_text("\n".join(lines) + "\n")
    proc = subprocess.run(
        [sys.executable, "-m", "comparisons.cli", "analytic", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "broken-ice: warning: the scene has no [physics] section" in proc.stderr
    assert "rho = 910 kg m^-3" in proc.stderr


def _toml(v):
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + " }"
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)
