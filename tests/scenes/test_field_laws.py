"""The sea-ice field's laws in a scene: [rheology], quadratic drag, a vortex wind, the ocean and
the coast's boundary law. Each bad value is refused naming the field, the value and what is
allowed; a scene that does not use them reads exactly as before."""

import copy
import math

import numpy as np
import pytest

import scenes


def _scene(**sections):
    data = copy.deepcopy(scenes.read_table("mehlmann_box")[0])
    for key, value in sections.items():
        section, _, name = key.partition("__")
        if value is None:
            data[section].pop(name, None)
        else:
            data[section][name] = value
    return scenes.Scene.from_dict(data)


@pytest.mark.parametrize(
    "key, value, says",
    [
        ("P_star", 0.0, "(0, 1e+07] N m^-2"),
        ("P_star", -1.0, "(0, 1e+07]"),
        ("P_star", float("nan"), "finite"),
        ("P_star", float("inf"), "finite"),
        ("P_star", "lots", "number"),
        ("e", 0.0, "(0, 100]"),
        ("e", -2.0, "(0, 100]"),
        ("k_t", -0.1, "[0, 1)"),
        ("k_t", 1.0, "[0, 1)"),
        ("delta_min", 0.0, "(0, 0.01] s^-1"),
        ("delta_min", -2e-9, "(0, 0.01]"),
        ("C_strength", -1.0, "[0, 100]"),
        ("kind", "hibler", "'mohr_coulomb', 'elliptical'"),
        ("regularisation", "smooth", "'max', 'sqrt', 'sum', 'tanh'"),
    ],
)
def test_bad_rheology_is_refused_by_name(key, value, says):
    with pytest.raises(scenes.SceneError) as err:
        _scene(**{f"rheology__{key}": value})
    assert err.value.field == f"rheology.{key}"
    assert says in err.value.allowed
    assert f"rheology.{key} = " in str(err.value)


def test_elliptical_keys_are_refused_with_mohr_coulomb():
    data = copy.deepcopy(scenes.read_table("straight_coast")[0])
    data["rheology"] = {"kind": "mohr_coulomb", "e": 2.0}
    with pytest.raises(scenes.SceneError) as err:
        scenes.Scene.from_dict(data)
    assert err.value.field == "rheology.e" and "sin_phi" in err.value.allowed


@pytest.mark.parametrize("missing", ["rho_a", "C_da", "rho_w", "C_dw"])
def test_quadratic_drag_needs_its_coefficients(missing):
    with pytest.raises(scenes.SceneError) as err:
        _scene(**{f"physics__{missing}": None})
    assert err.value.field == f"physics.{missing}"
    assert "required" in err.value.allowed


@pytest.mark.parametrize(
    "key, value", [("C_dw", 0.0), ("C_da", float("nan")), ("rho_w", -1026.0), ("rho_a", "air"), ("drag", "cubic")]
)
def test_bad_quadratic_drag_is_refused(key, value):
    with pytest.raises(scenes.SceneError) as err:
        _scene(**{f"physics__{key}": value})
    assert err.value.field == f"physics.{key}"


def test_quadratic_keys_are_refused_with_linear_drag():
    data = copy.deepcopy(scenes.read_table("straight_coast")[0])
    data["physics"]["C_dw"] = 5.5e-3
    with pytest.raises(scenes.SceneError) as err:
        scenes.Scene.from_dict(data)
    assert err.value.field == "physics.C_dw" and "quadratic" in err.value.allowed


@pytest.mark.parametrize(
    "key, value, field",
    [
        ("radius", 0.0, "wind.radius"),
        ("peak_speed", float("inf"), "wind.peak_speed"),
        ("convergence_deg", 120.0, "wind.convergence_deg"),
        ("center", [1.0], "wind.center"),
        ("center_velocity", [300.0, 0.0], "wind.center_velocity"),
        ("radius", None, "wind.radius"),
    ],
)
def test_bad_vortex_is_refused(key, value, field):
    with pytest.raises(scenes.SceneError) as err:
        _scene(**{f"wind__{key}": value})
    assert err.value.field == field


@pytest.mark.parametrize(
    "key, value, field",
    [
        ("kind", "tide", "ocean.kind"),
        ("speed", -0.01, "ocean.speed"),
        ("radius", None, "ocean.radius"),
        ("sense", "widdershins", "ocean.sense"),
        ("tilt", "maybe", "ocean.tilt"),
        ("u", 0.1, "ocean.u"),
    ],
)
def test_bad_ocean_is_refused(key, value, field):
    with pytest.raises(scenes.SceneError) as err:
        _scene(**{f"ocean__{key}": value})
    assert err.value.field == field


def test_coast_boundary_is_checked():
    with pytest.raises(scenes.SceneError) as err:
        _scene(coast__boundary="sticky")
    assert err.value.field == "coast.boundary"
    with pytest.raises(scenes.SceneError) as err:
        _scene(coast__mu=0.3)
    assert err.value.field == "coast.mu" and "no_slip" in err.value.allowed
    assert _scene(coast__boundary="free_slip").coast.mu == 0.0


def test_mehlmann_forcing_is_the_benchmarks():
    """The vortex and the gyre against the benchmark's own formulas (nextsimdg's AtmX/AtmY, OceanX/OceanY)."""
    s = scenes.load("mehlmann_box")
    L, day = 512e3, 86400.0
    rng = np.random.default_rng(3)
    x, y, t = rng.uniform(0, L, 50), rng.uniform(0, L, 50), rng.uniform(0, 2 * day, 50)
    cm = 256e3 + 51.2e3 * t / day
    scale = math.e / 100 * np.exp(-0.01e-3 * np.hypot(x - cm, y - cm)) * 1e-3
    a = math.radians(72.0)
    vmax = 30.0 / math.e
    ua = -scale * vmax * (math.cos(a) * (x - cm) + math.sin(a) * (y - cm))
    va = -scale * vmax * (-math.sin(a) * (x - cm) + math.cos(a) * (y - cm))
    u, v = s.wind.velocity(x, y, t)
    np.testing.assert_allclose(u, ua, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(v, va, rtol=1e-12, atol=1e-12)
    uw, vw = s.ocean.velocity(x, y)
    np.testing.assert_allclose(uw, 0.01 * (2 * y / L - 1), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(vw, 0.01 * (1 - 2 * x / L), rtol=1e-12, atol=1e-15)
    h = s.floe_thickness(x, y)
    np.testing.assert_allclose(h, 0.3 + 0.005 * (np.sin(6e-5 * x) + np.sin(3e-5 * y)), rtol=1e-14)
    assert s.rheology.elliptical and s.physics.quadratic and not s.wind.uniform
    # the strength of compact 0.3 m ice, and the largest bulk viscosity it allows
    assert s.rheology.strength(0.3, 1.0) == pytest.approx(8250.0)
    assert s.rheology.zeta_max(8250.0) == pytest.approx(8250.0 / 4e-9)


def test_a_vortex_has_no_single_direction():
    s = scenes.load("mehlmann_box")
    with pytest.raises(scenes.SceneError) as err:
        _ = s.wind.U
    assert err.value.field == "wind.kind"


def test_the_papers_scenes_read_as_before():
    """No new section, key or default reaches a scene that does not use the new laws."""
    for name in ("straight_coast", "corner_coast", "strait", "free_drift", "two_floes"):
        s = scenes.load(name)
        d = s.to_dict()
        assert "rheology" not in d and "ocean" not in d
        assert set(d["physics"]) == {"rho", "f", "C_a", "C_w", "h_ice", "alpha_deg", "beta_deg", "sin_phi"}
        assert set(d["wind"]) == {"speed", "zeta_deg"}
        assert not s.rheology.elliptical and s.ocean.at_rest and s.wind.uniform
        assert s.physics.drag == "linear"


def test_overrides_reach_the_new_keys():
    s = scenes.load("straight_coast", overrides=["rheology.kind=elliptical", "rheology.e=1.8"])
    assert s.rheology.elliptical and s.rheology.e == 1.8
    with pytest.raises(scenes.SceneError) as err:
        scenes.load("straight_coast", overrides=["rheology.k_t=1.5"])
    assert err.value.field == "rheology.k_t"


@pytest.mark.parametrize("method", ["dem", "pymunk"])
def test_the_discrete_methods_refuse_the_field_laws_by_name(method):
    """Both refuse a current; pymunk also quadratic drag and free slip, which the DEM takes
    (tests/dem/test_field_laws.py), and the DEM no slip."""
    from comparisons.methods import simulation_class

    cls = simulation_class(method)
    cases = [(["ocean.kind=uniform", "ocean.u=0.1"], "ocean.kind")]
    if method == "pymunk":
        cases += [
            (
                [
                    "physics.drag=quadratic",
                    "physics.rho_a=1.3",
                    "physics.C_da=1.2e-3",
                    "physics.rho_w=1026",
                    "physics.C_dw=5.5e-3",
                ],
                "physics.drag",
            ),
            (["coast.boundary=free_slip"], "coast.boundary"),
        ]
    else:
        cases += [(["coast.boundary=no_slip"], "coast.boundary")]
    for overrides, field in cases:
        with pytest.raises(scenes.SceneError) as err:
            cls(scenes.load("straight_coast", overrides=overrides))
        assert err.value.field == field


@pytest.mark.parametrize("name", ["mehlmann_box", "straight_coast", "strait"])
def test_a_scene_reads_back_from_its_own_dict(name):
    """A run writes its scene as plain data and a resume or a cached read loads it again."""
    s = scenes.load(name, overrides=["rheology.kind=elliptical"] if name == "strait" else [])
    again = scenes.Scene.from_dict(s.to_dict())
    assert again.physical_key() == s.physical_key()
