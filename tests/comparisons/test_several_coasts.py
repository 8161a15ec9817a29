"""Scenes with several coasts (issue 16): a closed basin with an island in it. Every method
keeps every particle, floe and ice cell on the water side, and the scene is validated."""

import numpy as np
import pytest

import scenes
from comparisons import metrics, runner

BASIN = [[0.0, 0.0], [100e3, 0.0], [100e3, 100e3], [0.0, 100e3]]
ISLAND = [[40e3, 40e3], [60e3, 40e3], [60e3, 60e3], [40e3, 60e3]]


def basin_with_island(**changes) -> scenes.Scene:
    data = {
        "scene": {"name": "basin_island"},
        "physics": {
            "rho": 910.0,
            "f": 1.44e-4,
            "C_a": 0.0126,
            "C_w": 0.652,
            "h_ice": 1.0,
            "alpha_deg": 22.5,
            "beta_deg": 22.5,
            "sin_phi": 0.3,
        },
        "wind": {"speed": 9.3, "zeta_deg": 45.0},
        "coasts": [
            {"points": BASIN, "closed": True, "land": "outside", "corner_radius": 10e3},
            {"points": ISLAND, "closed": True, "land": "inside", "corner_radius": 5e3},
        ],
        "ice": {
            "spacing": 10e3,
            "concentration": 0.8,
            "region": {"kind": "rectangle", "x": [5e3, 95e3], "y": [5e3, 95e3]},
            "floe_diameter": [6e3, 12e3],
            "seed": 3,
        },
        "time": {"t_end": 86400.0, "output_interval": 21600.0},
        "gates": [{"name": "east_of_island", "a": [60e3, 50e3], "b": [100e3, 50e3]}],
        "sph": {"C": 0.1},
        "grid": {"dx": 10e3},
    }
    for key, value in changes.items():
        data[key] = value
    return scenes.Scene.from_dict(data)


def test_basin_and_island_geometry():
    s = basin_with_island()
    g = s.coast.geometry
    d = g.signed_distance(np.array([50e3, 20e3, -5e3, 50e3]), np.array([50e3, 20e3, 50e3, 65e3]))
    assert d[0] < 0 and d[1] > 0 and d[2] < 0 and d[3] > 0  # island, water, beyond the basin, water
    assert len(s.coasts) == 2 and s.coasts[1].land == "left"  # counter-clockwise island: land on the left
    assert s.n_on_land > 0  # the region covers the island: clipped
    assert np.all(g.signed_distance(*s.particle_sites().T) >= 0.5 * s.ice.spacing * (1 - 1e-9))
    lines = g.lines(1000.0)
    assert len(lines) == 2 and all(np.allclose(line[0], line[-1]) for line in lines)


def test_crossing_coasts_and_bad_gates_are_refused():
    crossing = [[90e3, 50e3], [150e3, 50e3], [150e3, 60e3]]
    with pytest.raises(scenes.SceneError, match="meets coast 0") as err:
        basin_with_island(
            coasts=[
                {"points": BASIN, "closed": True, "land": "outside"},
                {"points": crossing, "land": "right", "corner_radius": 1e3},
            ]
        )
    assert err.value.field == "coasts[1].points"
    with pytest.raises(scenes.SceneError) as err:
        basin_with_island(gates=[{"name": "g", "a": [0.0, 0.0], "b": [0.0, 0.0]}])
    assert err.value.field == "gates[0].b"
    with pytest.raises(scenes.SceneError) as err:
        basin_with_island(coasts=[{"points": ISLAND, "land": "inside"}])
    assert err.value.field == "coasts[0].land"


@pytest.mark.slow
@pytest.mark.parametrize(
    "method,numerics",
    [("sph", {}), ("sph", {"stress": "implicit", "C": 1.0}), ("dem", {}), ("pymunk", {}), ("grid", {})],
)
def test_no_ice_on_land_in_a_basin_with_an_island(method, numerics):
    scene = basin_with_island()
    result = runner.execute(scene, method, {**scene.numerics(method), **numerics})
    assert result.status == "ok", result.reason
    gaps = metrics.coast_gaps(result)
    if method == "grid":  # cells: those holding ice must lie in the water
        gaps = np.where(result.fields["rho"] > 0, gaps, np.inf)
    assert np.nanmin(gaps) > 0, np.nanmin(gaps)
