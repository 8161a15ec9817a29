"""Scene files load, hold the paper's numbers, and the coast geometry is right."""

import math

import numpy as np
import pytest

import scenes


@pytest.mark.parametrize("name", scenes.available())
def test_every_shipped_scene_loads(name):
    s = scenes.load(name)
    assert s.name == name
    assert len(s.particle_sites()) > 0
    assert s.time.output_times()[0] == 0 and s.time.output_times()[-1] == s.time.t_end


def test_shipped_scene_names():
    assert {"straight_coast", "corner_coast", "free_drift", "two_floes"} <= set(scenes.available())


def test_straight_coast_is_the_papers():
    s = scenes.load("straight_coast")
    p = s.physics
    assert (p.rho, p.f, p.C_w, p.C_a, p.h_ice, p.alpha_deg, p.beta_deg, p.sin_phi) == (
        910.0,
        1.44e-4,
        0.652,
        0.0126,
        1.0,
        22.5,
        22.5,
        0.3,
    )
    assert (s.wind.speed, s.wind.zeta_deg) == (9.3, 45.0)
    sites = s.particle_sites()
    assert sites.shape == (256, 2)
    assert s.ice.spacing == 7000.0 and s.domain.periodic_y == 112000.0
    # Free edge at x = 0, coast at x = 112 km: the last column touches the wall at Delta/2.
    assert sites[:, 0].min() == 3500.0 and sites[:, 0].max() == 108500.0
    d = s.coast.geometry.signed_distance(sites[:, 0], sites[:, 1])
    assert d.min() == pytest.approx(3500.0)
    assert s.coast.mu == 0.3  # mu = sin(phi)


def test_corner_coast_reconstruction():
    s = scenes.load("corner_coast")
    sites = s.particle_sites()
    # 20 x 42 = 840 sites; the one in the rounded concave corner is dropped.
    assert len(sites) == 839 and s.n_dropped == 1
    g = s.coast.geometry
    assert len(g.segments) == 3 and len(g.arcs) == 2
    concave, convex = g.arcs
    assert concave[5] == -1 and convex[5] == 1
    assert concave[:3] == pytest.approx([142e3 - 7.1e3, 298.2e3 - 7.1e3, 7.1e3])
    assert convex[:3] == pytest.approx([7.1e3, 298.2e3 + 7.1e3, 7.1e3])
    # The probe lies inside the ice, 2 km from the east coast.
    (probe,) = s.probes
    assert (probe.x, probe.y) == (140e3, 220e3)
    assert g.signed_distance(probe.x, probe.y)[0] == pytest.approx(2000.0)


def test_sharp_corners_switch_off_rounding():
    s = scenes.load("corner_coast", ["coast.corners=sharp"])
    g = s.coast.geometry
    # The concave corner becomes a pseudo-normal vertex, the convex one a point contact.
    assert len(g.vertices) == 1 and len(g.arcs) == 1 and g.arcs[0][2] == 0.0
    assert len(s.particle_sites()) == 840


@pytest.mark.parametrize("corners", ["rounded", "sharp"])
def test_signed_distance_against_brute_force(corners):
    """The nearest-primitive distance equals the distance to a dense sampling of the coast,
    and its sign matches the land described in the scene file."""
    s = scenes.load("corner_coast", [f"coast.corners={corners}"])
    g = s.coast.geometry
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-60e3, 200e3, 4000), rng.uniform(150e3, 400e3, 4000)])
    d = g.signed_distance(pts[:, 0], pts[:, 1])
    dense = g.sample(20.0)
    brute = np.min(np.hypot(pts[:, 0, None] - dense[None, :, 0], pts[:, 1, None] - dense[None, :, 1]), axis=1)
    assert np.allclose(np.abs(d), brute, atol=25.0)
    x, y = pts[:, 0], pts[:, 1]
    land_sharp = (x > 142e3) | ((x > 0) & (y > 298.2e3))
    far = brute > 7.1e3 * (1 - 1 / math.sqrt(2)) + 100  # away from where rounding moves the land
    assert np.all((d[far] < 0) == land_sharp[far])


def test_overrides_apply_and_are_validated():
    s = scenes.load("straight_coast", {"sph.C": 0.03, "wind.speed": 5.0, "coast.corners": "sharp"})
    assert s.numerics("sph")["C"] == 0.03 and s.wind.speed == 5.0 and s.coast.corners == "sharp"
    key, value = scenes.parse_override("sph.dt=auto")
    assert (key, value) == ("sph.dt", "auto")
    assert scenes.parse_override("sph.eta_max=5e9") == ("sph.eta_max", 5e9)
    assert scenes.parse_override("ice.velocity=[0.1, 0]") == ("ice.velocity", [0.1, 0])


def test_physical_key_ignores_method_numerics():
    a = scenes.load("straight_coast", ["sph.C=0.03"]).physical_key()
    b = scenes.load("straight_coast", ["dem.K1=1e6"]).physical_key()
    c = scenes.load("straight_coast", ["wind.speed=5.0"]).physical_key()
    assert a == b != c


def test_output_times_include_the_end():
    t = scenes.TimeSpec(t_end=10.0, output_interval=3.0).output_times()
    assert list(t) == [0.0, 3.0, 6.0, 9.0, 10.0]


def test_boxes_are_read_validated_and_kept_in_the_scene_key():
    s = scenes.load("corner_coast")
    jammed = {b.name: b for b in s.boxes}["jammed"]
    assert (jammed.x, jammed.y) == ((100e3, 135e3), (150e3, 298e3))
    assert bool(jammed.contains(120e3, 200e3)) and not bool(jammed.contains(135e3, 200e3))
    assert '"boxes"' in s.physical_key()
    data, _ = scenes.read_table("corner_coast")
    for bad, field in (
        ({"name": "b", "x": [1.0, 0.0], "y": [0.0, 1.0]}, "boxes[0].x"),
        ({"name": "b", "x": [0.0], "y": [0.0, 1.0]}, "boxes[0].x"),
        ({"name": "b", "x": [0.0, 1.0], "y": [0.0, 1.0], "z": 1}, "boxes[0]"),
    ):
        with pytest.raises(scenes.SceneError) as err:
            scenes.Scene.from_dict({**data, "boxes": [bad]})
        assert field in str(err.value)


def test_a_method_can_have_its_own_end_time():
    s = scenes.load("straight_coast")
    assert s.time.t_end == 72000.0 and dict(s.time.t_end_by_method) == {"dem": 1036800.0}
    assert s.for_method("dem").time.t_end == 1036800.0 and s.for_method("sph").time.t_end == 72000.0
    # The view a method runs has no other method's end, so SPH's key ignores the DEM's end time.
    assert (
        s.for_method("sph").physical_key()
        == scenes.load("straight_coast", ["time.t_end_dem=5e5"]).for_method("sph").physical_key()
    )
    # An override of time.t_end ends every method there, unless a method's end is overridden too.
    short = scenes.load("straight_coast", ["time.t_end=3600"])
    assert short.for_method("dem").time.t_end == 3600.0
    both = scenes.load("straight_coast", ["time.t_end=3600", "time.t_end_dem=7200"])
    assert both.for_method("dem").time.t_end == 7200.0
    for bad, field in ((["time.t_end_dem=-1"], "time.t_end_dem"), (["time.t_end_foo=1"], "time.t_end_foo")):
        with pytest.raises(scenes.SceneError) as err:
            scenes.load("straight_coast", bad)
        assert err.value.field == field


def test_strait_is_a_basin_feeding_a_channel_with_a_gate_across_its_mouth():
    s = scenes.load("strait")
    assert (s.wind.speed, s.wind.zeta_deg, s.physics.h_ice) == (5.3, -90.0, 1.0)  # Marquis et al. (2024)
    sites = s.particle_sites()
    assert 500 < len(sites) < 1500 and s.n_on_land > 0  # the funnel's land corners are clipped
    g = s.coast.geometry
    # the channel is 40 km wide: water between x = 55 and 95 km, land beyond, below its mouth
    d = g.signed_distance(np.array([54e3, 56e3, 75e3, 94e3, 96e3]), np.full(5, 50e3))
    assert d[0] < 0 and d[4] < 0 and np.all(d[1:4] > 0)
    assert d[2] == pytest.approx(20e3)
    (gate,) = s.gates
    assert gate.normal == pytest.approx((0.0, -1.0))  # positive down the channel
    ends = g.signed_distance(np.array([gate.a[0], gate.b[0]]), np.array([gate.a[1], gate.b[1]]))
    assert np.all(ends < -3 * s.ice.spacing)  # from land to land, beyond the kernel's reach
    assert np.all(sites[:, 1] > gate.a[1])  # the ice starts upstream of the gate


def test_a_table_of_an_array_is_overridden_by_its_index():
    """``coasts.<i>.key`` and ``gates.<i>.key`` (the regime map's channel widths): the new value is
    validated like the file's, and a missing index or key path is refused naming the key."""
    west = [[0.0, 400e3], [0.0, 150e3], [65e3, 100e3], [65e3, -150e3]]
    s = scenes.load("strait", ["coasts.0.points=" + str(west), "gates.0.b=[45000.0, 90000.0]"])
    assert s.coasts[0].points[2] == (65e3, 100e3) and s.gates[0].b == (45e3, 90e3)
    assert s.coasts[1].points == scenes.load("strait").coasts[1].points
    for bad in (
        "coasts.2.points=[[0.0, 0.0], [1.0, 1.0]]",
        "coasts.points=[[0.0, 0.0], [1.0, 1.0]]",
        "gates.0=1",
        "probes.x.y=1",
    ):
        with pytest.raises(scenes.SceneError, match="by its index") as err:
            scenes.load("strait", [bad])
        assert err.value.field == bad.split("=")[0]
    with pytest.raises(scenes.SceneError) as err:  # a crossing coast is refused as in the file
        scenes.load("strait", ["coasts.0.points=[[0.0, 400000.0], [200000.0, 100000.0]]"])
    assert err.value.field.startswith("coasts[")
