"""The implicit SPH step's operator assembled as a sparse matrix (comparisons.baselines.sph_sparse,
the alternative the bench measures) is the matrix-free operator; and the reference of the
jammed-corner figure extrapolates a converging sequence to its limit."""

import numpy as np

import scenes
import sph
from comparisons import bench
from comparisons.baselines import sph_sparse
from comparisons.jam import converged
from tests.sph.helpers import apply_operator


def test_assembled_matrix_is_the_matrix_free_operator():
    scene = scenes.load("straight_coast", ["sph.stress=implicit", "sph.C=1", "time.t_end=7200"])
    sim = sph.Simulation(scene)
    sim.advance(7200.0, 10**6)
    dt, step = bench.implicit_linearisation(sim)
    A = sph_sparse.assemble(sim, dt)
    rng = np.random.default_rng(3)
    zu, zv = rng.normal(size=sim.n), rng.normal(size=sim.n)
    apply_operator(sim, step, dt, zu, zv)
    az = A @ np.concatenate([zu, zv])
    np.testing.assert_allclose(az, np.concatenate([step["wu"], step["wv"]]), rtol=1e-9, atol=1e-12 * np.abs(az).max())
    M = sph_sparse.block_jacobi(sim)
    for i in (0, 100):  # the preconditioner inverts A's diagonal 2 x 2 blocks
        blk = A[np.ix_([i, sim.n + i], [i, sim.n + i])].toarray()
        inv = M[np.ix_([i, sim.n + i], [i, sim.n + i])].toarray()
        np.testing.assert_allclose(inv @ blk, np.eye(2), atol=1e-9)


def test_converged_extrapolates_a_geometric_sequence_and_refuses_a_diverging_one():
    # f(dt) = 1 + 0.5 dt^0.7 at dt = 4, 2, 1: the limit is 1
    f = [1 + 0.5 * d**0.7 for d in (4.0, 2.0, 1.0)]
    limit, unc, ratio = converged(f)
    assert abs(limit - 1.0) < 1e-12 and abs(ratio - 2**-0.7) < 1e-12 and abs(unc - 0.5) < 1e-12
    limit, unc, ratio = converged([1.0, 2.0, 4.0])  # growing differences: no limit claimed
    assert limit == 4.0 and unc == 2.0
