"""The grid with the elliptical law (issue 25) against the closed forms of analytic.elliptical and
analytic.quadratic_drag: free drift under quadratic drag, the uniaxial compressive strength at a
free edge, the one-cell channel of CICE issue 687; mEVP against Picard on the same step; the new
keys refused; the grid's point formulas against analytic's."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

import analytic
import grid
import scenes
from analytic import elliptical as ae
from grid import rheology
from grid.numerics import GridNumerics

QUADRATIC = {"drag": "quadratic", "rho_a": 1.3, "C_da": 1.2e-3, "rho_w": 1026.0, "C_dw": 5.5e-3}


def scene(physics, wind, ice, *, rheology=None, coast=None, domain=None, ocean=None, t_end=86400.0):
    data = {
        "physics": {"rho": 900.0, "h_ice": 1.0, **physics},
        "rheology": {"kind": "elliptical", **(rheology or {})},
        "wind": wind,
        "ice": {"concentration": 1.0, **ice},
        "time": {"t_end": t_end, "output_interval": 3600.0},
    }
    for key, table in (("coast", coast), ("domain", domain), ("ocean", ocean)):
        if table is not None:
            data[key] = table
    return scenes.Scene.from_dict(data)


def simulate(sc, numerics, t, lattice=None):
    """A run to time t; ``lattice`` replaces fields of the resolved GridNumerics (a hand-made box)."""
    num = GridNumerics.from_scene(sc, numerics)
    if lattice:
        num = dataclasses.replace(num, **lattice)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the mEVP bound's warning, tested apart
        sim = grid.Simulation(sc, num)
    assert sim.advance(t, 1_000_000), sim.reason
    return sim


# -- free drift ----------------------------------------------------------------------------------


@pytest.mark.parametrize("solver", ["picard", "mevp"])
def test_free_drift_with_quadratic_drag(solver):
    """A uniform patch in open water (no coast), quadratic drag, Coriolis, both turning angles and a
    uniform current with its geostrophic tilt: every ice cell within 0.5 % of
    analytic.quadratic_free_drift_velocity once the inertial oscillation has decayed (its e-folding
    time m / (rho_w C_dw |u|) is some 20 min). The patch's edge is free (its corners carry no shear
    stress, an empty cell no normal stress), so the stress stays zero and the drift is exact."""
    sc = scene(
        {"f": 1.46e-4, "alpha_deg": 10.0, "beta_deg": 15.0, **QUADRATIC},
        {"speed": 10.0, "zeta_deg": 45.0},
        {"spacing": 7000.0, "region": {"kind": "rectangle", "x": [0.0, 28000.0], "y": [0.0, 28000.0]}},
        ocean={"kind": "uniform", "u": 0.05, "v": -0.02, "tilt": "geostrophic"},
        t_end=6 * 3600.0,
    )
    sim = simulate(sc, {"solver": solver, "dt_max": 600.0, "tol": 1e-8, "max_iter": 200}, 6 * 3600.0)
    ua, va = analytic.quadratic_free_drift_velocity(
        U_a=10.0 * math.cos(math.pi / 4),
        V_a=10.0 * math.sin(math.pi / 4),
        m=900.0,
        f=1.46e-4,
        rho_a=1.3,
        C_da=1.2e-3,
        rho_w=1026.0,
        C_dw=5.5e-3,
        alpha_deg=10.0,
        beta_deg=15.0,
        U_w=0.05,
        V_w=-0.02,
        geostrophic_tilt=True,
    )
    f = sim.fields()
    ice = f["A"] > 0.5
    speed = math.hypot(ua, va)
    assert np.max(np.hypot(f["u"][ice] - ua, f["v"][ice] - va)) < 5e-3 * speed
    assert sim.diagnostics()["volume_rel_change"] == pytest.approx(0.0, abs=1e-12)


# -- the uniaxial compressive strength at a free edge -------------------------------------------


def strip(factor, k_t):
    """A strip one cell (5 km) wide and W = 50 km long against a free-slip coast at x = W, open
    water on its three other sides, the wind along it towards the coast; the wind stress is
    ``factor`` times ``sigma_c / W``, sigma_c the uniaxial compressive strength of compact 1 m ice."""
    W, dx = 50e3, 5e3
    sigma_c = ae.uniaxial_compressive_strength(P=27500.0, e=2.0, k_t=k_t)
    tau = factor * sigma_c / W
    sc = scene(
        {"f": 0.0, "alpha_deg": 0.0, "beta_deg": 0.0, **QUADRATIC},
        {"speed": math.sqrt(tau / (1.3 * 1.2e-3)), "zeta_deg": 0.0},
        {"spacing": dx, "region": {"kind": "rectangle", "x": [0.0, W], "y": [0.0, dx]}},
        rheology={"k_t": k_t},
        coast={
            "points": [[W, -3e5], [W, 3e5]],
            "land": "right",
            "corners": "sharp",
            "boundary": "free_slip",
        },
    )
    return sc, tau, dx


def strip_row(sim, dx):
    f = sim.fields()
    row = (np.abs(f["y"] - dx / 2) < 1.0) & (f["h"] > 0.5)
    o = np.argsort(f["x"][row])
    return {k: f[k][row][o] for k in ("x", "s11", "s22", "p", "u")}


@pytest.mark.parametrize("k_t", [0.0, 0.05])
def test_the_free_edge_carries_the_uniaxial_compressive_strength(k_t):
    """What it checks: the shifted ellipse's finite strength at a free edge, which a cohesionless
    Mohr-Coulomb pack lacks (docs/rheology.md). The strip's long sides are free faces, so its cells
    are in (nearly) uniaxial stress and the wind's push along the strip is carried by s11. The
    along-strip balance of a nearly still strip is ``s11(x) = -tau x`` (x from the free end):
    below the strength (wind force ``0.7 sigma_c``) the coast holds it all and the ice only
    creeps, the stress exactly the wind's; above it (``1.1 sigma_c``) the cells at the coast yield
    (on the yield curve, F = 0) at ``|s11| = sigma_c = P ((1 - k_t) + sqrt((1 - k_t)^2 + 4 k_t
    (1 + e^2))) / (1 + e^2)`` (analytic.elliptical.uniaxial_compressive_strength of the cell's own
    P) and carry less than the wind's push. Not exactly sigma_c: the free face is half a cell
    from the centre where the grid holds the stress, and the yielding cell spreads sideways
    against the water drag on its side faces, so its centre carries a small s22 (2-3 % of s11 at
    5 km), which the ellipse lets add some 5 % to |s11|."""
    sc, tau, dx = strip(0.7, k_t)
    r = strip_row(simulate(sc, {"solver": "picard", "dt_max": 600.0, "tol": 1e-7, "max_iter": 300}, 3 * 3600.0), dx)
    assert np.all(np.abs(r["s11"] / (-tau * r["x"]) - 1.0) < 1e-3)
    assert np.all(np.abs(r["s22"]) < 1e-3 * np.abs(r["s11"]))
    assert np.all(np.abs(r["u"]) < 1e-3)  # creeping
    sc, tau, dx = strip(1.1, k_t)
    r = strip_row(simulate(sc, {"solver": "picard", "dt_max": 600.0}, 3 * 3600.0), dx)
    sigma_c = np.array([ae.uniaxial_compressive_strength(P=p, e=2.0, k_t=k_t) for p in r["p"]])
    F = ae.yield_function(r["s11"][-1], r["s22"][-1], P=r["p"][-1], e=2.0, k_t=k_t)
    assert abs(F) < 1e-6  # plastic at the coast
    assert 0.0 <= r["s22"][-1] / r["s11"][-1] < 0.03
    assert 1.0 <= -r["s11"][-1] / sigma_c[-1] < 1.06
    assert np.all(-r["s11"] < 1.06 * sigma_c)
    assert -r["s11"][-1] < 0.97 * tau * (r["x"][-1] + dx / 2)  # less than the wind on the whole strip


# -- the one-cell channel (CICE issue 687) --------------------------------------------------------

DY = 20000.0
CHANNEL = ae.ChannelParams(
    P=27500.0, e=2.0, k_t=0.0, delta_min=2e-9, width=DY, rho_a=1.2, C_da=1.2e-3, rho_w=1026.0, C_dw=5.5e-3
)


def channel(U_a):
    """Ice one cell (Dy = 20 km) wide, periodic along y, between the box's west edge and a no-slip
    coast at x = Dy (both no-slip walls on the C grid), the wind along the channel."""
    return scene(
        {
            "f": 0.0,
            "alpha_deg": 0.0,
            "beta_deg": 0.0,
            "drag": "quadratic",
            "rho_a": 1.2,
            "C_da": 1.2e-3,
            "rho_w": 1026.0,
            "C_dw": 5.5e-3,
        },
        {"speed": U_a, "zeta_deg": 90.0},
        {"spacing": DY, "region": {"kind": "rectangle", "x": [0.0, DY], "y": [0.0, 4 * DY]}},
        domain={"periodic_y": 4 * DY},
        coast={
            "points": [[DY, -1e5], [DY, 2e5]],
            "land": "right",
            "corners": "sharp",
            "boundary": "no_slip",
        },
    )


@pytest.mark.parametrize("solver", ["picard", "mevp"])
@pytest.mark.parametrize("factor", [2.0, 1.2, 0.5])
def test_the_one_cell_channel_of_cice_issue_687(solver, factor):
    """Above the threshold wind the ice flows plastically at channel_speed (within 1 %), below it
    creeps viscously at the viscous branch's speed (within 1 %); the threshold itself is
    analytic's 21.85 m/s for the issue's parameters."""
    U_star = ae.channel_threshold_wind(CHANNEL)
    assert U_star == pytest.approx(21.85, abs=0.01)
    sim = simulate(
        channel(factor * U_star),
        {"solver": solver, "dt_max": 600.0, "tol": 1e-9, "max_iter": 200, "margin": 1e6},
        6 * 3600.0,
        {"x0": 0.0, "nx": 1},
    )
    v = sim.fields()["v"]
    assert np.all(np.abs(v / ae.channel_speed(factor * U_star, CHANNEL) - 1.0) < 0.01)
    delta = 2.0 * v / (2.0 * DY)  # 2 u / (e Dy), e = 2
    assert np.all(delta > 2e-9) == (factor > 1.0)  # plastic above the threshold, viscous below


# -- mEVP against Picard ---------------------------------------------------------------------------


def test_mevp_converges_to_the_picard_step_as_its_iterations_grow():
    """One 600 s step from rest of a channel four cells wide (no-slip walls, Coriolis, the wind at
    80 deg pushing the ice onto the east wall while it shears along it, a thickness perturbation):
    the largest face difference from Picard's converged step falls with the iterations, to
    round-off at 10^4."""
    sc = scene(
        {
            "f": 1.46e-4,
            "alpha_deg": 0.0,
            "beta_deg": 0.0,
            "drag": "quadratic",
            "rho_a": 1.2,
            "C_da": 1.2e-3,
            "rho_w": 1026.0,
            "C_dw": 5.5e-3,
        },
        {"speed": 40.0, "zeta_deg": 80.0},
        {
            "spacing": DY,
            "region": {"kind": "rectangle", "x": [0.0, 4 * DY], "y": [0.0, 4 * DY]},
            "thickness_amplitude": 0.2,
            "thickness_wavenumbers": [1e-4, 7e-5],
        },
        domain={"periodic_y": 4 * DY},
        coast={
            "points": [[4 * DY, -1e5], [4 * DY, 2e5]],
            "land": "right",
            "corners": "sharp",
            "boundary": "no_slip",
        },
    )
    box = {"x0": 0.0, "nx": 4}
    ref = simulate(sc, {"solver": "picard", "dt_max": 600.0, "tol": 1e-12, "max_iter": 500, "margin": 1e6}, 600.0, box)
    assert ref.diagnostics()["halvings"] == 0
    errors = []
    for it in (100, 1000, 3000, 10000):
        s = simulate(sc, {"solver": "mevp", "dt_max": 600.0, "mevp_iterations": it, "margin": 1e6}, 600.0, box)
        errors.append(max(np.abs(s.u - ref.u).max(), np.abs(s.v - ref.v).max()))
    assert errors == sorted(errors, reverse=True)
    assert errors[-1] < 1e-9 * np.abs(ref.v).max()
    assert s.diagnostics()["mevp_residual_last_m_per_s"] < 1e-10


# -- keys and the bound ----------------------------------------------------------------------------


def box_scene(sets=()):
    return scenes.load("mehlmann_box", list(sets))


@pytest.mark.parametrize(
    "key,value",
    [
        ("grid.mevp_alpha", "nan"),
        ("grid.mevp_alpha", "inf"),
        ("grid.mevp_alpha", '"300"'),
        ("grid.mevp_alpha", 0.0),
        ("grid.mevp_alpha", -5.0),
        ("grid.mevp_beta", 0.0),
        ("grid.mevp_beta", "inf"),
        ("grid.mevp_iterations", 0),
        ("grid.mevp_iterations", 10.5),
        ("grid.mevp_iterations", '"many"'),
        ("grid.solver", '"jfnk"'),
    ],
)
def test_bad_mevp_keys_are_refused_naming_field_value_and_range(key, value):
    with pytest.raises(scenes.SceneError) as err:
        grid.Simulation(box_scene(["grid.solver=mevp", f"{key}={value}"]))
    assert err.value.field == key
    assert "must be" in str(err.value)


def test_the_mohr_coulomb_law_keeps_the_paper_forcing_and_its_coast():
    with pytest.raises(scenes.SceneError) as err:
        grid.Simulation(
            scenes.load(
                "corner_coast",
                [
                    'physics.drag="quadratic"',
                    "physics.rho_a=1.3",
                    "physics.C_da=1.2e-3",
                    "physics.rho_w=1026.0",
                    "physics.C_dw=5.5e-3",
                ],
            )
        )
    assert err.value.field == "physics.drag"
    with pytest.raises(scenes.SceneError) as err:
        grid.Simulation(scenes.load("corner_coast", ['rheology.kind="elliptical"']))
    assert err.value.field == "coast.boundary"  # the Coulomb wall is the Mohr-Coulomb law's


def test_the_mevp_bound_is_checked_at_set_up():
    """Kimmritz et al.'s gamma = c zeta_max dt / (m dx^2) of the box at dt = 120 s and 8 km
    (c = 9.9 measured on our grid): 1.4e5, above the default alpha beta = 9e4: warned; at
    alpha = beta = 500 (veris's) not."""
    defaults = ["grid.mevp_alpha=300.0", "grid.mevp_beta=300.0"]  # the scene file sets veris's 500
    with pytest.warns(UserWarning, match="Kimmritz"):
        sim = grid.Simulation(box_scene(["grid.solver=mevp", "grid.dt_max=120.0", *defaults]))
    assert sim.mevp_gamma == pytest.approx(9.9 * 27500.0 * 120.0 / (2 * 2e-9 * 900.0 * 8000.0**2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        grid.Simulation(
            box_scene(["grid.solver=mevp", "grid.dt_max=120.0", "grid.mevp_alpha=500.0", "grid.mevp_beta=500.0"])
        )


def test_the_estimate_prices_mevp_by_iterations_and_cells():
    base = grid.Simulation.estimate(box_scene(["grid.solver=mevp", "grid.dt_max=120.0"]))
    more = grid.Simulation.estimate(box_scene(["grid.solver=mevp", "grid.dt_max=120.0", "grid.mevp_iterations=1000"]))
    assert base["count"] == 64 * 64
    assert base["steps"] == 1440
    assert more["seconds"] == pytest.approx(2.0 * base["seconds"])


def test_the_box_runs_and_reports_its_solver():
    sim = grid.Simulation(
        box_scene(
            [
                "grid.solver=mevp",
                "grid.dt_max=120.0",
                "grid.mevp_iterations=50",
                "grid.mevp_alpha=500.0",
                "grid.mevp_beta=500.0",
            ]
        )
    )
    assert (sim.mesh.nx, sim.mesh.ny) == (64, 64)  # the basin's box: the coast's extent
    assert sim.advance(600.0, 10)
    d = sim.diagnostics()
    assert d["solver"] == "mevp" and d["mevp_iterations"] == 50 and d["iterations"] == 250
    assert math.isfinite(d["mevp_residual_last_m_per_s"])
    f = sim.fields()
    for k in ("h", "A", "shear", "div", "sigma_I", "sigma_II"):
        assert f[k].shape == f["x"].shape and np.all(np.isfinite(f[k]))
    assert f["A"].max() <= 1.0
    assert d["volume_rel_change"] == pytest.approx(0.0, abs=1e-13)


# -- the point formulas against analytic ----------------------------------------------------------


@pytest.mark.parametrize("reg", ["max", "sqrt", "sum", "tanh"])
def test_the_grid_law_is_analytics(reg):
    rng = np.random.default_rng(25)
    for _ in range(50):
        e11, e22, e12 = rng.normal(0, 1e-8, 3) * 10.0 ** rng.uniform(-2, 1)
        h, A = rng.uniform(0.1, 3), rng.uniform(0.5, 1)
        k_t = rng.uniform(0, 0.3)
        kw = {"P_star": 27500.0, "C_strength": 20.0, "e": 2.0, "k_t": k_t, "delta_min": 2e-9}
        P = rheology.strength(h, A, 27500.0, 20.0)
        delta = rheology.deformation(e11, e22, e12 * e12, 2.0)
        z, eta, pr = rheology.elliptical_viscosities(P, delta, 2.0, k_t, 2e-9, rheology.REGULARISATIONS[reg])
        za, etaa, pra = ae.viscosities(e11, e22, e12, h, A, regularisation=reg, **kw)
        assert (z, eta, pr) == pytest.approx((za, etaa, pra), rel=1e-12)
        s11 = (z + eta) * e11 + (z - eta) * e22 - 0.5 * pr
        assert s11 == pytest.approx(ae.stress(e11, e22, e12, h, A, regularisation=reg, **kw)[0], rel=1e-10, abs=1e-9)


@pytest.mark.parametrize("solver", ["picard", "mevp"])
def test_an_elliptical_checkpoint_resumes_bit_for_bit(solver):
    sets = [
        f"grid.solver={solver}",
        "grid.dt_max=120.0",
        "grid.mevp_iterations=40",
        "grid.mevp_alpha=500.0",
        "grid.mevp_beta=500.0",
        "ice.spacing=32000.0",
    ]
    a = grid.Simulation(box_scene(sets))
    a.advance(240.0, 10)
    saved = a.state()
    a.advance(480.0, 10)
    b = grid.Simulation(box_scene(sets))
    b.restore(saved)
    b.advance(480.0, 10)
    fa, fb = a.fields(), b.fields()
    for k in fa:
        assert np.array_equal(fa[k], fb[k]), k
