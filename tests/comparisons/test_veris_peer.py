"""veris as the grid's peer (comparisons.baselines.veris_peer, comparisons.peer_compare): veris's
box against the closed form of free drift, the run format, and the comparison's numbers. The
tests that run veris skip when the optional extra [veris] is not installed."""

import math
import types

import numpy as np
import pytest

import analytic.quadratic_drag as qd
from comparisons import peer_compare as pc
from comparisons.baselines import veris_peer
from comparisons.results import is_grid

DRAG = dict(rho_a=1.3, C_da=1.2e-3, rho_w=1026.0, C_dw=5.5e-3)


def _spec(n, **more):
    spec = dict(
        n=n, dx=8000.0, x0=0.0, y0=0.0, dt=600.0, alpha=100.0, beta=100.0, iterations=200, rho_i=900.0,
        f=1.46e-4, P_star=1e-3, C_strength=20.0, e=2.0, k_t=0.0, delta_min=2e-9, alpha_deg=0.0,
        beta_deg=0.0, tilt="geostrophic", h0=np.full((n, n), 0.3), A0=np.ones((n, n)), **DRAG,
    )  # fmt: skip
    spec.update(more)
    return spec


def test_veris_free_drift_matches_the_closed_form():
    """Ice without strength (P* = 1e-9 N m^-2) in a uniform wind over a uniform current with the
    geostrophic tilt drifts as analytic.quadratic_free_drift_velocity says, to 1e-6, in the box's
    centre after 4 hours (before the open water the drift leaves at the walls spreads there)."""
    pytest.importorskip("veris")
    pytest.importorskip("jax")
    n = 16
    U_w, V_w = 0.05, -0.02
    res = veris_peer.simulate(
        _spec(n, P_star=1e-9, iterations=50),
        lambda x, y, t: (np.full(x.shape, 8.0), np.full(x.shape, 6.0)),
        lambda x, y: (np.full(x.shape, U_w), np.full(x.shape, V_w)),
        np.arange(0.0, 4 * 3600.0 + 1, 3600.0),
    )
    a, info = res["arrays"], res["info"]
    assert info["status"] == "ok" and info["veris_version"] == veris_peer.PINNED
    centre = (a["x"][-1] // 8000 == n // 2) & (a["y"][-1] // 8000 == n // 2)
    h = float(a["h"][-1][centre][0])
    u, v = qd.quadratic_free_drift_velocity(
        U_a=8.0, V_a=6.0, m=900.0 * h, f=1.46e-4, alpha_deg=0.0, beta_deg=0.0, U_w=U_w, V_w=V_w,
        geostrophic_tilt=True, **DRAG,
    )  # fmt: skip
    assert a["u"][-1][centre][0] == pytest.approx(u, rel=1e-6)
    assert a["v"][-1][centre][0] == pytest.approx(v, rel=1e-6)


def _needs_the_scene():
    from importlib import resources

    if not resources.files("scenes").joinpath("data", "mehlmann_box.toml").is_file():
        pytest.skip("the scene mehlmann_box is not in this tree yet")


def _result(fields, t, dx=8000.0):
    n = int(round(math.sqrt(fields["x"].shape[1])))
    return types.SimpleNamespace(
        fields=fields,
        t=np.asarray(t),
        area=np.full(n * n, dx * dx),
        method="x",
        params={"dx": dx, "x0": 0.0, "y0": 0.0},
    )


def _fields(n, rng, k=3):
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    x = np.broadcast_to((i.ravel() + 0.5) * 8000.0, (k, n * n))
    y = np.broadcast_to((j.ravel() + 0.5) * 8000.0, (k, n * n))
    h = 0.3 + 0.01 * rng.standard_normal((k, n * n))
    return {
        "x": x, "y": y, "u": 0.1 * rng.random((k, n * n)), "v": 0.1 * rng.random((k, n * n)), "h": h,
        "A": np.ones((k, n * n)), "shear": 10 ** rng.uniform(-9, -5, (k, n * n)), "mass": 900 * h * 8000.0**2,
    }  # fmt: skip


def test_compare_numbers_of_identical_and_different_runs(tmp_path):
    rng = np.random.default_rng(1)
    f = _fields(6, rng)
    a = _result(f, [0.0, 3600.0, 7200.0])
    same = pc.compare(a, a)
    for name in ("h", "shear"):
        assert same[name]["pattern_correlation"] == pytest.approx(1.0)
        assert same[name]["ks_distance"] == 0.0
        assert same[name]["rms_difference"] == 0.0
    assert same["mean_speed_max_rel_diff"] == 0.0
    # the same cells in another order are the same fields
    perm = rng.permutation(36)
    b = _result({k: v[:, perm] for k, v in f.items()}, [0.0, 3600.0, 7200.0])
    assert pc.compare(a, b)["h"]["rms_difference"] == 0.0
    # a thicker copy: correlation 1, but distributions apart
    c = _result({**f, "h": f["h"] + 1.0}, [0.0, 3600.0, 7200.0])
    d = pc.compare(a, c)
    assert d["h"]["pattern_correlation"] == pytest.approx(1.0) and d["h"]["ks_distance"] == 1.0
    assert d["h"]["p50_veris"] - d["h"]["p50_ours"] == pytest.approx(1.0)
    path = pc.write_csv(d, tmp_path / "x.csv", {"veris": "0.1.2"})
    text = path.read_text().splitlines()
    assert text[0] == "# veris: 0.1.2" and text[1] == "quantity,statistic,value,unit"
    assert any(line.startswith("h,ks_distance,1.0,1") for line in text)
    assert any(line.startswith("kinetic_energy,ours_t7200s,") and line.endswith(",J") for line in text)


def test_series_is_area_weighted_mean_speed_and_kinetic_energy():
    rng = np.random.default_rng(2)
    f = _fields(4, rng, k=1)
    s = pc.series(_result(f, [0.0]))
    speed = np.hypot(f["u"][0], f["v"][0])
    assert s["mean_speed"][0] == pytest.approx(speed.mean())
    assert s["kinetic_energy"][0] == pytest.approx(0.5 * (f["mass"][0] * speed**2).sum())


def test_bench_without_veris_says_why(monkeypatch):
    from comparisons.bench import peers

    monkeypatch.setattr(veris_peer, "available", lambda: False)
    res = peers.bench_veris(quick=True)
    assert "grid_vs_veris_speedup" not in res and "not installed" in res["veris_note"]


def test_veris_box_run_in_our_format(tmp_path):
    """mehlmann_box through the child process (numpy backend; 32 x 32 cells, two steps): the run
    format's fields, read as a grid, with the spec and veris's version recorded, cached."""
    pytest.importorskip("veris")
    pytest.importorskip("jax")
    _needs_the_scene()
    num = pc.Numerics(dx=16000.0, dt=600.0, alpha=100.0, beta=100.0, iterations=20, t_end=1200.0, output_interval=600.0)
    scene = pc.load_scene(num)
    spec = pc.veris_spec(scene, num)
    assert spec["n"] == 32 and spec["h0"].shape == (32, 32)
    r = pc.veris_run(num, scene=scene, backend="numpy", cache_dir=tmp_path)
    assert r.status == "ok" and r.steps == 2 and is_grid(r)
    assert set(r.fields) >= {"x", "y", "u", "v", "h", "A", "shear", "mass"}
    assert r.fields["x"].shape == (len(r.t), 32 * 32) and r.diagnostics["veris_version"] == veris_peer.PINNED
    assert np.all(r.fields["h"][0] > 0.28) and np.abs(r.fields["u"][-1]).max() > 0
    again = pc.veris_run(num, scene=scene, backend="numpy", cache_dir=tmp_path, compute=False)
    assert again is not None and np.array_equal(again.fields["u"], r.fields["u"])


def test_veris_spec_refuses_what_veris_cannot_run():
    import scenes

    _needs_the_scene()
    scene = scenes.load("mehlmann_box")  # regularisation "max": veris has only the sum
    with pytest.raises(scenes.SceneError, match="rheology.regularisation"):
        pc.veris_spec(scene, pc.Numerics())
    with pytest.raises(scenes.SceneError, match="grid.dx"):
        pc.veris_spec(pc.load_scene(), pc.Numerics(dx=7000.0))


@pytest.mark.parametrize("with_veris", [True, False])
def test_figure_draws_with_and_without_veris(tmp_path, monkeypatch, with_veris):
    """The figure from two synthetic runs on the scene's 64 x 64 cells (veris's panels say it is
    not installed when its run is missing), with its CSV when veris is there."""
    _needs_the_scene()
    from comparisons.figures import mehlmann_box, style

    rng = np.random.default_rng(3)
    scene = pc.load_scene()
    f = _fields(64, rng)
    ours = types.SimpleNamespace(**vars(_result(f, [0.0, 86400.0, 172800.0])), scene=scene, steps=1440)
    theirs = _result({**f, "h": f["h"] * 1.01}, [0.0, 86400.0, 172800.0])
    theirs.diagnostics = {"veris_version": "0.1.2", "backend": "jax", "wall_per_step_s": 0.2}
    theirs.params["n"] = 64
    monkeypatch.setattr(pc, "veris_run", lambda *a, **k: theirs if with_veris else None)
    run = types.SimpleNamespace(
        result=ours, path=tmp_path / "grid" / "mehlmann_box" / "x", summary={"wall_time_s": 72.0}
    )
    runs = {mehlmann_box.cases(False)[0]: run}
    style()
    section = mehlmann_box.draw(runs, tmp_path, quick=False)
    names = sorted(p.name for p in section.files)
    assert names == (["mehlmann_box.csv", "mehlmann_box.png"] if with_veris else ["mehlmann_box.png"])
    if with_veris:
        assert "0.05 / 0.2 (jax)" in section.numbers[-1][1]
