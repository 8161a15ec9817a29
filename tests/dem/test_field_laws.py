"""The DEM under the field's laws (issue 26): quadratic drag against its closed forms (the terms,
free drift, the spin-down), free-slip coasts against Coulomb ones, and what stays refused."""

import copy
import math

import numpy as np
import pytest

import analytic
import dem
import scenes
from analytic import quadratic_drag as qd
from dem import forcing, numerics
from dem.rigid import PymunkSimulation
from dem.run import check_forcing, coast_friction

#: The field's quadratic drag (scenes/params.py; MITgcm's and SIMP's values).
QUADRATIC = {
    "physics.drag": "quadratic",
    "physics.rho_a": 1.3,
    "physics.C_da": 1.2e-3,
    "physics.rho_w": 1026.0,
    "physics.C_dw": 5.5e-3,
}
DRAG = {k.split(".")[1]: v for k, v in QUADRATIC.items() if k != "physics.drag"}  # rho_a, C_da, rho_w, C_dw


def test_the_quadratic_terms_are_the_laws_closed_forms(make_lone_floe):
    scene = make_lone_floe(QUADRATIC)
    fc = forcing.scene_forcing(scene)
    assert fc.quadratic and fc.use_wind and fc.use_drag and fc.use_coriolis
    ph, wind = scene.physics, scene.wind
    u, v, w, r = 0.1, -0.05, 2e-4, 3000.0
    area = math.pi * r * r
    m = ph.rho * ph.h_ice * area
    # A floe is solid ice: A = 1 on its area, the water at rest.
    tax, tay = qd.quadratic_air_stress(U_a=wind.U, V_a=wind.V, alpha_deg=ph.alpha_deg, rho_a=1.3, C_da=1.2e-3)
    wx, wy = qd.quadratic_water_stress(u, v, beta_deg=ph.beta_deg, rho_w=1026.0, C_dw=5.5e-3)
    assert (fc.tau_ax, fc.tau_ay) == pytest.approx((tax, tay), rel=1e-14)
    drag = forcing.quadratic_water_drag_force(u, v, area, fc.rho_w_C_dw, fc.cos_b, fc.sin_b)
    assert drag == pytest.approx((area * wx, area * wy), rel=1e-14)
    fx, fy, tq = forcing.add_external(u, v, w, r, m, area, fc, 1.0, 2.0, 3.0)
    assert fx == pytest.approx(1.0 + area * (tax + wx) + m * ph.f * v, rel=1e-14)
    assert fy == pytest.approx(2.0 + area * (tay + wy) - m * ph.f * u, rel=1e-14)
    # The torque: -rho_w C_dw cos b |w| w 2 pi r^5 / 5, against a quadrature of the local stress.
    rho = np.linspace(0.0, r, 20001)
    density = DRAG["rho_w"] * DRAG["C_dw"] * math.cos(ph.beta) * abs(w) * w * rho**3 * 2.0 * math.pi * rho
    assert tq - 3.0 == pytest.approx(-np.trapezoid(density, rho), rel=1e-7)
    # The linear coefficients the scene leaves at the paper's values are not read.
    assert fc.C_w == 0.0


def quadratic_free_drift(scene):
    """The closed-form free drift of solid ice (A = 1) under the scene's wind and quadratic drag, m/s."""
    ph, wind = scene.physics, scene.wind
    return analytic.quadratic_free_drift_velocity(
        U_a=wind.U, V_a=wind.V, m=ph.rho * ph.h_ice, f=ph.f, alpha_deg=ph.alpha_deg, beta_deg=ph.beta_deg, **DRAG
    )


def test_a_lone_floe_reaches_the_quadratic_free_drift(make_lone_floe):
    scene = make_lone_floe(QUADRATIC, t_end=3 * 86400.0)
    sim = dem.Simulation(scene, {})
    assert sim.advance(scene.time.t_end, 10**7)
    u, v = quadratic_free_drift(scene)
    f = sim.fields()
    err = math.hypot(f["u"][0] - u, f["v"][0] - v) / math.hypot(u, v)
    assert err < 0.005
    assert err < 1e-9  # the scheme's steady state is the balance itself, as with linear drag
    assert f["omega"][0] == 0.0


def test_floes_far_apart_drift_alike_under_quadratic_drag(make_lone_floe):
    """Per unit area the forcing does not depend on a floe's size: a 4 km and a 10 km floe, 50 km
    apart, both reach the same free drift."""
    two = [{"x": 0.0, "y": 0.0, "diameter": 4000.0}, {"x": 50000.0, "y": 0.0, "diameter": 10000.0}]
    scene = make_lone_floe({**QUADRATIC, "ice.floes": two}, t_end=3 * 86400.0)
    sim = dem.Simulation(scene, {})
    assert sim.advance(scene.time.t_end, 10**7)
    u, v = quadratic_free_drift(scene)
    f = sim.fields()
    np.testing.assert_allclose(f["u"], u, rtol=0.005)
    np.testing.assert_allclose(f["v"], v, rtol=0.005)
    assert sim.diagnostics()["max_overlap_ratio"] == 0.0


@pytest.mark.parametrize("beta_deg", [0.0, 22.5])
def test_quadratic_spin_down_follows_the_closed_form(beta_deg, make_lone_floe):
    """I dw/dt = -rho_w C_dw cos(b) |w| w 2 pi r^5 / 5 with I = rho h pi r^4 / 2:
    w(t) = w0 / (1 + k w0 t), k = 4 rho_w C_dw cos(b) r / (5 rho h) (dem/forcing.py)."""
    t_end = 4 * 3600.0
    scene = make_lone_floe({**QUADRATIC, "wind.speed": 0.0, "physics.beta_deg": beta_deg}, t_end=t_end)
    sim = dem.Simulation(scene, {"dt": 2.0})
    w0 = 1e-4
    sim.kin[4][:] = w0
    sim.refresh_forces()
    ph = scene.physics
    r = sim.props[0][0]
    k = 4.0 * DRAG["rho_w"] * DRAG["C_dw"] * math.cos(ph.beta) * r / (5.0 * ph.rho * ph.h_ice)
    for t in (600.0, 3600.0, t_end):
        assert sim.advance(t, 10**7)
        exact = w0 / (1.0 + k * w0 * t)
        # The half-step lag of the drag raises the rate by a relative k w dt / 2 or so.
        assert sim.fields()["omega"][0] == pytest.approx(exact, rel=max(1e-4, 0.6 * k * w0 * sim.dt))
    assert k * w0 * t_end > 10  # far into the algebraic tail, where the linear law's exponential is not
    f = sim.fields()
    assert f["u"][0] == 0.0 and f["v"][0] == 0.0  # spin does not drive translation


def wall_scene(boundary, drag=None):
    """One 6 km floe touching a north-running coast at x = 3 km (land east), pushed onto it by an
    onshore wind and sliding north along it at 0.2 m/s; no Coriolis and no turning, so the water
    drag along the coast, ``-C_w v`` (linear), depends on v alone."""
    data = copy.deepcopy(scenes.read_table("free_drift")[0])
    data["ice"].pop("region")
    data["ice"]["floes"] = [{"x": 0.0, "y": 0.0, "diameter": 6000.0, "u": 0.0, "v": 0.2}]
    data["physics"].update({"f": 0.0, "alpha_deg": 0.0, "beta_deg": 0.0})
    data["wind"].update({"zeta_deg": 0.0})
    data["coast"] = {"points": [[3000.0, -50000.0], [3000.0, 50000.0]], "land": "right", "corners": "sharp"}
    if boundary != "friction":
        data["coast"]["boundary"] = boundary
    data["time"].update({"t_end": 3600.0, "output_interval": 600.0})
    data = scenes.apply_overrides(data, drag or {})
    return scenes.Scene.from_dict(data)


#: A smooth, conservative wall: a row of coast particles is a washboard, and with e < 1 the latching
#: springs lose energy as a floe rides over its bumps (a form drag of the wall's roughness, not a
#: friction; docs/dem.md, "Quadratic drag and free-slip coasts"). With e = 1 the washboard gives
#: back what it takes and 50 m spacing makes it smooth (dips of 0.6 m), so only the laws remain.
SMOOTH_WALL = {"e": 1.0, "coast_particle_spacing": 50.0}


def run_along_wall(boundary, drag=None, numerics=SMOOTH_WALL):
    scene = wall_scene(boundary, drag)
    sim = dem.Simulation(scene, dict(numerics))
    coast_T_max = 0.0
    pressed = False
    while sim.t < scene.time.t_end:
        assert sim.advance(sim.t + 600.0, 10**7)
        coast = sim.partner >= sim.n
        pressed |= bool((sim.hist[3][coast] > 0).any())
        coast_T_max = max(coast_T_max, float(np.abs(sim.hist[1][coast]).max(initial=0.0)))
    return scene, sim, coast_T_max, pressed


def test_a_floe_slides_along_a_free_slip_coast_slowed_by_the_water_alone():
    scene, sim, coast_T_max, pressed = run_along_wall("free_slip")
    assert pressed  # the wind held it on the coast: the normal spring was loaded
    assert sim.law.mu_coast == 0.0 and coast_T_max == 0.0
    f = sim.fields()
    ph = scene.physics
    k = ph.C_w / (ph.rho * ph.h_ice)
    rate = -math.log(f["v"][0] / 0.2) / scene.time.t_end
    # Along the coast only the water drag: dv/dt = -k v, to the half-step lag (k dt / 2).
    assert rate == pytest.approx(k, rel=max(1e-4, 0.6 * k * sim.dt))
    assert f["omega"][0] == 0.0  # no tangential force, no torque

    # A Coulomb coast (mu = 0.3, the scenes' default) rubs the same floe: it slows more, and rolls.
    _, rough, rough_T, _ = run_along_wall("friction")
    g = rough.fields()
    assert rough.law.mu_coast == 0.3 and rough_T > 0.0
    assert g["v"][0] < 0.9 * f["v"][0]
    assert g["omega"][0] != 0.0


def test_a_free_slip_coast_under_quadratic_drag_has_no_tangential_force():
    scene, sim, coast_T_max, pressed = run_along_wall("free_slip", QUADRATIC, numerics={})
    assert pressed and coast_T_max == 0.0 and sim.fields()["omega"][0] == 0.0
    assert sim.fields()["v"][0] > 0.0


def test_the_automatic_stiffness_reads_the_quadratic_wind_stress():
    scene = scenes.load("nares_marquis")
    ph, wind = scene.physics, scene.wind
    assert numerics.wind_stress(scene) == pytest.approx(ph.rho_a * ph.C_da * wind.speed**2, rel=1e-15)
    # not the paper's C_a, which a quadratic scene leaves at its default and no term reads
    assert numerics.wind_stress(scene) != pytest.approx(ph.C_a * wind.speed, rel=0.1)
    linear = scenes.load("corner_coast")
    assert numerics.wind_stress(linear) == linear.physics.C_a * abs(linear.wind.speed)


def test_the_dem_takes_nares_marquis_and_its_coasts_are_frictionless():
    scene = scenes.load("nares_marquis")
    check_forcing(scene, "dem")
    assert coast_friction(scene) == 0.0
    assert coast_friction(scenes.load("corner_coast")) == scenes.load("corner_coast").coast.mu
    est = numerics.estimate(scene)
    assert est["count"] > 0 and est["seconds"] > 0


@pytest.mark.parametrize(
    "overrides, field",
    [
        (["coast.boundary=no_slip"], "coast.boundary"),
        (["ocean.kind=uniform", "ocean.u=0.1"], "ocean.kind"),
    ],
)
def test_the_dem_still_refuses_no_slip_and_a_current(overrides, field):
    with pytest.raises(scenes.SceneError) as err:
        dem.Simulation(scenes.load("straight_coast", overrides=overrides))
    assert err.value.field == field
    if field == "coast.boundary":
        assert "free_slip" in err.value.allowed and "contact point" in err.value.allowed


def test_pymunk_refuses_quadratic_drag_and_free_slip_in_its_own_words():
    for overrides, field in [
        ([f"{k}={v}" for k, v in QUADRATIC.items()], "physics.drag"),
        (["coast.boundary=free_slip"], "coast.boundary"),
    ]:
        with pytest.raises(scenes.SceneError) as err:
            PymunkSimulation(scenes.load("straight_coast", overrides=overrides))
        assert err.value.field == field and "pymunk" in err.value.allowed
