"""mEVP with the paper's Mohr-Coulomb law (grid.mevp.solve_mohr_coulomb): the straight coast's
steady state of Eqs. 39 and 41, as the Picard step reaches it (tests/grid/test_grid.py); and the
elliptical kernel (grid.mevp.solve) on one and two threads."""

from __future__ import annotations

import numba
import pytest

import grid
import scenes
from comparisons import metrics, runner


def test_mevp_carries_the_straight_coast_to_eqs_41_and_39():
    result = runner.execute(scenes.load("straight_coast", ["grid.solver=mevp"]), "grid", None)
    s = metrics.summarize(result)
    assert s["status"] == "ok"
    assert s["v_rel_error"] < 0.01  # Eq. 41 (Picard at 7 km: 0.58 %, docs/grid.md)
    assert s["p_slope_rel_error"] < 0.01  # Eq. 39
    assert result.diagnostics["solver"] == "mevp" and result.diagnostics["mevp_iterations"] == 500


def test_the_scene_coast_boundary_is_the_grid_coast_law():
    """``coast.boundary = "no_slip"`` runs today's ``grid.coast_bc = "no_slip"`` bit for bit, and
    ``"free_slip"`` the Coulomb wall with mu = 0 (no tangential stress)."""
    short = ["time.t_end=7200.0"]
    a = runner.execute(scenes.load("straight_coast", short + ['coast.boundary="no_slip"']), "grid", None)
    b = runner.execute(scenes.load("straight_coast", short + ['grid.coast_bc="no_slip"']), "grid", None)
    for k in a.fields:
        assert a.fields[k].tobytes() == b.fields[k].tobytes(), k
    c = runner.execute(scenes.load("straight_coast", short + ['coast.boundary="free_slip"']), "grid", None)
    d = runner.execute(scenes.load("straight_coast", short + ["coast.mu=0.0"]), "grid", None)
    for k in c.fields:
        assert c.fields[k].tobytes() == d.fields[k].tobytes(), k


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_the_elliptical_mevp_kernel_gives_the_same_bits_on_one_and_two_threads():
    """grid.mevp.solve's loops over rows of cells run on numba's threads: each entry is written by
    its own row, so the thread count cannot change a bit (mehlmann_box at 32 km, 16 x 16 cells)."""
    runs = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        try:
            sets = ["grid.dx=32000.0", "time.t_end=600.0", "time.output_interval=600.0"]
            sim = grid.Simulation(scenes.load("mehlmann_box", sets))
            assert sim.advance(600.0, 10), sim.reason
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        assert sim.steps == 5 and sim.prm.nx == 16
        runs.append(sim)
    a, b = runs
    for k in ("h", "A", "u", "v", "s1", "s2", "s12"):
        assert getattr(a, k).tobytes() == getattr(b, k).tobytes(), k
