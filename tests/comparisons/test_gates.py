"""Gate fluxes (issue 16): uniform ice in free drift across a gate gives rho h c (v.n) L, the sign
follows the gate's direction, a gate beyond the ice sees nothing, and the mass through a gate is
the mass that left one side of it."""

import math

import numpy as np
import pytest
from scipy.special import erf

import analytic
import scenes
from comparisons import gates, metrics, output, probes, runner

L = 12 * 7000.0  # the patch: 12 x 12 lattice sites at Delta = 7 km
MID = L / 2


def drift_scene(gates_, t_end=6 * 3600.0, concentration=0.8, **changes) -> scenes.Scene:
    data = scenes.read_table("free_drift")[0]
    data["ice"]["region"] = {"kind": "rectangle", "x": [0.0, L], "y": [0.0, L]}
    data["ice"]["concentration"] = concentration
    data["time"] = {"t_end": t_end, "output_interval": 1800.0}
    data["gates"] = gates_
    data["grid"] = {"dx": 7000.0}
    data.update(changes)
    return scenes.Scene.from_dict(data)


# A gate of 2 Delta through the middle of the patch, crossing it northward (a -> b points west,
# so its left is south: the drift, north-east, counts negative through it) and its reverse.
CROSS = {"name": "cross", "a": [MID + 7000.0, MID], "b": [MID - 7000.0, MID]}
REVERSE = {"name": "reverse", "a": [MID - 7000.0, MID], "b": [MID + 7000.0, MID]}
BEYOND = {"name": "beyond", "a": [-60e3, -40e3], "b": [-40e3, -60e3]}


@pytest.fixture(scope="module", params=["sph", "grid"])
def drift(request):
    scene = drift_scene([CROSS, REVERSE, BEYOND])
    return runner.execute(scene, request.param)


def test_uniform_drift_gives_the_analytic_flux(drift):
    """After 6 h (the spin-up e-folds in rho h / (C_w cos beta) = 20 min) the pack drifts at the
    analytic free-drift velocity and the gate, 2 Delta long and more than 3 Delta from the edges,
    sees uniform ice. Tolerance 0.5 %: the kernel sum of a lattice is 1 to ~1e-4 (Poisson summation,
    exp(-pi^2)), the 3 h cut-off drops 1.2e-4, the drift error of the methods is below 1e-3 (the
    free-drift summary); the grid is exact inside a uniform field."""
    scene = drift.scene
    s = gates.series(drift)["cross"]
    u, v = analytic.free_drift_velocity(scene.physics, scene.wind, concentration=scene.ice.concentration)
    g = scene.gates[0]
    vn = u * g.normal[0] + v * g.normal[1]
    expect = scene.physics.rho * scene.physics.h_ice * scene.ice.concentration * vn * g.length
    assert vn < 0  # the drift has a northward component: it crosses the gate to its right
    late = drift.t >= 3 * 3600.0
    assert np.allclose(s["mass_flux"][late], expect, rtol=5e-3), (s["mass_flux"][late], expect)
    area = scene.ice.concentration * vn * g.length
    assert np.allclose(s["area_flux"][late], area, rtol=5e-3)


def test_sign_follows_the_gate_and_a_gate_beyond_the_ice_sees_nothing(drift):
    s = gates.series(drift)
    assert np.allclose(s["reverse"]["mass_flux"], -s["cross"]["mass_flux"], rtol=1e-12, atol=1e-9)
    assert np.max(np.abs(s["cross"]["mass_flux"])) > 1e5
    assert np.all(s["beyond"]["mass_flux"] == 0.0)


@pytest.mark.parametrize("method", ["sph", "grid"])
def test_mass_through_a_gate_is_the_mass_that_left_its_side(method):
    """A gate right across the patch (reaching 4 Delta beyond it on both sides): its time integral
    equals the change of the mass south of its line, computed from the snapshots alone. For SPH,
    the smoothed mass sum_j m_j Phi(s_j), Phi the kernel's marginal across the line (the identity
    is exact for a line the particles never pass the ends of); for the grid, the mass of the
    cells whose centres lie south (the line is a row of cell faces; the bilinear flux there is
    the mean of the two cells' fluxes, the grid's own face flux is upwind: they agree in the
    uniform interior and differ at the pack's flanks). From 2 h on (the spin-up, e-folding in
    20 min, would otherwise bias a trapezoidal integral over 30-min outputs by ~1 %) the flux is
    nearly constant: 0.1 % for SPH (the trapezoidal rule), 0.2 % for the grid (measured 0.05 %)."""
    line = {"name": "line", "a": [L + 28e3, MID], "b": [-28e3, MID]}  # left of a -> b is south
    scene = drift_scene([line], t_end=12 * 3600.0)
    result = runner.execute(scene, method)
    s = gates.series(result)["line"]
    h = scene.ice.spacing
    if method == "sph":
        m = probes.particle_masses(result)
        # Marginal of W = exp(-r^2/h^2)/(pi h^2) across a line: a normal law of sigma = h / sqrt(2).
        south = [float(np.sum(m * 0.5 * (1 + erf(-(y - MID) / h)))) for y in result.fields["y"]]
    else:
        assert (MID - result.params["lattice"]["y0"]) % result.params["lattice"]["dx"] == 0
        south = [float(np.sum(m[y < MID])) for m, y in zip(result.fields["mass"], result.fields["y"])]
    k = int(np.searchsorted(result.t, 2 * 3600.0))
    through = gates.time_integral(result.t[k:], s["mass_flux"][k:])
    assert through < 0 and abs(through) > 0.03 * south[0]  # rows of the pack crossed northward
    tol = 1e-3 if method == "sph" else 2e-3
    assert math.isclose(through, south[-1] - south[k], rel_tol=tol), (through, south[-1] - south[k])


def test_gates_csv_and_summary_hold_the_series(tmp_path, drift):
    summary = metrics.summarize(drift)
    output.write_run(drift, summary, tmp_path / "run", "test")
    import pandas as pd

    table = pd.read_csv(tmp_path / "run" / "gates.csv")
    assert list(table.columns) == ["t_s", "gate", "area_flux_m2_s", "mass_flux_kg_s"]
    cross = table[table.gate == "cross"]
    s = gates.series(drift)["cross"]
    assert np.allclose(cross.mass_flux_kg_s, s["mass_flux"]) and np.allclose(cross.t_s, drift.t)
    item = summary["gates"]["cross"]
    # recomputed from the CSV alone
    assert math.isclose(item["mass_through_kg"], np.trapezoid(cross.mass_flux_kg_s, cross.t_s), rel_tol=1e-9)
    assert math.isclose(item["mass_flux_mean_last_day_kg_s"], cross.mass_flux_kg_s.mean(), rel_tol=1e-9)
    assert item["arch_regime"] == "undecided"  # 6 h: shorter than the first day


def test_the_free_drift_flux_of_a_gate():
    # the strait with the elliptical law's drag: rho_i h A |u_fd . n| L, the quadratic free drift
    # down the channel (the wind is along -y, the gate across it; f and the turning angles set to
    # zero, so the drift is along the wind at sqrt(rho_a C_da / (rho_w C_dw)) |U_a|)
    sc = scenes.load(
        "strait",
        [
            "physics.drag=quadratic",
            "physics.rho_a=1.3",
            "physics.C_da=1.2e-3",
            "physics.rho_w=1026.0",
            "physics.C_dw=5.5e-3",
            "physics.alpha_deg=0.0",
            "physics.beta_deg=0.0",
            "ice.concentration=1.0",
            "physics.f=0.0",
        ],
    )
    gate = sc.gates[0]
    ph = sc.physics
    speed = math.hypot(sc.wind.U, sc.wind.V) * math.sqrt(ph.rho_a * ph.C_da / (ph.rho_w * ph.C_dw))
    normal_part = abs(sc.wind.U * gate.normal[0] + sc.wind.V * gate.normal[1]) / math.hypot(sc.wind.U, sc.wind.V)
    expect = ph.rho * ph.h_ice * speed * normal_part * gate.length
    assert gates.free_drift_flux(sc, gate) == pytest.approx(expect, rel=1e-12)
    assert gates.free_drift_flux(sc, gate, floes=True) == pytest.approx(expect, rel=1e-12)  # A = 1 already
