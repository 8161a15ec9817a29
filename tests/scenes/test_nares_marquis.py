"""The nares_marquis scene (issue 26) against the SIMP source it is read from: the 1696 sites of
domain.f90's mask, the walls of boundary_domain.f90's, the constants of data_variables.f90."""

import numpy as np
import pytest

import scenes

# domain.f90's mask (21 x 21 cells of 30 km; cell (m, n) centred at x = -195 km + 30 km m,
# y = 525 km - 30 km n): the basin m = 2..11, n = 7..16 and the channel m = 6..7, n = 17..19.
SIMP_CELLS = [(m, n) for n in range(7, 17) for m in range(2, 12)] + [(m, n) for n in range(17, 20) for m in (6, 7)]


def simp_sites() -> np.ndarray:
    """initialize.f90's particle_placing: four sub-centres a side in every ice cell, m."""
    out = []
    for m, n in SIMP_CELLS:
        for k in range(4):
            for j in range(4):
                out.append(
                    (
                        -195000.0 + (-0.5 + m + (k + 0.5) / 4) * 30000.0,
                        525000.0 + (0.5 - n - (j + 0.5) / 4) * 30000.0,
                    )
                )
    return np.array(out)


def test_sites_are_simps_particles():
    scene = scenes.load("nares_marquis")
    ours = {tuple(np.round(p, 6)) for p in scene.particle_sites()}
    theirs = {tuple(np.round(p, 6)) for p in simp_sites()}
    assert len(theirs) == 1696
    assert ours == theirs
    assert scene.n_dropped == 0


def test_the_law_and_forcing_are_simps():
    scene = scenes.load("nares_marquis")
    rh = scene.rheology
    assert (rh.kind, rh.P_star, rh.C_strength, rh.e, rh.k_t, rh.delta_min) == (
        "elliptical",
        27500.0,
        20.0,
        2.0,
        0.0,
        2e-9,
    )
    ph = scene.physics
    assert (ph.drag, ph.rho_a, ph.C_da, ph.rho_w, ph.C_dw, ph.rho, ph.f) == (
        "quadratic",
        1.3,
        1.2e-3,
        1026.0,
        5.5e-3,
        900.0,
        0.0,
    )
    assert scene.time.t_end == 672 * 3600.0
    assert all(c.boundary == "free_slip" for c in scene.coasts)
    assert [g.name for g in scene.gates] == ["mouth"]


def test_the_channel_opens_to_the_sea_below_the_land():
    """SIMP's land beside the channel ends with its mask at y = -90 km: beyond it, water on every
    side (a coast's land would otherwise run on past its end along the last segment's normal)."""
    scene = scenes.load("nares_marquis")
    water = [(100e3, -120e3), (-100e3, -120e3), (0.0, -120e3), (0.0, -60e3), (0.0, 200e3)]
    land = [(100e3, -50e3), (-100e3, -50e3), (100e3, 0.0), (-160e3, 200e3), (160e3, 200e3)]
    for coast in scene.coasts:
        d = coast.geometry.signed_distance(*np.array(water).T)
        assert np.all(d > 0), d
    on_land = np.zeros(len(land), dtype=bool)
    for coast in scene.coasts:
        on_land |= coast.geometry.signed_distance(*np.array(land).T) < 0
    assert np.all(on_land)


@pytest.mark.parametrize(
    "override",
    [
        ["time.t_end=1.0", "time.output_interval=0.5"],
        ["time.t_end=1.0", "time.output_interval=0.5", "grid.solver=picard"],
    ],
)
def test_loads_with_short_ends(override):
    assert scenes.load("nares_marquis", override).time.t_end == 1.0
