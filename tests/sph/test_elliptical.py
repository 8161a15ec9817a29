"""The elliptical law (``rheology.kind = "elliptical"``), quadratic drag and the field's forcing
in the SPH, on both stress paths (docs/sph.md, "The elliptical law").

Free drift under quadratic drag reaches the closed form of ``analytic.quadratic_drag`` with either
law; a pack in uniaxial compression carries the uniaxial compressive strength the shifted ellipse
implies (``analytic.elliptical``); the implicit path's linearisation is the derivative of its
residual and its Newton iteration converges; the step the explicit path takes is the one the
estimate prices; bad keys are refused by name.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import analytic
import scenes
import sph
from analytic import elliptical as ell
from comparisons.bench.sph import implicit_linearisation
from sph import implicit_operator as op
from tests.sph.helpers import scene_from
from tests.sph.test_implicit import _Step

QUADRATIC = {
    "physics.drag": "quadratic",
    "physics.rho_a": 1.3,
    "physics.C_da": 1.2e-3,
    "physics.rho_w": 1026.0,
    "physics.C_dw": 5.5e-3,
}
ELLIPTICAL = {
    "rheology.kind": "elliptical",
    "rheology.P_star": 2.75e4,
    "rheology.C_strength": 20.0,
    "rheology.e": 2.0,
    "rheology.k_t": 0.0,
    "rheology.delta_min": 2e-9,
}
#: the explicit path's cap for runs whose stress does not matter (a rigid drifting patch): a step
#: of 13 s at 7 km instead of 2.6e-3 s
CAPPED = {"sph.explicit_delta_min": 1e-5}


def _free_drift(stress, rheology, hours=3.0, linear_solver=None):
    changes = {**QUADRATIC, "sph.stress": stress, "time.t_end": hours * 3600.0}
    if linear_solver is not None:
        changes["sph.linear_solver"] = linear_solver
    if rheology == "elliptical":
        changes |= ELLIPTICAL | (CAPPED if stress == "explicit" else {})
    if stress == "implicit":
        changes["sph.C"] = 1.0  # about 1270 s (elliptical) or 236 s (Mohr-Coulomb) a step
    return scene_from("free_drift", changes)


@pytest.mark.parametrize(
    "stress,rheology,linear_solver",
    [
        ("explicit", "elliptical", None),
        ("implicit", "elliptical", None),  # the direct solve, the ellipse's default
        ("implicit", "elliptical", "gmres"),
        ("explicit", "mohr_coulomb", None),
        ("implicit", "mohr_coulomb", None),
    ],
)
def test_free_drift_with_quadratic_drag_reaches_the_closed_form(stress, rheology, linear_solver):
    """A uniform patch, no coast: every particle within 0.5 % of the quadratic free drift
    (``analytic.quadratic_free_drift_velocity``, m = rho_i h, A = 1) after 3 h (the inertial
    oscillation decays in under an hour); the elliptical patch stays rigid, h and A conserved."""
    scene = _free_drift(stress, rheology, linear_solver=linear_solver)
    sim = sph.Simulation(scene)
    assert sim.advance(scene.time.t_end, 10**7), sim.reason
    p = scene.physics
    u, v = analytic.quadratic_free_drift_velocity(
        U_a=scene.wind.U,
        V_a=scene.wind.V,
        m=p.rho * p.h_ice,
        f=p.f,
        rho_a=p.rho_a,
        C_da=p.C_da,
        rho_w=p.rho_w,
        C_dw=p.C_dw,
        alpha_deg=p.alpha_deg,
        beta_deg=p.beta_deg,
    )
    f = sim.fields()
    err = np.hypot(f["u"] - u, f["v"] - v) / math.hypot(u, v)
    assert err.max() < 5e-3, err.max()
    if rheology == "elliptical":
        volume = np.sum(f["h"] * f["area"])
        assert volume == pytest.approx(sim.n * p.h_ice * scene.ice.spacing**2, rel=1e-9)
        assert np.all(f["A"] <= 1.0) and f["A"].min() > 1 - 1e-6


def _uniaxial_rates(e, k_t):
    """The strain rate ``(-1, lam, 0)`` (per unit compression rate) whose plastic stress has
    ``s22 = 0``: uniaxial compression along x, the free face's state."""

    def s22(lam):
        return ell.stress(-1.0, lam, 0.0, 1.0, 1.0, P_star=1.0, C_strength=0.0, e=e, k_t=k_t, delta_min=1e-30)[1]

    return brentq(s22, 0.0, 10.0, xtol=1e-15)


@pytest.mark.parametrize("k_t", [0.0, 0.05])
@pytest.mark.parametrize("stress", ["explicit", "implicit"])
def test_a_pack_in_uniaxial_compression_carries_the_uniaxial_compressive_strength(stress, k_t):
    """The uniaxial compressive strength at a free edge, as the SPH computes the stress.

    What it checks: a free face carries no normal stress, so the ice beside it is in uniaxial
    compression, ``s22 = 0``, and where it flows plastically the ellipse fixes ``s11 = -sigma_c``
    (``analytic.elliptical.uniaxial_compressive_strength``: 0.4 P at e = 2, k_t = 0; 0.466 P at
    k_t = 0.05). Here a square pack is given the homogeneous flow of uniaxial compression,
    ``u = -r x``, ``v = lam r y`` (lam from the law's flow rule for s22 = 0), at a rate r far
    above delta_min; every particle whose kernel support lies inside the pack must then carry,
    in the stress its own path computes from Eq. 24's strain rate (explicit: the stored stress of
    pass 1; implicit: the stress of the Newton linearisation at that velocity), ``s11 = -sigma_c``
    and ``s22 = 0`` to 1e-3 of P, on the yield curve. It checks the chain SPH strain rate ->
    h, A -> P -> the law -> our per-thickness, compression-positive stress, and its conversion
    back (``Simulation.fields``'s sigma_I, sigma_II too), against the closed form; it does not
    check how a pack's edge comes to that state dynamically (the straight coast's free edge and
    the strait do, docs/sph.md).
    """
    n_side, spacing = 11, 7000.0
    changes = {
        **ELLIPTICAL,
        "rheology.k_t": k_t,
        "sph.stress": stress,
        "physics.f": 0.0,
        "wind.speed": 0.0,
        "ice.region": {"kind": "rectangle", "x": [0.0, n_side * spacing], "y": [0.0, n_side * spacing]},
    }
    sim = sph.Simulation(scene_from("free_drift", changes))
    x0, y0 = sim.x - sim.x.mean(), sim.y - sim.y.mean()
    rate = 1e-6  # s^-1, 500 delta_min
    lam = _uniaxial_rates(2.0, k_t)
    sim.u[:] = -rate * x0
    sim.v[:] = lam * rate * y0
    sim.evaluate(1.0)
    P = float(sim.scene.rheology.strength(sim.scene.physics.h_ice, 1.0))
    sigma_c = ell.uniaxial_compressive_strength(P=P, e=2.0, k_t=k_t)
    k = 1.0 / (sim.prm.rho_i * sim.vpm)  # our stress = -s k
    if stress == "explicit":
        sxx, syy, txy = sim.sxx, sim.syy, sim.txy
    else:
        dt, step = implicit_linearisation(sim)
        sxx, syy, txy = step["sxx"], step["syy"], step["txy"]
    s11, s22, s12 = (-a * sim.rho**2 / k for a in (sxx, syy, txy))
    reach = 3 * spacing - 1.0  # the kernel's support: 3 h from every edge particle
    inner = (
        (sim.x - sim.x.min() > reach)
        & (sim.x.max() - sim.x > reach)
        & (sim.y - sim.y.min() > reach)
        & (sim.y.max() - sim.y > reach)
    )
    assert inner.sum() >= 16
    assert np.abs(s11[inner] + sigma_c).max() < 1e-3 * P
    assert np.abs(s22[inner]).max() < 1e-3 * P and np.abs(s12[inner]).max() < 1e-3 * P
    s1, s2 = ell.principal_stresses(s11[inner], s22[inner], s12[inner])
    assert np.abs(ell.yield_function(s1, s2, P=P, e=2.0, k_t=k_t)).max() < 1e-2
    f = sim.fields()
    order = sim.order[inner]
    assert np.abs(f["sigma_I"][order] + 0.5 * sigma_c).max() < 1e-3 * P
    assert np.abs(f["sigma_II"][order] - 0.5 * sigma_c).max() < 1e-3 * P


def _disordered_elliptical(regularisation="sqrt", **sets):
    """A disordered pack against the straight coast (``sph.solver.disordered``), elliptical law,
    quadratic drag, implicit stress."""
    changes = {
        **ELLIPTICAL,
        **QUADRATIC,
        "rheology.regularisation": regularisation,
        "sph.stress": "implicit",
        "time.t_end": 3600.0,
        **sets,
    }
    return sph.solver.disordered(scene_from("straight_coast", changes), seed=3)


def test_the_elliptical_linearisation_is_the_derivative_of_the_residual():
    """The Newton model of the implicit step (the ellipse's tangent, ``sph.elliptical.tangent``,
    and the quadratic drag's) against finite differences of the residual, on a disordered pack
    against the straight coast (plastic almost everywhere: strain rates of 1e-6 s^-1 against
    delta_min = 2e-9), with the smooth regularisation."""
    sim = _disordered_elliptical()
    st = _Step(sim, 600.0)
    w = (sim.u.copy(), sim.v.copy())
    r0 = st.residual(*w)
    assert np.all(sim.co[op.PK] > 0)
    rng = np.random.default_rng(1)
    zu, zv = rng.normal(size=sim.n), rng.normal(size=sim.n)
    az = st.operator(zu, zv)
    errors = []
    for eps in (1e-7, 1e-8):
        r1 = st.residual(w[0] + eps * zu, w[1] + eps * zv)
        st.residual(*w)
        fd = np.concatenate([(r0[0] - r1[0]) / eps, (r0[1] - r1[1]) / eps])
        errors.append(np.linalg.norm(fd - np.concatenate(az)) / np.linalg.norm(fd))
    assert min(errors) < 1e-4, errors


@pytest.mark.parametrize("regularisation", ["max", "sqrt"])
def test_the_implicit_newton_iteration_converges_for_the_elliptical_law(regularisation):
    """With block-Jacobi GMRES (``sph.linear_solver = "gmres"``; the direct solve's test is in
    test_implicit_direct.py): four implicit steps of 120 s of the straight coast from rest (elliptical, quadratic drag):
    each solve brings the largest velocity residual from the scale of the wind's push in a step,
    1.8e-2 m/s, below 1e-4 m/s, in at most 60 corrections. (Below 1e-5 to 4e-5 m/s it stalls:
    the rigid pack's viscosity, zeta dt / (rho_i h Delta^2) ~ 1e4, leaves GMRES with the
    block-Jacobi preconditioner unable to resolve the last digits; docs/sph.md.)"""
    sets = {
        **ELLIPTICAL,
        **QUADRATIC,
        "rheology.regularisation": regularisation,
        "sph.stress": "implicit",
        "sph.linear_solver": "gmres",
        "sph.dt": 120.0,
        "sph.implicit_tol": 1e-4,
        "sph.implicit_max_iter": 60,
        "time.t_end": 480.0,
        "time.output_interval": 480.0,
    }
    scene = scene_from("straight_coast", sets)
    sim = sph.Simulation(scene)
    p = scene.physics
    first = 120.0 * p.rho_a * p.C_da * scene.wind.speed**2 / (p.rho * p.h_ice)  # the wind's push in a step, m/s
    assert sim.advance(480.0, 10), sim.reason
    d = sim.diagnostics()
    assert d["implicit_residual_max_m_s"] <= 1e-4 < 1e-2 * first
    assert d["implicit_iterations_max"] <= 60, d
    f = sim.fields()
    assert np.all(f["h"] > 0) and np.all(f["A"] <= 1.0)


def test_the_explicit_step_is_the_viscous_limit_and_the_estimate_prices_it():
    """The explicit elliptical path steps at ``sph.numerics.elliptical_viscous_step`` (0.5 of
    rho_i h^2 / (zeta_max (1 + e^-2))), and the estimate counts those steps."""
    scene = scene_from("free_drift", {**ELLIPTICAL, **CAPPED, "time.t_end": 600.0, "time.output_interval": 600.0})
    sim = sph.Simulation(scene)
    rh = scene.rheology
    dt = sph.numerics.elliptical_viscous_step(
        h=7000.0, rho_i=scene.physics.rho, P_star=rh.P_star, k_t=rh.k_t, e=rh.e, delta_min=1e-5
    )
    assert sim.prm.dt_visc == dt and dt == pytest.approx(12.97, rel=1e-3)
    assert sim.advance(600.0, 10**6), sim.reason
    assert sim.steps == math.ceil(600.0 / dt)
    assert sph.Simulation.estimate(scene)["steps"] == sim.steps


def test_a_runaway_explicit_elliptical_run_stops_saying_what_blew_up():
    """A fixed step 20 times the explicit path's (10 times the largest found stable) on the
    straight coast: the run stops as unstable, naming the step, the time, dt and the particle."""
    scene = scene_from("straight_coast", {**ELLIPTICAL, **QUADRATIC, **CAPPED, "time.t_end": 36000.0, "sph.dt": 260.0})
    sim = sph.Simulation(scene)
    assert not sim.advance(36000.0, 10**5)
    assert sim.status == "unstable"
    assert sim.reason.startswith("step ") and "dt = 260 s" in sim.reason and "particle" in sim.reason


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"sph.explicit_delta_min": 1e-5}, "sph.explicit_delta_min"),  # Mohr-Coulomb
        ({**ELLIPTICAL, "sph.explicit_delta_min": 1e-10}, "sph.explicit_delta_min"),  # below delta_min
        ({**ELLIPTICAL, "sph.explicit_delta_min": "big"}, "sph.explicit_delta_min"),
        ({**ELLIPTICAL, "sph.stress": "implicit", "sph.explicit_delta_min": 1e-5}, "sph.explicit_delta_min"),
        ({"coast.boundary": "no_slip"}, "coast.boundary"),
        ({"sph.no_such_key": 1.0}, "sph.no_such_key"),
    ],
)
def test_bad_numerics_are_refused_by_name(changes, field):
    with pytest.raises(scenes.SceneError) as err:
        sph.Simulation(scene_from("straight_coast", changes))
    assert field in str(err.value)


def test_a_free_slip_coast_is_friction_with_mu_zero():
    sim = sph.Simulation(scene_from("straight_coast", {"coast.boundary": "free_slip"}))
    assert sim.prm.mu == 0.0
