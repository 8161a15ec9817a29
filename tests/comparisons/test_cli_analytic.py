import json
import subprocess
import sys

import pytest

import scenes
from comparisons.cli import analytic_summary, build_parser, main


def test_analytic_json_has_the_contract_keys(capsys):
    assert main(["analytic", "straight_coast", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("v_analytic", "dpdx", "p_wall", "free_drift_u", "free_drift_v"):
        assert isinstance(out[key], float)
    assert out["p_wall"] == pytest.approx(out["dpdx"] * 112e3)


def test_analytic_override_changes_the_answer(capsys):
    main(["analytic", "straight_coast", "--json", "--set", "wind.speed=4.65"])
    half = json.loads(capsys.readouterr().out)
    main(["analytic", "straight_coast", "--json"])
    full = json.loads(capsys.readouterr().out)
    assert half["v_analytic"] == pytest.approx(full["v_analytic"] / 2)


def test_eos_reproduces_the_papers_step_mapping():
    """dt = 220 C s at Delta = 7 km (erratum 4), within 15 %, at rest and at the wall pressure."""
    out = analytic_summary(scenes.load("straight_coast"))
    assert out["dt_per_C_rest_s"] == pytest.approx(220, rel=0.15)
    assert out["dt_per_C_wall_s"] == pytest.approx(220, rel=0.15)
    assert 1.005 < out["rho_wall_over_rho0"] < 1.05  # small density variations


@pytest.mark.parametrize("command", [[], ["analytic"], ["run"], ["scenes"], ["figures"]])
def test_every_command_explains_itself(command):
    proc = subprocess.run([sys.executable, "-m", "comparisons.cli", *command, "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "usage:" in proc.stdout


def test_parser_lists_methods():
    text = build_parser().format_help()
    assert "run" in text and "analytic" in text


def test_no_coast_no_straight_coast_results(capsys):
    assert main(["analytic", "free_drift", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["coast"] is None
    for key in (
        "v_analytic",
        "p_wall",
        "width_m",
        "analytic_applicable",
        "dt_cfl_wall_s",
        "straight_coast_segments",
    ):
        assert key not in out, key
    assert out["free_drift_speed"] > 0 and out["dt_cfl_rest_s"] > 0


def test_the_corner_says_which_segment_each_straight_coast_result_stands_for():
    out = analytic_summary(scenes.load("corner_coast"))
    assert out["coast"] == "segments" and "v_analytic" not in out
    segs = {s["segment"]: s for s in out["straight_coast_segments"]}
    # The east coast x = 142 km (land east) and the north coast y = 298.2 km (land north); the
    # coast north of the convex corner has no ice beside it at t = 0.
    assert sorted(segs) == [0, 1]
    east, north = segs[0], segs[1]
    assert east["from_m"][0] == east["to_m"][0] == 142e3 and east["coast_normal_deg"] == 0.0
    assert east["width_m"] == pytest.approx(142e3) and north["width_m"] == pytest.approx(298.2e3)
    assert north["coast_normal_deg"] == pytest.approx(90.0)
    assert east["analytic_applicable"] and east["p_wall"] == pytest.approx(east["dpdx"] * 142e3)
    # The wall limits use the applicable segment's pressure.
    assert out["rho_wall_over_rho0"] > 1.0
