"""The DEM's straight coast ends steady at its own end time (issue 17)."""

import json

import pytest

from tests.helpers import run_cli


@pytest.mark.slow
def test_dem_straight_coast_ends_steady():
    # At the paper's stiffness, for which the scene's 12 days were chosen. At dem.K1 = "auto" (the
    # default since issue 29) the shipped seed's stick-slip pack does not meet the steady rule in
    # 12 days (docs/dem.md, the stiffness study: steady at 30x, not at 100x).
    proc = run_cli(
        "run", "straight_coast", "--method", "dem", "--set", "dem.K1=2.5e5", "--json", "--quiet", timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    s = json.loads(proc.stdout)
    assert s["t_end_s"] == 12 * 86400.0
    assert s["steady"] is True
    assert abs(s["u_mean"]) < 0.01
