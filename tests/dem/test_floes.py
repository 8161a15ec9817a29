"""The seeded floe field and the fixed coast particles."""

import math

import numpy as np
import pytest

import scenes
from dem import floes
from dem.packing import coast_distance, max_overlap


def pair_overlap(x, y, r, period=0.0):
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    if period:
        dy -= period * np.round(dy / period)
    ov = r[:, None] + r[None, :] - np.hypot(dx, dy)
    np.fill_diagonal(ov, -np.inf)
    return ov.max()


@pytest.fixture(scope="module")
def corner():
    scene = scenes.load("corner_coast")
    return scene, floes.generate(scene, 0.8)


def test_corner_coast_gets_the_papers_824_floes(corner):
    scene, f = corner
    assert floes.floe_count(0.795, scene.ice.area(), 4000.0, 10000.0) == 824
    assert f.n == 824
    d = 2 * f.r
    assert d.min() >= 4000.0 and d.max() <= 10000.0
    # Achieved concentration: what the drawn diameters cover, near the target.
    assert f.concentration == pytest.approx(np.sum(np.pi * f.r**2) / scene.ice.area())
    assert f.concentration == pytest.approx(0.795, rel=0.03)


def test_corner_floes_do_not_overlap_and_stay_inside(corner):
    scene, f = corner
    assert pair_overlap(f.x, f.y, f.r) < 0.0
    x0, x1, y0, y1 = scene.ice.region
    tol = 1e-3  # m
    assert np.all(f.x - f.r >= x0 - tol) and np.all(f.x + f.r <= x1 + tol)
    assert np.all(f.y - f.r >= y0 - tol) and np.all(f.y + f.r <= y1 + tol)
    gap = scene.coast.geometry.signed_distance(f.x, f.y) - f.r
    assert gap.min() >= -tol


def test_the_field_is_a_function_of_the_seed(corner):
    scene, f = corner
    again = floes.generate(scene, 0.8)
    for a, b in zip((f.x, f.y, f.r), (again.x, again.y, again.r)):
        np.testing.assert_array_equal(a, b)
    other = floes.generate(scenes.load("free_drift", {"ice.seed": 7}), 0.8)
    base = floes.generate(scenes.load("free_drift"), 0.8)
    assert not np.array_equal(other.r, base.r)


def test_periodic_strip_uses_the_minimum_image():
    scene = scenes.load("straight_coast")
    f = floes.generate(scene, 0.8)
    P = scene.domain.periodic_y
    assert f.n == floes.floe_count(0.8, 112e3 * 112e3, 4000.0, 10000.0) == 246
    assert pair_overlap(f.x, f.y, f.r, P) < 0.0
    assert max_overlap(f.x, f.y, f.r, P, 0.0) == (0.0, 0)
    assert np.all((f.y >= 0) & (f.y < P))
    # Floes straddle the periodic ends: the strip has no wall there.
    assert np.any(f.y - f.r < 0) or np.any(f.y + f.r > P)
    assert np.all(f.x - f.r >= -1e-3) and np.all(f.x + f.r <= 112e3 + 1e-3)


def test_full_concentration_is_filled_to_max_fill():
    f = floes.generate(scenes.load("straight_coast"), 0.7)
    assert f.target_concentration == 0.7
    assert f.concentration == pytest.approx(0.7, rel=0.05)


def test_explicit_floes_are_used_as_given(two_floes):
    f = floes.generate(two_floes, 0.8)
    np.testing.assert_array_equal(f.x, [-3500.0, 3500.0])
    np.testing.assert_array_equal(f.r, [3000.0, 3000.0])
    np.testing.assert_array_equal(f.u, [0.2, -0.2])


def test_kernel_overlap_check_matches_brute_force():
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, 60e3, 300), rng.uniform(0, 60e3, 300)
    r = rng.uniform(2000, 5000, 300)
    worst, count = max_overlap(x, y, r, 0.0, 0.0)
    dx, dy = x[:, None] - x, y[:, None] - y
    ov = r[:, None] + r - np.hypot(dx, dy)
    iu = np.triu_indices(300, 1)
    assert count == np.sum(ov[iu] > 0)
    assert worst == pytest.approx(np.max(ov[iu] / np.minimum(r[:, None], r)[iu]))


def test_packing_coast_distance_is_the_scenes():
    g = scenes.load("corner_coast").coast.geometry
    rng = np.random.default_rng(5)
    pts = rng.uniform([-20e3, -20e3], [170e3, 330e3], size=(500, 2))
    mine = [coast_distance(px, py, g.segments, g.arcs, g.vertices)[0] for px, py in pts]
    np.testing.assert_allclose(mine, g.signed_distance(pts[:, 0], pts[:, 1]), atol=1e-6)


@pytest.mark.parametrize("name", ["corner_coast", "straight_coast"])
def test_coast_particles_line_the_coast(name):
    scene = scenes.load(name)
    cx, cy, cr = floes.coast_particles(scene, 2000.0, 500.0)
    # Their centres lie one radius on the land side, so their surfaces follow the coast line.
    sd = scene.coast.geometry.signed_distance(cx, cy)
    np.testing.assert_allclose(sd, -cr, atol=1e-3 * 1000.0)  # central-difference normals at joins
    step = np.hypot(np.diff(cx), np.diff(cy))
    if scene.domain.periodic_y:
        P = scene.domain.periodic_y
        assert len(cx) == round(P / 500.0)
        assert np.all((cy >= 0) & (cy < P))
        # Evenly spaced, across the periodic seam as well.
        order = np.sort(cy)
        gaps = np.diff(np.concatenate([order, [order[0] + P]]))
        np.testing.assert_allclose(gaps, 500.0, rtol=1e-9)
    else:
        # 500 m apart along the coast line; centres on a concave corner of radius R sit on a
        # circle of radius R + r_c, so they are up to (1 + r_c / R) times farther apart.
        R = scene.coast.corner_radius
        assert step.max() <= 500.0 * (1 + 1000.0 / R) * (1 + 1e-9)
        assert step.min() > 0.0
    # Neighbours overlap: the dip between two is small against floe overlaps.
    dip = 1000.0 - math.sqrt(1000.0**2 - (step.max() / 2) ** 2)
    assert dip < 40.0


def test_no_coast_particle_stands_into_the_water_at_a_sharp_corner():
    """nares_marquis' channel mouth has sharp corners pointing into the water: the particles
    near them take their depth below the coast as their radius, so none reaches past the coast
    line, and the packed floes (kept off the line) start without a coast contact."""
    import dem

    scene = scenes.load("nares_marquis")
    num = dem.numerics.DEMNumerics.from_scene(scene)
    rc = num.coast_particle_diameter / 2
    cx, cy, cr = floes.coast_particles(scene, num.coast_particle_diameter, num.coast_particle_spacing)
    depth = -scene.coast.geometry.signed_distance(cx, cy)
    assert np.all(depth >= cr * (1 - 1e-9))
    assert cr.max() == rc and 0.25 * rc <= cr.min() < rc  # only the corners' particles shrink
    # The surface still follows the coast away from the corners.
    assert np.mean(cr == rc) > 0.99
    field = floes.generate(scene, num.max_fill)
    gap = np.hypot(field.x[:, None] - cx, field.y[:, None] - cy) - field.r[:, None] - cr
    assert gap.min() > 0.0
