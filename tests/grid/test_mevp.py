"""mEVP with the paper's Mohr-Coulomb law (grid.mevp.solve_mohr_coulomb): the straight coast's
steady state of Eqs. 39 and 41, as the Picard step reaches it (tests/grid/test_grid.py)."""

from __future__ import annotations

import scenes
from comparisons import metrics, runner


def test_mevp_carries_the_straight_coast_to_eqs_41_and_39():
    result = runner.execute(scenes.load("straight_coast", ["grid.solver=mevp"]), "grid", None)
    s = metrics.summarize(result)
    assert s["status"] == "ok"
    assert s["v_rel_error"] < 0.01  # Eq. 41 (Picard at 7 km: 0.58 %, docs/grid.md)
    assert s["p_slope_rel_error"] < 0.01  # Eq. 39
    assert result.diagnostics["solver"] == "mevp" and result.diagnostics["mevp_iterations"] == 500
