"""Free drift, determinism and the step contract of the SPH Simulation."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import scenes
import sph
from comparisons import metrics, runner
from tests.sph.helpers import assert_restore_continues_bit_for_bit, lone_particle


def test_free_drift_scene_reaches_analytic_balance():
    result = runner.execute(scenes.load("free_drift"), "sph")
    s = metrics.summarize(result)
    assert s["status"] == "ok" and s["drift_rel_error"] < 0.01


def _straight(hours=3, **over):
    o = [f"time.t_end={hours * 3600}"] + [f"sph.{k}={v}" for k, v in over.items()]
    return scenes.load("straight_coast", o)


def test_bit_identical_on_one_and_two_threads():
    a = runner.execute(_straight(threads=1), "sph")
    b = runner.execute(_straight(threads=2), "sph")
    for k in ("x", "y", "u", "v", "rho", "p"):
        assert np.array_equal(a.fields[k], b.fields[k]), k


def test_bit_identical_run_to_run_and_whatever_the_chunking():
    scene = _straight(hours=2)
    ref = sph.Simulation(scene)
    ref.advance(7200.0, 10**9)
    other = sph.Simulation(scene)
    rng = np.random.default_rng(0)
    while other.t < 7200.0:
        other.advance(7200.0, int(rng.integers(1, 300)))
    for k in ("x", "y", "u", "v", "rho", "p"):
        assert np.array_equal(ref.fields()[k], other.fields()[k]), k
    assert ref.steps == other.steps


def test_state_restore_continues_bit_for_bit():
    assert_restore_continues_bit_for_bit(_straight(hours=2), 7200.0, 1234)


def test_advance_lands_exactly_on_the_target():
    sim = sph.Simulation(_straight(hours=1))
    assert sim.advance(1000.0, 10**9) and sim.t == 1000.0


@pytest.mark.parametrize(
    "key,value",
    [
        ("C", -1),
        ("C", "big"),
        ("dt", "sometimes"),
        ("dt", 0),
        ("eta_max", 0),
        ("gamma", float("nan")),
        ("rho_max_over_rho0", 1.0),
        ("cutoff", 1.0),
        ("threads", -1),
        ("wall_friction", "sticky"),
        ("nonsense", 1),
    ],
)
def test_bad_numerics_are_refused_naming_the_field(key, value):
    with pytest.raises(scenes.SceneError) as err:
        sph.Simulation(scenes.load("straight_coast"), {key: value})
    assert err.value.field == f"sph.{key}"


def test_scene_without_walls_or_forcing_computes_no_such_terms():
    scene = scenes.load("two_floes")
    sim = sph.Simulation(scene)
    assert not (sim.prm.has_walls or sim.prm.has_coriolis or sim.prm.has_wind or sim.prm.has_drag)


def test_a_particle_through_the_coast_stops_the_run():
    # A soft wall (beta_bc 1e3 N/m: about 1e-4 m/s of braking over the run) cannot stop a
    # particle 100 m off the wall line moving at 4 m/s into the land: it crosses in 25 s.
    scene = lone_particle(112e3 - 100.0, 0.0, 4.0, 0.0, [[112e3, -50e3], [112e3, 50e3]])
    sim = sph.Simulation(scene, {"beta_bc": 1e3, "dt": 10.0})
    assert not sim.advance(100.0, 10**6)
    assert sim.status == "unstable"
    assert "crossed the coast" in sim.reason and "land side" in sim.reason
    assert sim.reason.startswith("step 3, t = 30 s")
    assert 112e3 < sim.x[0] < 112e3 + 100.0


_FINGERPRINT = """
import hashlib, json, sys, numba, scenes, sph
prints = []
for sets in ({"time.t_end": 14400.0}, {"time.t_end": 7200.0, "sph.stress": "implicit", "sph.C": 1.0}):
    sc = scenes.load("straight_coast", sets)
    sim = sph.Simulation(sc, sc.numerics("sph"))
    sim.advance(sc.time.t_end, 10**9)
    f = sim.fields()
    prints.append(hashlib.sha256(b"".join(f[k].tobytes() for k in ("x", "y", "u", "v", "rho"))).hexdigest())
kernels = {id(o): o for name, mod in list(sys.modules.items()) if name == "sph" or name.startswith("sph.")
           for o in vars(mod).values() if isinstance(o, numba.core.registry.CPUDispatcher) and o.stats.cache_path}
hits = sum(sum(k.stats.cache_hits.values()) for k in kernels.values())       # loaded from the cache
misses = sum(sum(k.stats.cache_misses.values()) for k in kernels.values())   # compiled here
print(json.dumps({"prints": prints, "hits": hits, "misses": misses}))
"""


@pytest.mark.first
@pytest.mark.slow
def test_freshly_compiled_and_cached_kernels_give_the_same_bits(tmp_path):
    # The first process compiles every kernel into an empty cache, the second loads them. With
    # FMA contraction allowed in the closing pass, LLVM re-optimised the fresh callee inside the
    # time loop and a few accelerations differed by an ulp from those of cached code (a fresh
    # clone then reproduced the figures only to the chaos of the straight coast). The explicit and
    # the implicit stress are both fingerprinted.
    # Compiling every kernel takes minutes. On a clean clone (CI) the suite's own cache is empty:
    # this test runs first (marker ``first``, tests/conftest.py) and its first process compiles
    # into that cache, for the rest of the suite to load. Where the cache is warm, that process
    # loaded kernels, and one compiling into an empty folder takes its place.
    def run(env):
        proc = subprocess.run(
            [sys.executable, "-c", _FINGERPRINT], env=env, capture_output=True, text=True, timeout=900
        )
        assert proc.returncode == 0, proc.stderr[-2000:]
        return json.loads(proc.stdout.strip().splitlines()[-1])

    env = dict(os.environ)
    fresh = run(env)
    if fresh["hits"]:
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
        fresh = run(env)
    cached = run(env)
    assert fresh["hits"] == 0 and fresh["misses"] > 0, fresh  # compiled, nothing loaded
    assert cached["misses"] == 0 and cached["hits"] > 0, cached  # loaded, nothing compiled
    assert fresh["prints"] == cached["prints"] and len(fresh["prints"]) == 2
