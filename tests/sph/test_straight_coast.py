"""The straight coast (Section 6.1, Figs. 5-8) against Eqs. 39 and 41, and the run contract."""

import json

import numpy as np
import pytest

import scenes
from comparisons import metrics, runner
from tests.helpers import run_cli


def _run(overrides, method="sph"):
    scene = scenes.load("straight_coast", overrides)
    result = runner.execute(scene, method)
    return result, metrics.summarize(result)


@pytest.fixture(scope="module")
def paper_run():
    """C = 0.01 for 20 h: the paper's converged step."""
    return _run(["sph.C=0.01"])


@pytest.mark.slow
def test_profile_at_C_001_matches_eqs_39_41(paper_run):
    result, s = paper_run
    assert s["status"] == "ok"
    assert s["n_particles"] == 256 and s["t_end_s"] == 72000.0
    assert s["v_rel_error"] <= 0.02
    assert s["p_slope_rel_error"] <= 0.05
    # Steady: the ice no longer moves towards the coast.
    assert abs(s["u_mean"]) < 1e-3 * s["v_analytic"] * 10
    # The density varies by 1-5 % as the EOS was chosen to give.
    assert 0.005 < s["rho_compression_max"] < 0.05


@pytest.mark.slow
def test_step_matches_the_papers_mapping(paper_run):
    """dt = 220 C s at Delta = 7 km (erratum 4) within 15 %, over the whole run."""
    result, s = paper_run
    assert s["dt_min_s"] == pytest.approx(220 * 0.01, rel=0.15)
    assert s["dt_max_s"] == pytest.approx(220 * 0.01, rel=0.15)


@pytest.mark.slow
def test_no_particle_reaches_the_wall_line(paper_run):
    result, s = paper_run
    assert s["min_coast_gap_seen_m"] > 0.9 * 3500.0


@pytest.mark.slow
def test_ten_times_stiffer_wall_moves_v_mean_by_less_than_one_percent():
    """Fig. 8: once beta_bc is large enough the profile does not depend on it (C = 0.03, 16 h)."""
    base = ["sph.C=0.03", "time.t_end=57600"]
    _, a = _run(base + ["sph.beta_bc_star=1.0"])
    _, b = _run(base + ["sph.beta_bc_star=10.0"])
    assert a["status"] == b["status"] == "ok"
    assert abs(a["v_mean"] - b["v_mean"]) / a["v_mean"] < 0.01


@pytest.mark.slow
def test_auto_step_reaches_the_C_0005_profile_in_five_times_fewer_steps():
    _, fine = _run(["sph.C=0.005"])
    _, auto = _run(["sph.dt=auto"])
    assert auto["status"] == "ok"
    assert abs(auto["v_mean"] - fine["v_mean"]) / fine["v_mean"] < 0.01
    assert auto["steps"] * 5 <= fine["steps"]


def _cli_run(out, setting):
    """``broken-ice run straight_coast --method sph --set SETTING --json --quiet --out OUT``."""
    return run_cli("run", "straight_coast", "--method", "sph", "--set", setting, "--json", "--quiet", "--out", str(out))


def test_unstable_run_stops_with_reason_and_keeps_outputs(tmp_path):
    out = tmp_path / "c2"
    proc = _cli_run(out, "sph.C=2")
    assert proc.returncode == 3, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["status"] == "unstable"
    assert "step" in summary["reason"] and "t =" in summary["reason"] and "dt =" in summary["reason"]
    snaps = np.load(out / "snapshots.npz")
    assert len(snaps["t"]) >= 2  # the outputs before the blow-up are kept
    assert np.all(np.isfinite(snaps["x"]))
    assert json.loads((out / "run.json").read_text())["status"] == "unstable"


def test_output_files_hold_the_contract(tmp_path):
    out = tmp_path / "short"
    proc = _cli_run(out, "time.t_end=7200")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    for key in (
        "status",
        "reason",
        "steps",
        "dt_s",
        "wall_time_s",
        "t_end_s",
        "v_mean",
        "v_analytic",
        "v_rel_error",
        "v_dispersion",
        "p_wall",
        "p_wall_analytic",
        "p_slope",
        "p_slope_analytic",
        "p_slope_rel_error",
        "p_rel_error",
        "rho_max_ratio",
    ):
        assert key in summary, key
    assert json.loads((out / "summary.json").read_text()) == summary
    params = json.loads((out / "params.json").read_text())
    assert params["numerics"]["C"] == 0.01 and params["scene"]["physics"]["rho"] == 910.0
    snaps = np.load(out / "snapshots.npz")
    assert snaps["t"].shape == (3,)
    for k in ("x", "y", "u", "v", "rho", "p"):
        assert snaps[k].shape == (3, 256)
    # Column j is the same particle: at t = 0 the lattice in the scene's order.
    assert np.array_equal(
        np.column_stack([snaps["x"][0], snaps["y"][0]]), scenes.load("straight_coast").particle_sites()
    )
    # The summary can be recomputed from the files alone.
    v_last = snaps["v"][-1]
    x_last = snaps["x"][-1]
    edge = x_last.min() - 3500.0
    interior = (x_last - edge > 7000.0) & (112e3 - x_last > 7000.0)
    assert summary["v_mean"] == pytest.approx(v_last[interior].mean(), rel=1e-12)


@pytest.mark.parametrize("C", [1.0, 2.0])
@pytest.mark.parametrize("eta_max", [5e9, 1e11, 1e12])
def test_every_unstable_cell_of_the_stability_map_stops_itself(C, eta_max):
    """The failing cells of the stability map: each stops with status unstable and a reason,
    keeps finite outputs, and never reports ok with NaN inside."""
    result, s = _run([f"sph.C={C}", f"sph.eta_max={eta_max}"])
    assert s["status"] == "unstable" and result.status == "unstable"
    assert s["reason"].startswith("step ") and "t = " in s["reason"] and "dt = " in s["reason"]
    assert s["steps"] < 10_000
    for k in ("x", "y", "u", "v", "rho", "p"):
        assert np.all(np.isfinite(result.fields[k])), k
