"""Small scenes for SPH tests."""

import copy

import numpy as np

import scenes
import sph
from comparisons.bench.sph import by_name
from sph import implicit_operator as op

QUIET = {"f": 0.0, "C_a": 0.0, "C_w": 0.0}


def scene_from(name: str, changes: dict | None = None, remove: tuple = ()) -> scenes.Scene:
    data, label = scenes.read_table(name)
    data = copy.deepcopy(data)
    for key in remove:
        data.pop(key, None)
    for key, value in (changes or {}).items():
        node = data
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return scenes.Scene.from_dict(data, source=label)


def lone_particle(x: float, y: float, u: float, v: float, coast_points, corners="rounded", mu=0.3):
    """One SPH particle (Delta = 7 km) near a coast, with no wind, drag or Coriolis."""
    data = {
        "physics": dict(QUIET),
        "wind": {"speed": 0.0},
        "coast": {"points": coast_points, "corners": corners, "mu": mu},
        "ice": {"spacing": 7000.0, "floes": [{"x": x, "y": y, "diameter": 7000.0, "u": u, "v": v}]},
        "time": {"t_end": 100.0},
        "sph": {"beta_bc": 6.5e6},
    }
    return scenes.Scene.from_dict(data)


def assert_restore_continues_bit_for_bit(scene, t_end: float, split: int, diagnostics: bool = False) -> None:
    """A run saved after ``split`` steps and restored into a new Simulation reaches ``t_end``
    with the same fields, bit for bit, as one run straight through (and the same diagnostics)."""
    ref = sph.Simulation(scene)
    ref.advance(t_end, 10**9)
    first = sph.Simulation(scene)
    first.advance(t_end, split)
    saved = {k: np.array(v) for k, v in first.state().items()}
    second = sph.Simulation(scene)
    second.restore(saved)
    second.advance(t_end, 10**9)
    for k in ("x", "y", "u", "v", "rho", "p"):
        assert np.array_equal(ref.fields()[k], second.fields()[k]), k
    if diagnostics:
        assert ref.diagnostics() == second.diagnostics()


def apply_operator(sim, step, dt, zu, zv):
    """``A z``: the implicit step's linear operator at its last linearisation point (``sim.co``,
    ``step`` the work vectors of ``comparisons.bench.sph.work_vectors``) applied to ``z = (zu, zv)``,
    the matrix-free way GMRES applies it; returns ``(step["wu"], step["wv"])``, where it lands."""
    by_name(op.gradient_pass, step, sim, u=zu, v=zv, u_prev=zu, v_prev=zv, dt=dt, linearise=False)
    by_name(
        op.divergence_pass, step, sim, u=zu, v=zv, un=zu, vn=zv, dt=dt, residual=False, ou=step["wu"], ov=step["wv"]
    )
    return step["wu"], step["wv"]
