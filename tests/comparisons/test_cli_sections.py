"""Every --set is validated against its section whatever the method (docs/scenes.md#overrides)."""

import itertools
import subprocess
import sys

import pytest

import scenes
from comparisons import budget, cli, sections

METHODS = ("sph", "dem", "pymunk", "grid")


@pytest.mark.parametrize("method,other", list(itertools.permutations(METHODS, 2)))
def test_an_unknown_key_of_another_methods_section_is_refused(method, other):
    with pytest.raises(scenes.SceneError) as err:
        budget.load("straight_coast", [f"{other}.CC=0.05"], method)
    assert err.value.field == f"{other}.CC"
    text = str(err.value)
    assert "unknown key; allowed here: " + ", ".join(sorted(sections.keys(other))) in text
    assert f"this {method} run does not read [{other}]" in text


def test_the_command_line_refuses_it_with_status_2(capsys):
    assert cli.main(["run", "straight_coast", "--method", "dem", "--set", "sph.CC=0.05"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("broken-ice: error: sph.CC = 0.05") and "allowed here: C, " in err
    assert err.count("\n") == 1


def test_an_unknown_key_in_the_scene_file_of_another_method_is_refused(tmp_path):
    path = tmp_path / "typo.toml"
    text = (
        scenes.files.resources.files("scenes")
        .joinpath("data", "two_floes.toml")
        .read_text()
        .replace("[sph]\n", "[sph]\nbeta_bcc = 1.0\n")
    )
    path.write_text(text)
    with pytest.raises(scenes.SceneError, match=r"sph\.beta_bcc"):
        budget.load(str(path), [], "dem")


def test_foreign_lists_the_overrides_of_sections_the_method_does_not_read():
    sets = ["sph.C=0.05", "dem.K1=2.5e6", "time.t_end=600", "pymunk.iterations=20", "grid.dx=7000"]
    assert sections.foreign(sets, "dem") == ["sph.C=0.05", "pymunk.iterations=20", "grid.dx=7000"]
    assert sections.foreign(sets, "pymunk") == ["sph.C=0.05", "dem.K1=2.5e6", "grid.dx=7000"]


def test_run_warns_of_a_valid_key_its_method_does_not_read():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "comparisons.cli",
            "run",
            "two_floes",
            "--method",
            "dem",
            "--set",
            "sph.C=0.05",
            "--set",
            "time.t_end=600",
            "--quiet",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if "sph.C" in ln]
    assert lines == [
        ("broken-ice: warning: --set sph.C=0.05: the dem method does not read [sph], so this run ignores it")
    ]


@pytest.mark.parametrize("how", [["--grid", "sph.C=0.01,0.05"], ["--set", "sph.C=0.05"]])
def test_sweep_refuses_a_key_its_method_does_not_read(tmp_path, capsys, how):
    rc = cli.main(["sweep", "straight_coast", "--method", "dem", *how, "--cache", str(tmp_path / "cache")])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("broken-ice: error: sph.C = ")
    assert "is a key of [sph], which the dem method does not read" in err and "--method sph" in err
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").rglob("*.npz"))


def test_sweep_still_refuses_an_unknown_key_of_its_own_method(tmp_path, capsys):
    assert (
        cli.main(
            [
                "sweep",
                "straight_coast",
                "--method",
                "dem",
                "--grid",
                "dem.K11=1,2",
                "--cache",
                str(tmp_path / "cache"),
            ]
        )
        == 2
    )
    assert "dem.K11" in capsys.readouterr().err
