"""The grid method against what must hold: free drift, the straight coast (Eqs. 39, 41), mass
conservation, no ice on land, mirror symmetry, checkpoints and threads bit for bit, refusals of
bad input and the detection of blow-ups."""

from __future__ import annotations

import functools
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import grid
import scenes
from comparisons import edges, metrics, runner

CORNER_COARSE = ["ice.spacing=14200.0", "coast.corner_radius=14200.0", "time.output_interval=10800.0"]


def run(name, sets=(), numerics=None):
    scene = scenes.load(name, list(sets))
    result = runner.execute(scene, "grid", numerics)
    return result, metrics.summarize(result)


@pytest.fixture(scope="module")
def straight():
    return run("straight_coast")


@pytest.fixture(scope="module")
def corner():
    return run("corner_coast", CORNER_COARSE + ["time.t_end=172800.0"])


def test_free_drift_is_exact():
    result, s = run("free_drift", ["time.t_end=43200.0"], {"tol": 1e-10})
    assert s["status"] == "ok"
    # backward Euler's steady state is the exact balance; spin-up from rest has decayed
    assert s["drift_rel_error"] < 1e-7
    assert abs(s["mass_rel_change"]) < 1e-13


def test_straight_coast_against_eqs_41_and_39(straight):
    result, s = straight
    assert s["status"] == "ok"
    assert s["v_rel_error_late"] < 0.01  # within 1 % of Eq. 41 at dx = 7 km
    assert s["p_slope_rel_error"] < 0.03  # and dP/dx within 3 % of Eq. 39
    assert s["last_change_max_m_per_s"] <= 1e-5  # every step taken converged to grid.tol
    assert abs(s["mass_rel_change"]) < 1e-13


def test_straight_coast_error_falls_with_the_cell_size(straight):
    _, fine = straight
    _, coarse = run("straight_coast", ["grid.dx=14000.0"])
    assert coarse["status"] == "ok"
    assert fine["v_rel_error_late"] < coarse["v_rel_error_late"]


def test_corner_mass_conserved_and_no_ice_on_land(corner):
    result, s = corner
    assert s["status"] == "ok", s["reason"]
    mass = result.fields["mass"].sum(axis=1)
    # the outputs' mass changes by the round-off removed below the face threshold only (reported,
    # and itself a round-off share: below 1e-10), and the transport conserves the rest to 1e-13
    assert 0.0 <= s["mass_removed_rel"] < 1e-10
    assert np.all(np.abs(mass / mass[0] - 1) < 1e-12 + s["mass_removed_rel"])
    assert abs(s["mass_rel_change"]) < 1e-13
    sim = grid.Simulation(result.scene)  # the same lattice: its land cells are not output
    dist = result.scene.coast.geometry.signed_distance(result.fields["x"][0], result.fields["y"][0])
    assert np.all(dist > 0)  # every output cell is sea
    assert sim.n == result.n
    assert s["min_coast_gap_seen_m"] > 0
    assert np.all(result.fields["rho"] >= 0)
    empty = result.fields["rho"] == 0
    for k in ("u", "v", "p"):
        assert np.all(result.fields[k][empty] == 0)


def test_a_step_that_does_not_converge_is_halved_and_every_step_taken_converged(corner):
    # The corner's pack jams against the coast; there the Picard iteration does not converge at
    # the 1 h step (the old solver took such steps at grid.max_iter), so the controller halves
    # them, reports it, and lets the step grow back to grid.dt_max once the solve is easy.
    _, s = corner
    assert s["status"] == "ok"
    assert s["halvings_unconverged"] > 0 and s["halvings"] >= s["halvings_unconverged"]
    assert s["iterations_halved_attempts"] > 0
    assert s["last_change_max_m_per_s"] <= 1e-5  # grid.tol: no step was taken unconverged
    assert s["iterations_max"] <= 60
    assert s["dt_min_s"] < 3600.0 and s["dt_max_s"] == 3600.0


def test_corner_probe_and_edge_read_the_grid(corner):
    result, s = corner
    probe = s["probes"]["P140_220"]
    assert probe["covered_fraction"] == 1.0
    assert 0 < probe["peak_speed"] < 0.3
    width = edges.edge_width(result, -1)
    assert 0 < width < 10 * result.params["dx"]


#: a tight nonlinear tolerance, so that the solve's own error is far below the symmetry tolerances
MIRROR_NUMERICS = {"tol": 1e-11, "max_iter": 400}


@functools.lru_cache(maxsize=1)
def _mirror_run():
    """No Coriolis, no turning angles, wind towards a coast to the north, 12 h."""
    sets = [
        "physics.f=0.0",
        "physics.alpha_deg=0.0",
        "physics.beta_deg=0.0",
        "wind.zeta_deg=90.0",
        "coast.points=[[-100000.0, 28000.0], [130000.0, 28000.0]]",
        'coast.land="left"',
        "time.t_end=43200.0",
        'ice.region={kind="rectangle", x=[0.0, 28000.0], y=[0.0, 21000.0]}',
    ]
    data, label = scenes.read_table("free_drift")
    scene = scenes.Scene.from_dict(scenes.apply_overrides(data, sets), source=label)
    return scene, runner.execute(scene, "grid", MIRROR_NUMERICS)


def _assert_mirrored(scene, result, k_out):
    x, y = result.fields["x"][k_out], result.fields["y"][k_out]
    u, v, rho = result.fields["u"][k_out], result.fields["v"][k_out], result.fields["rho"][k_out]
    mid = 14000.0
    key = {(round(a), round(b)): k for k, (a, b) in enumerate(zip(x, y))}
    scale = np.abs(v).max()
    for k, (a, b) in enumerate(zip(x, y)):
        m = key[(round(2 * mid - a), round(b))]
        assert abs(rho[k] - rho[m]) <= 1e-7 * rho.max()
        if min(rho[k], rho[m]) < 1e-6 * scene.rho_pack:
            continue  # the upwind tail of open water: round-off decides where it is exactly zero
        assert abs(u[k] + u[m]) <= 1e-6 * scale
        assert abs(v[k] - v[m]) <= 1e-6 * scale


def test_mirror_symmetry():
    """The flow must be mirror-symmetric about the ice field's vertical midline (see _mirror_run),
    at every output of the 12 h (25 half-hourly outputs, the pack compressed against the coast from
    about 5 h and spreading into the open water beside it at 11.5-12 h). Round-off mass below the
    face threshold, which used to break the symmetry in the last step, is removed after every step
    (grid/solver.py ``_step``), and the removed mass is a round-off share of the total."""
    scene, result = _mirror_run()
    assert result.status == "ok"
    assert result.fields["rho"][-1].max() > scene.rho_pack  # compressed against the coast: stress acts
    for k_out in range(len(result.t)):
        _assert_mirrored(scene, result, k_out)
    assert 0.0 < result.diagnostics["mass_removed_rel"] < 1e-9


def test_checkpoint_resumes_bit_for_bit():
    scene = scenes.load("corner_coast", CORNER_COARSE + ["time.t_end=21600.0"])
    a = grid.Simulation(scene)
    a.advance(21600.0, 10**6)
    b = grid.Simulation(scene)
    b.advance(21600.0, a.steps // 2)  # stopped after a number of steps: a's path, halvings and all
    assert 0 < b.t < 21600.0 and b.ist[3] > 0  # the step controller's state is part of the checkpoint
    saved = {k: np.copy(v) for k, v in b.state().items()}
    c = grid.Simulation(scene)
    c.restore(saved)
    c.advance(21600.0, 10**6)
    fa, fc = a.fields(), c.fields()
    for k in fa:
        assert np.array_equal(fa[k], fc[k]), k
    assert a.steps == c.steps


def test_same_bits_on_one_and_two_threads(tmp_path):
    code = (
        "import sys, numpy as np, scenes, grid;"
        "s = grid.Simulation(scenes.load('corner_coast', sys.argv[2:]));"
        "s.advance(21600.0, 10**6); f = s.fields();"
        "np.savez(sys.argv[1], **f)"
    )
    outs = []
    for k in (1, 2):
        env = {
            **os.environ,
            "NUMBA_NUM_THREADS": str(k),
            "OPENBLAS_NUM_THREADS": str(k),
            "OMP_NUM_THREADS": str(k),
        }
        path = tmp_path / f"t{k}.npz"
        subprocess.run([sys.executable, "-c", code, str(path)] + CORNER_COARSE, env=env, check=True)
        outs.append(np.load(path))
    for key in outs[0].files:
        assert np.array_equal(outs[0][key], outs[1][key]), key


@pytest.mark.parametrize(
    "key,value,field",
    [
        ("grid.dx", -1.0, "grid.dx"),
        ("grid.advection", '"lax"', "grid.advection"),
        ("grid.coast_bc", '"free"', "grid.coast_bc"),
        ("grid.margin", 1000.0, "grid.margin"),
        ("grid.box", "[0.0, 142000.0, 0.0, 300000.0]", "grid.box"),
        ("grid.dt_max", 0.0, "grid.dt_max"),
        ("grid.unknown", 1.0, "grid.unknown"),
    ],
)
def test_bad_input_is_refused_naming_the_field(key, value, field):
    scene = scenes.load("corner_coast", [f"{key}={value}"])
    with pytest.raises(scenes.SceneError) as err:
        grid.Simulation(scene)
    assert err.value.field == field


def test_period_must_be_whole_cells():
    with pytest.raises(scenes.SceneError) as err:
        grid.Simulation(scenes.load("straight_coast", ["grid.dx=5000.0"]))
    assert err.value.field == "grid.dx"


@pytest.mark.parametrize(
    "sets,why",
    [
        (["grid.max_speed=0.01"], "grid.max_speed"),
        (["grid.gamma=1.0"], "rho_max"),
        # one iteration cannot converge a step from rest even at dt_max / 2^10: halved, then stopped
        (["grid.max_iter=1"], "did not converge: largest velocity change"),
    ],
)
def test_blow_ups_are_caught_with_step_time_and_reason(sets, why):
    result, s = run("corner_coast", CORNER_COARSE + ["time.t_end=86400.0"] + sets)
    assert s["status"] == "unstable"
    assert why in s["reason"]
    assert s["reason"].startswith("step ") and " t = " in s["reason"] and "dt = " in s["reason"]
    assert len(result.t) >= 1  # the outputs up to the failure are kept


def test_limited_advection_keeps_a_translating_edge_sharper_than_upwind():
    widths = {}
    for scheme in ("upwind", "mc"):
        result, s = run(
            "free_drift",
            [
                "time.t_end=43200.0",
                "time.output_interval=21600.0",
                'ice.region={kind="rectangle", x=[0.0, 70000.0], y=[0.0, 70000.0]}',
            ],
            {"advection": scheme},
        )
        assert s["status"] == "ok"
        assert abs(s["mass_rel_change"]) < 1e-13
        assert np.all(result.fields["rho"] >= 0)
        widths[scheme] = edges.edge_width(result, -1)
    assert widths["mc"] < widths["upwind"]
    assert math.isfinite(widths["mc"])


def test_the_estimate_bounds_what_a_run_allocates():
    # grid.numerics.estimate is what comparisons.budget checks before a grid run is built
    from comparisons import budget

    scene = scenes.load("straight_coast")
    demand = budget.estimate(scene, "grid")
    sim = grid.Simulation(scene)
    assert demand.what == "cells" and sim.n <= demand.count == sim.mesh.nx * sim.mesh.ny
    arrays = [a for v in vars(sim).values() for a in (v if isinstance(v, tuple) else (v,)) if isinstance(a, np.ndarray)]
    arrays += [a for a in vars(sim.work).values() if isinstance(a, np.ndarray)]
    assert sum(a.nbytes for a in arrays) <= demand.bytes
    assert demand.steps == math.ceil(scene.time.t_end / 3600.0) and demand.lengths == {"grid.dx": 7000.0}


def test_initial_ice_is_the_pack_density_over_the_region():
    """The cells of the initial field hold rho_0 = rho_ice * concentration (the SPH's density), and
    the total mass is rho_0 h times the region's area (less what falls on land)."""
    scene = scenes.load("corner_coast", CORNER_COARSE)
    sim = grid.Simulation(scene)
    full = sim.rho[sim.rho > 0]
    assert np.isclose(np.median(full), scene.rho_pack)
    area = scene.ice.area()
    assert abs(sim.rho.sum() * sim.mesh.dx**2 + sim.dropped - scene.rho_pack * area) < 1e-9 * scene.rho_pack * area


def test_the_auto_box_follows_a_channel_downwind_to_its_end():
    """Pack squeezed into a channel outruns free drift (the strait at dx = 2.5 km: 0.26 m/s against
    0.095, its front 1.55 free-drift distances in 5.8 days), so in a scene of several coasts the
    automatic box reaches the coasts' extent on the sides the free drift points out of: the
    strait's wind blows south down its channel, whose coasts end at y = -150 km; the box stops
    short of their northern ends (upwind) and of the single corner coast's 1000 km."""
    from grid.numerics import GridNumerics

    strait = scenes.load("strait", {"grid.dx": 10000.0})
    num = GridNumerics.from_scene(strait)
    u, v = scenes.free_drift_velocity(strait.physics, strait.wind, mass_per_area=strait.rho_pack * strait.physics.h_ice)
    assert v < 0 and abs(v) > abs(u)
    x0, x1, y0, y1 = strait.ice.bounds()
    assert num.y0 <= -150e3 < num.y0 + num.dx  # the channel's end, to a cell
    assert num.y0 + num.ny * num.dx < 400e3  # not the coasts' north end
    assert num.y0 + num.ny * num.dx >= y1 + num.margin  # the free-drift margin upwind
    assert num.x0 <= x0 - num.margin and num.x0 + num.nx * num.dx >= x1 + num.margin
    fixed = GridNumerics.from_scene(strait, {**strait.numerics("grid"), "margin": num.margin})
    assert fixed.y0 > -150e3 + 2 * num.dx  # a margin given is kept as given
    corner = scenes.load("corner_coast")
    cnum = GridNumerics.from_scene(corner)
    assert cnum.y0 + cnum.ny * cnum.dx < corner.ice.bounds()[3] + cnum.margin + cnum.dx  # not to y = 1000 km
