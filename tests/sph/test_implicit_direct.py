"""The implicit step with the direct solve (``sph.linear_solver = "direct"``, ``sph.implicit_direct``).

The assembled operator is the matrix-free one for both laws, with walls and periodic images; with
the ellipse, the step converges to ``implicit_tol`` on a jammed pack where block-Jacobi GMRES
stalls; the solver's default follows the law; the result does not depend on the thread count.
"""

import numba
import numpy as np
import pytest

import scenes
import sph
from comparisons.bench.sph import implicit_linearisation
from sph import implicit_direct
from sph import implicit_operator as op
from tests.sph.helpers import apply_operator, scene_from
from tests.sph.test_elliptical import ELLIPTICAL, QUADRATIC


def _pack(rheology):
    """A disordered pack against the straight coast (periodic in y, a wall at the east), implicit:
    plastic, capped and pressed particles, some in contact with the wall."""
    changes = {"sph.stress": "implicit", "time.t_end": 3600.0}
    if rheology == "elliptical":
        changes |= ELLIPTICAL | QUADRATIC
    return sph.solver.disordered(scene_from("straight_coast", changes), seed=3)


@pytest.mark.parametrize("rheology", ["mohr_coulomb", "elliptical"])
def test_the_assembled_operator_is_the_matrix_free_operator(rheology):
    sim = _pack(rheology)
    assert sim.prm.periodic and sim.prm.has_walls
    assert np.any(sim.nl_img != 0)  # periodic images among the neighbours
    dt, step = implicit_linearisation(sim)
    assert np.ptp(sim.co[op.B11]) > 0  # walls (and drag) make the local blocks differ
    A = implicit_direct.assemble(sim, dt)
    rng = np.random.default_rng(5)
    for _ in range(3):
        zu, zv = rng.normal(size=sim.n), rng.normal(size=sim.n)
        au, av = apply_operator(sim, step, dt, zu, zv)
        z = np.empty(2 * sim.n)
        z[0::2], z[1::2] = zu, zv
        ref = np.empty(2 * sim.n)
        ref[0::2], ref[1::2] = au, av
        az = A @ z
        assert np.abs(az - ref).max() <= 1e-12 * np.abs(ref).max()


def _jammed(linear_solver):
    """The straight coast from rest with the ellipse (quadratic drag, the law's max
    regularisation), one implicit step of 600 s: the pack rigid against the coast."""
    sets = {
        **ELLIPTICAL,
        **QUADRATIC,
        "sph.stress": "implicit",
        "sph.linear_solver": linear_solver,
        "sph.dt": 600.0,
        "sph.implicit_max_iter": 60,
        "time.t_end": 600.0,
        "time.output_interval": 600.0,
    }
    return sph.Simulation(scene_from("straight_coast", sets))


def test_the_direct_solve_converges_on_a_jammed_pack_where_gmres_stalls():
    gm = _jammed("gmres")
    assert not gm.advance(600.0, 10)
    assert "did not converge" in gm.reason and "60 linearisations" in gm.reason
    direct = _jammed("direct")
    assert direct.advance(600.0, 10), direct.reason
    d = direct.diagnostics()
    assert d["implicit_residual_max_m_s"] <= direct.num.implicit_tol
    assert d["implicit_iterations_max"] <= 60 and d["implicit_krylov_max"] == 0
    f = direct.fields()
    assert np.all(f["h"] > 0) and np.all(f["A"] <= 1.0)


def test_a_direct_solve_that_does_not_converge_stops_the_run_with_its_residual():
    sim = sph.Simulation(
        scene_from(
            "straight_coast",
            {
                **ELLIPTICAL,
                **QUADRATIC,
                "sph.stress": "implicit",
                "sph.dt": 600.0,
                "sph.implicit_max_iter": 1,
                "time.t_end": 600.0,
                "time.output_interval": 600.0,
            },
        )
    )
    assert sim.num.linear_solver == "frozen_lu"
    assert not sim.advance(600.0, 10)
    assert sim.reason.startswith("step 1, t = 0 s")
    assert "did not converge" in sim.reason and "after 1 linearisations" in sim.reason


def test_the_default_linear_solver_follows_the_law():
    mc = sph.numerics.SPHNumerics.from_scene(scenes.load("straight_coast", ["sph.stress=implicit"]))
    ell_scene = scene_from("straight_coast", {**ELLIPTICAL, "sph.stress": "implicit"})
    ell = sph.numerics.SPHNumerics.from_scene(ell_scene)
    explicit = sph.numerics.SPHNumerics.from_scene(scenes.load("straight_coast"))
    assert (mc.linear_solver, ell.linear_solver, explicit.linear_solver) == ("gmres", "frozen_lu", None)
    assert "linear_solver" not in explicit.to_dict()


def test_the_direct_solve_gives_the_same_bits_on_one_and_two_threads():
    runs = []
    for k in (1, 2):
        sim = _jammed("direct")
        sim.loop_threads = k
        sim.advance(600.0, 10)
        runs.append(sim)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for key in ("x", "y", "u", "v", "rho", "h"):
        assert np.array_equal(runs[0].fields()[key], runs[1].fields()[key]), key


def _frozen_run(**sets):
    """The straight coast with the ellipse from rest, three implicit steps of 600 s."""
    base = {
        **ELLIPTICAL,
        **QUADRATIC,
        "sph.stress": "implicit",
        "sph.dt": 600.0,
        "time.t_end": 1800.0,
        "time.output_interval": 600.0,
    }
    return sph.Simulation(scene_from("straight_coast", base | sets))


def test_the_kept_factorisation_converges_to_the_direct_solves_answer_with_fewer_factorisations(monkeypatch):
    """Each correction's GMRES on the kept factor, or a fresh factorisation when it fails, converges
    the step to the same tolerance as factorising every correction: the two runs agree to the
    tolerance of the nonlinear solve (1e-6 m/s on a drift of 0.03 m/s)."""
    made = {"direct": 0, "frozen_lu": 0}
    real = implicit_direct.splu

    def counting(solver):
        def splu(*a, **kw):
            made[solver] += 1
            return real(*a, **kw)

        return splu

    runs = {}
    for solver in ("direct", "frozen_lu"):
        monkeypatch.setattr(implicit_direct, "splu", counting(solver))
        sim = _frozen_run(**{"sph.linear_solver": solver})
        assert sim.advance(1800.0, 10), sim.reason
        runs[solver] = sim
    d, f = runs["direct"], runs["frozen_lu"]
    assert f.diagnostics()["implicit_residual_max_m_s"] <= f.num.implicit_tol
    assert f.diagnostics()["implicit_krylov_max"] > 0  # some corrections were GMRES's
    assert made["frozen_lu"] < made["direct"]
    drift = np.abs(d.fields()["v"]).max()
    for key in ("u", "v"):
        assert np.abs(f.fields()[key] - d.fields()[key]).max() <= 20 * d.num.implicit_tol, key
    assert drift > 100 * d.num.implicit_tol


def test_the_kept_factorisation_resumes_bit_for_bit():
    """A run restored from a checkpoint taken between two advance calls repeats the uninterrupted
    run, which kept its factorisation across the calls: the restored one makes the same factor
    again from the recipe in the state (a fresh factorisation at the restored state would give
    other bits)."""
    whole = _frozen_run()
    assert whole.num.linear_solver == "frozen_lu"
    assert whole.advance(600.0, 10) and whole.advance(1800.0, 10)
    first = _frozen_run()
    assert first.advance(600.0, 10)
    resumed = _frozen_run()
    resumed.restore(first.state())
    assert resumed.advance(1800.0, 10)
    for key in ("x", "y", "u", "v", "rho", "h"):
        assert np.array_equal(whole.fields()[key], resumed.fields()[key]), key


def test_the_kept_factorisation_is_made_again_from_its_recipe_to_the_same_bits():
    """The recipe in the run's state (positions, volumes, linearisation, step, sort) gives the
    factor the run holds: both solve a right-hand side to the same bits. A recipe of another
    sort is not used (the particles' order changed under it)."""
    sim = _frozen_run()
    assert sim.advance(1200.0, 10), sim.reason
    held = sim.frozen_lu
    assert held is not None and sim.lu_meta[1] == int(sim.ist[1])
    r = np.random.default_rng(3).standard_normal(2 * sim.n)
    sim.frozen_lu = None
    implicit_direct.recall(sim)
    assert np.array_equal(sim.frozen_lu.solve(r), held.solve(r))
    sim.frozen_lu = None
    sim.ist[1] += 1
    implicit_direct.recall(sim)
    assert sim.frozen_lu is None


def _short_of_corrections(dt, linear_solver="direct"):
    """The jammed straight coast to 600 s with 10 corrections a step: its first step of 600 s
    from rest needs 53 (above), one of 300 s needs 4."""
    sets = {
        **ELLIPTICAL,
        **QUADRATIC,
        "sph.stress": "implicit",
        "sph.linear_solver": linear_solver,
        "sph.dt": dt,
        "sph.implicit_max_iter": 10,
        "time.t_end": 600.0,
        "time.output_interval": 600.0,
    }
    return sph.Simulation(scene_from("straight_coast", sets))


def test_a_step_that_does_not_converge_is_taken_again_at_half_its_length(monkeypatch):
    """The failed 600 s step leaves nothing behind: the run then takes two steps of 300 s, the
    same bits as a run planned at 300 s (with the direct solve, which keeps no factor between
    corrections). With the kept factor the run gets through too (its 300 s attempt, preconditioned
    by the failed 600 s attempt's factor, may itself need halving: another sequence of steps).
    Without the retry the run stops at its first step."""
    retried, halves = _short_of_corrections(600.0), _short_of_corrections(300.0)
    assert retried.advance(600.0, 10), retried.reason
    assert halves.advance(600.0, 10), halves.reason
    assert retried.diagnostics()["implicit_steps_retried"] == 1
    assert halves.diagnostics()["implicit_steps_retried"] == 0
    assert retried.steps == halves.steps == 2
    for key in ("x", "y", "u", "v", "rho", "h"):
        assert np.array_equal(retried.fields()[key], halves.fields()[key]), key
    kept = _short_of_corrections(600.0, "frozen_lu")
    assert kept.advance(600.0, 10), kept.reason
    d = kept.diagnostics()
    assert d["implicit_steps_retried"] >= 1 and d["implicit_residual_max_m_s"] <= kept.num.implicit_tol
    monkeypatch.setattr(implicit_direct, "RETRY_HALVINGS", 0)
    once = _short_of_corrections(600.0)
    assert not once.advance(600.0, 10)
    assert once.reason.startswith("step 1, t = 0 s (0 h) to 600 s, dt = 600 s") and "did not converge" in once.reason
