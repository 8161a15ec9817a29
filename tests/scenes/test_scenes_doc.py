"""docs/scenes.md names every key the validation accepts.

The keys are read from the validation itself: each section (and each nested table) is given an
unknown key, and the refusal lists the keys allowed there.
"""

import copy
import re
from pathlib import Path

import pytest

import scenes
from comparisons import sections

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenes.md"
BOGUS = "no_such_key_here"


def _allowed(err: scenes.SceneError) -> list[str]:
    m = re.search(r"allowed here: ([^(]*)", err.allowed)
    assert m, err.allowed
    return [k.strip() for k in m.group(1).split(",") if k.strip()]


def _refusal(scene: str, change) -> scenes.SceneError:
    data = copy.deepcopy(scenes.read_table(scene)[0])
    change(data)
    with pytest.raises(scenes.SceneError) as err:
        scenes.Scene.from_dict(data)
    assert BOGUS in err.value.field
    return err.value


def _put(*path):
    def change(data):
        node = data
        for p in path:
            node = node.setdefault(p, {}) if isinstance(p, str) else node[p]
        node[BOGUS] = 1

    return change


# (section as the doc names it, scene, where to put the unknown key)
TABLES = [
    ("[scene]", "straight_coast", _put("scene")),
    ("[physics]", "straight_coast", _put("physics")),
    ("[wind]", "straight_coast", _put("wind")),
    ("[wind] vortex", "mehlmann_box", _put("wind")),
    ("[rheology]", "mehlmann_box", _put("rheology")),
    ("[ocean] gyre", "mehlmann_box", _put("ocean")),
    ("[domain]", "straight_coast", _put("domain")),
    ("[coast]", "straight_coast", _put("coast")),
    ("[[coasts]]", "strait", _put("coasts", 0)),
    ("[ice]", "straight_coast", _put("ice")),
    ("ice.region (rectangle)", "straight_coast", _put("ice", "region")),
    ("ice.floes", "two_floes", _put("ice", "floes", 0)),
    ("[time]", "straight_coast", _put("time")),
    ("[run]", "straight_coast", _put("run")),
    ("[[probes]]", "corner_coast", _put("probes", 0)),
    ("[[boxes]]", "corner_coast", _put("boxes", 0)),
    ("[[gates]]", "strait", _put("gates", 0)),
]


def _polygon(data):
    data["ice"]["region"] = {"kind": "polygon", "points": [[0.0, 0.0], [1e5, 0.0], [0.0, 1e5]], BOGUS: 1}


def _named(key: str, text: str) -> bool:
    return f"`{key}`" in text or f"`{key} " in text or f"`[{key}" in text


def test_every_physical_key_is_in_the_doc():
    text = DOC.read_text()
    keys = {}
    for name, scene, change in TABLES + [("ice.region (polygon)", "straight_coast", _polygon)]:
        keys[name] = _allowed(_refusal(scene, change))
        assert keys[name], name
    top = _allowed(_refusal("straight_coast", lambda d: d.__setitem__(BOGUS, {})))
    missing = [f"{where}: {k}" for where, ks in keys.items() for k in ks if not _named(k, text)]
    missing += [f"section {s}" for s in top if f"[{s}]" not in text and f"[[{s}]]" not in text]
    assert not missing, f"docs/scenes.md does not name: {missing}"
    # the time section's per-method end times are named one by one
    assert all(f"`t_end_{m}`" in text for m in scenes.scene.METHOD_SECTIONS)


@pytest.mark.parametrize("method", ["sph", "dem", "pymunk", "grid"])
def test_every_method_key_is_in_the_doc(method):
    text = DOC.read_text()
    scene = scenes.load("straight_coast", [f"{method}.{BOGUS}=1"])
    with pytest.raises(scenes.SceneError) as err:
        sections.check(scene, method)
    allowed = _allowed(err.value)
    assert allowed == sorted(sections.keys(method))
    section = text[text.index(f"- `[{method}]`") :]
    section = section[: section.index("\n- ") if "\n- " in section else None]
    missing = [k for k in allowed if f"`{k}`" not in section]
    assert not missing, f"docs/scenes.md's [{method}] entry does not name: {missing}"
