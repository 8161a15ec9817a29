"""The DEM's straight coast ends steady at its own end time (issue 17)."""

import json

import pytest

from tests.helpers import run_cli


@pytest.mark.slow
def test_dem_straight_coast_ends_steady():
    proc = run_cli("run", "straight_coast", "--method", "dem", "--json", "--quiet", timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    s = json.loads(proc.stdout)
    assert s["t_end_s"] == 12 * 86400.0
    assert s["steady"] is True
    assert abs(s["u_mean"]) < 0.01
