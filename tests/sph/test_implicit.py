"""The implicit step (``sph.stress = "implicit"``, ``sph.implicit``).

Its linearisation is the derivative of its residual and its preconditioner the diagonal of that
linearisation (finite differences); it reaches the steady states the explicit scheme and the
analytic solutions give (free drift, Coulomb friction at a wall, the straight coast of Eq. 41);
and it keeps the explicit scheme's guarantees: the same bits on one and two threads and across
checkpoints, a clear stop when a solve does not converge, bad numerics refused by name.
"""

import numba
import numpy as np
import pytest

import scenes
import sph
from comparisons import metrics, runner
from comparisons.bench.sph import by_name, work_vectors
from sph import implicit as I
from sph import implicit_operator as op
from sph import stepping
from tests.sph.helpers import apply_operator, assert_restore_continues_bit_for_bit
from tests.sph.test_kernels_parallel import _patch, _shake


def _straight(hours, **over):
    sets = [f"time.t_end={hours * 3600}", "sph.stress=implicit"] + [f"sph.{k}={v}" for k, v in over.items()]
    return scenes.load("straight_coast", sets)


class _Step:
    """The pieces of one implicit step on a simulation's current state, called from Python."""

    def __init__(self, sim, dt):
        self.s, self.dt = sim, dt
        self.w = w = work_vectors(sim)
        op.kernel_gradients(sim.x, sim.y, sim.nl_start, sim.nl, sim.nl_img, sim.prm, sim.nl_g)
        I.start_step(sim.rho, sim.prm.mass, sim.vol, sim.u, sim.v, w["un"], w["vn"], w["up"], w["vp"])

    def residual(self, u, v):
        """The step's residual at w = (u, v) (which becomes the linearisation point)."""
        by_name(I.evaluate_residual, self.w, self.s, u=u, v=v, dt=self.dt)
        return self.w["ru"].copy(), self.w["rv"].copy()

    def operator(self, zu, zv):
        """``A z`` at the last linearisation point."""
        zu, zv = np.ascontiguousarray(zu), np.ascontiguousarray(zv)
        au, av = apply_operator(self.s, self.w, self.dt, zu, zv)
        return au.copy(), av.copy()


def _compressed_state(hours=3.0, C=1.0):
    """The straight coast part-way to its steady state: compressed, plastic and capped particles,
    the wall column sliding."""
    sim = sph.Simulation(_straight(hours, C=C))
    sim.advance(hours * 3600, 10**6)
    assert sim.status == "ok", sim.reason
    return sim, float(stepping.cfl_step(sim.rho, sim.u, sim.v, sim.prm, sim.num.C))


def test_the_linearisation_is_the_derivative_of_the_residual():
    sim, dt = _compressed_state()
    st = _Step(sim, dt)
    w = (sim.u.copy(), sim.v.copy())
    r0 = st.residual(*w)
    assert np.max(sim.co[op.PK]) > 0 and np.any((sim.co[op.PK] > 0) & (sim.co[op.ETA] < sim.num.eta_max))
    rng = np.random.default_rng(1)
    zu, zv = rng.normal(size=sim.n), rng.normal(size=sim.n)
    az = st.operator(zu, zv)
    errors = []
    for eps in (1e-6, 1e-7):  # m/s: far below the flow's scales, above round-off
        r1 = st.residual(w[0] + eps * zu, w[1] + eps * zv)
        st.residual(*w)  # back to the linearisation point
        fd = np.concatenate([(r0[0] - r1[0]) / eps, (r0[1] - r1[1]) / eps])  # R(w) - R(w + eps z) = eps A z
        errors.append(np.linalg.norm(fd - np.concatenate(az)) / np.linalg.norm(fd))
    # First order in eps away from kinks; the plastic/capped switch of a few particles may sit
    # inside the perturbation, so ask for agreement to 1e-3 at the smaller eps.
    assert min(errors) < 1e-3, errors


def test_the_preconditioner_inverts_the_operators_diagonal_blocks():
    sim, dt = _compressed_state()
    st = _Step(sim, dt)
    st.residual(sim.u.copy(), sim.v.copy())
    op.diagonal_blocks(sim.x, sim.y, sim.vol, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, dt, sim.co)
    for i in (0, sim.n // 3, sim.n - 1, int(np.argmax(sim.co[op.PK]))):
        block = np.zeros((2, 2))
        for a in range(2):
            z = [np.zeros(sim.n), np.zeros(sim.n)]
            z[a][i] = 1.0
            au, av = st.operator(*z)
            block[:, a] = au[i], av[i]
        inverse = np.array([[sim.co[op.M11, i], sim.co[op.M12, i]], [sim.co[op.M21, i], sim.co[op.M22, i]]])
        np.testing.assert_allclose(inverse @ block, np.eye(2), atol=1e-9)


def test_free_drift_is_the_analytic_balance_at_any_step():
    import analytic

    scene = scenes.load("free_drift", ["sph.stress=implicit", "sph.C=5"])
    result = runner.execute(scene, "sph")
    s = metrics.summarize(result)
    assert s["status"] == "ok"
    # Uniform motion has no stress: each step is a 2 x 2 backward-Euler solve whose fixed point
    # is the balance of Eqs. 4-5, reached to the solver tolerance (the transient has decayed
    # by exp(-24 h / 20 min)).
    u, v = analytic.free_drift_velocity(scene.physics, scene.wind)
    assert abs(s["u_mean"] - u) < 1e-5 and abs(s["v_mean"] - v) < 1e-5


def _wall_scene(normal, tangential):
    """One particle pressed against a north-south wall at x = 112 km by a constant wind of
    ``normal`` and ``tangential`` m s^-2 per unit mass (drag and wind unturned, no Coriolis)."""
    rho, h, speed = 910.0, 1.0, 9.3
    tau = rho * h * np.hypot(normal, tangential)  # N m^-2 the wind must exert (Eq. 2: C_a V_a)
    zeta = np.degrees(np.arctan2(tangential, normal))
    data = {
        "physics": {
            "rho": rho,
            "f": 0.0,
            "C_a": tau / speed,
            "C_w": 0.652,
            "h_ice": h,
            "alpha_deg": 0.0,
            "beta_deg": 0.0,
            "sin_phi": 0.3,
        },
        "wind": {"speed": speed, "zeta_deg": float(zeta)},
        "coast": {"points": [[112e3, -500e3], [112e3, 500e3]], "mu": 0.3},
        "ice": {"spacing": 7000.0, "floes": [{"x": 112e3 - 3500.0, "y": 0.0, "diameter": 7000.0}]},
        "time": {"t_end": 4 * 86400.0, "output_interval": 86400.0},
        "sph": {"beta_bc": 6.5e6, "stress": "implicit", "dt": 600.0},
    }
    return scenes.Scene.from_dict(data)


@pytest.mark.parametrize("ratio", [0.5, 2.0])
def test_a_particle_pushed_along_a_wall_sticks_or_slides_as_coulomb_says(ratio):
    # Normal push N and tangential push T (per unit mass): friction can hold mu N. With T below
    # it the particle must rest; above, slide at the speed where water drag takes the rest,
    # (T - mu N) / k with k = C_w / (rho h). Steps of 600 s, twice the drag time.
    normal = 2e-4
    tangential = ratio * 0.3 * normal
    sim = sph.Simulation(_wall_scene(normal, tangential))
    sim.advance(4 * 86400.0, 10**6)
    assert sim.status == "ok", sim.reason
    k = 0.652 / 910.0
    expect = max(0.0, (tangential - 0.3 * normal) / k)
    assert abs(sim.u[0]) < 1e-6  # the wall holds it (normal force balanced, the spring at rest)
    assert abs(sim.v[0] - expect) < 1e-6 + 1e-4 * expect, (sim.v[0], expect)


def test_straight_coast_steady_state_matches_eq41_at_large_steps():
    # C = 4: steps of about 800 s, beyond the acoustic CFL limit, Eq. 34 and the wall spring's
    # explicit limit. Eq. 41's v within 0.5 %, Eq. 39's slope within 5 % (issue 3's bars).
    result = runner.execute(_straight(20, C=4), "sph")
    s = metrics.summarize(result)
    assert s["status"] == "ok", s["reason"]
    assert s["dt_s"] > 500
    assert s["v_rel_error"] < 0.005 and s["p_slope_rel_error"] < 0.05
    assert s["implicit_residual_max_m_s"] <= 1e-6
    assert s["implicit_iterations_mean"] >= 1


def test_state_restore_continues_bit_for_bit():
    assert_restore_continues_bit_for_bit(_straight(2, C=1), 7200.0, 11, diagnostics=True)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_bit_identical_on_one_and_two_threads(monkeypatch):
    # Below sph.solver.PARALLEL_MIN_PARTICLES a run keeps to one thread; lowered here, a patch of
    # 900 particles takes the same parallel loops (whose reductions decide the bits) as one of 1e5,
    # at a twentieth of the cost of one above the threshold.
    monkeypatch.setattr(sph.solver, "PARALLEL_MIN_PARTICLES", 0)

    def run(threads):
        scene = _patch(side=30)
        sim = sph.Simulation(scene, {**scene.numerics("sph"), "threads": threads, "stress": "implicit", "dt": 300.0})
        _shake(sim)
        sim.u *= 0.1
        sim.v *= 0.1
        sim.advance(1200.0, 10**6)
        assert sim.status == "ok", sim.reason
        return sim

    a, b = run(1), run(2)
    assert b.loop_threads == 2
    for k in ("x", "y", "u", "v", "rho", "p"):
        assert np.array_equal(a.fields()[k], b.fields()[k]), k
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def test_a_solve_that_does_not_converge_stops_the_run_with_its_residual():
    sim = sph.Simulation(_straight(1, C=1, implicit_max_iter=1, implicit_tol=1e-12))
    assert not sim.advance(3600.0, 10**6)
    assert sim.status == "unstable"
    assert sim.reason.startswith("step 1, t = 0 s")
    assert "did not converge" in sim.reason and "residual" in sim.reason and "m/s" in sim.reason


@pytest.mark.parametrize(
    "key,value",
    [
        ("stress", "semi"),
        ("implicit_tol", 0.0),
        ("implicit_max_iter", 0),
        ("krylov_dim", 0),
        ("krylov_rtol", 1.0),
        ("implicit_solver", "broyden"),
        ("linear_solver", "cholesky"),
        ("linear_solver", 1),
    ],
)
def test_bad_implicit_numerics_are_refused_naming_the_field(key, value):
    with pytest.raises(scenes.SceneError) as err:
        sph.Simulation(scenes.load("straight_coast"), {"stress": "implicit", key: value})
    assert err.value.field == f"sph.{key}"


def test_auto_steps_are_refused_with_the_implicit_stress():
    with pytest.raises(scenes.SceneError) as err:
        sph.Simulation(scenes.load("straight_coast"), {"stress": "implicit", "dt": "auto"})
    assert err.value.field == "sph.dt" and "implicit" in str(err.value)
