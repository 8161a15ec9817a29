"""Smoke test of ``broken-ice bench --quick``: it runs and writes one key per figure (never a time check)."""

import json
import subprocess
import sys

KEYS = (
    "sph_pairs_per_s_per_core",
    "sph_strain_pairs_per_s_per_core",
    "sph_force_pairs_per_s_per_core",
    "sph_parallel_speedup",
    "roofline_reachable_pairs_per_s",
    "roofline_strain_flops_per_pair",
    "roofline_force_bytes_per_pair",
    "sph_parallel_same_bits",
    "sph_cost_ratio_1e6_vs_1e3",
    "sph_bytes_per_particle",
    "straight_coast_wall_s",
    "straight_coast_steps",
    "sph_vs_numpy_speedup",
    "sph_vs_numpy_max_rel_diff",
    "auto_steps",
    "cfl_0005_steps",
    "auto_v_rel_diff",
    "dem_bytes_per_floe",
    "pymunk_bytes_per_floe",
    "grid_cell_steps_per_s",
    "sph_implicit_jam_speedup",
    "sph_implicit_corner_priced_speedup",
)


def test_bench_quick_writes_every_key(tmp_path):
    out = tmp_path / "bench.json"
    proc = subprocess.run(
        [sys.executable, "-m", "comparisons.cli", "bench", "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    res = json.loads(out.read_text())
    for key in KEYS:
        assert key in res, key
    assert res["sph_parallel_same_bits"] is True
    assert res["sph_vs_numpy_max_rel_diff"] < 1e-11
    # DEM against pymunk: a figure, or a note saying why it was skipped.
    assert "dem_vs_pymunk_speedup" in res or "dem_note" in res
    # the grid against SPH: a ratio, or a note saying which method missed the 1 % target
    assert "grid_vs_sph_cost_ratio" in res or "grid_note" in res
    # PySPH: absent only when the [peers] extra is not installed.
    from comparisons.baselines import pysph_peer

    if pysph_peer.available():
        assert "sph_vs_pysph_speedup" in res and res["sph_vs_pysph_max_rel_diff"] < 1e-11
    else:
        assert "sph_vs_pysph_speedup" not in res and "pysph_note" in res
    # veris: the grid's mEVP against it, absent only when the [veris] extra is not installed
    from comparisons.baselines import veris_peer

    if veris_peer.available():
        assert res["grid_vs_veris_speedup"] > 0 and res["veris_iterations"] == 100
    else:
        assert "grid_vs_veris_speedup" not in res and "veris_note" in res
    assert not [k for k in res if k.endswith("_note") and "failed" in str(res[k])]
    # every key the table lists that the run wrote holds a number or a text, never None
    assert not [k for k in res if res[k] is None], [k for k in res if res[k] is None]
