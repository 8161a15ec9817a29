"""The SIMP peer (comparisons/baselines/simp_peer.py): its refusals and settings need no SIMP;
the build and run tests skip cleanly without a checkout ($BROKEN_ICE_SIMP) and gfortran."""

import os
from pathlib import Path

import numpy as np
import pytest

import scenes
from comparisons.baselines import simp_peer

HAVE_SIMP = simp_peer.available()
needs_simp = pytest.mark.skipif(not HAVE_SIMP, reason=f"no SIMP checkout (${simp_peer.ENV}) or no gfortran")


def test_no_checkout_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.delenv(simp_peer.ENV, raising=False)
    with pytest.raises(simp_peer.SimpError, match=simp_peer.ENV):
        simp_peer.checkout()
    with pytest.raises(simp_peer.SimpError, match="not a SIMP checkout"):
        simp_peer.checkout(tmp_path)
    assert not simp_peer.available(tmp_path)


def test_no_compiler_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("FC", "no-such-fortran-compiler")
    with pytest.raises(simp_peer.SimpError, match="no Fortran compiler"):
        simp_peer.gfortran()


@pytest.mark.parametrize(
    "sets, field",
    [
        (["physics.f=1e-4"], "physics.f"),
        (["physics.alpha_deg=10.0"], "physics.alpha_deg"),
        (["rheology.regularisation=sum"], "rheology.regularisation"),
        (["coasts.0.boundary=no_slip", "coasts.1.boundary=no_slip"], "coast.boundary"),
        (["ice.velocity=[0.0, -0.01]"], "ice.velocity"),
    ],
)
def test_what_simp_cannot_say_is_refused(sets, field):
    scene = scenes.load("nares_marquis", sets)
    with pytest.raises(simp_peer.SimpError, match=field.replace(".", r"\.")):
        simp_peer.settings(scene)


def test_the_paper_scenes_are_refused():
    with pytest.raises(simp_peer.SimpError, match="physics"):
        simp_peer.settings(scenes.load("strait"))


def test_nares_settings_are_simps():
    s = simp_peer.settings(scenes.load("nares_marquis"))
    assert int(s.map.sum()) == 1696
    c = s.constants
    assert (c["P_star"], c["c_eos"], c["T_star"], c["delta_min"]) == (27500.0, 20.0, 0.0, 2e-9)
    assert 0.5 * (c["P_star"] + c["T_star"]) / c["S_star"] == 2.0  # SIMP's e, data_variables.f90:179
    assert s.wind[1] == -5.3 and abs(s.wind[0]) < 1e-12
    # the land mask ends where the walls do (y = 540 and -90 km); one land column beyond x = +-150 km
    # (bx_mingeom, by_maxgeom are cell centres)
    assert s.by_maxgeom + 0.5 * s.resolution == pytest.approx(540000.0)
    assert s.by_maxgeom - (s.bmap.shape[1] - 0.5) * s.resolution == pytest.approx(-90000.0)
    assert s.bx_mingeom == pytest.approx(-153750.0)
    assert not s.bmap[0].any() and not s.bmap[-1].any()


@needs_simp
def test_sources_are_patched_in_a_copy(tmp_path):
    root = simp_peer.checkout()
    before = (root / "fortran" / "src" / "modules" / "globals.f90").read_text()
    s = simp_peer.settings(scenes.load("nares_marquis"))
    src = simp_peer.write_sources(root, tmp_path, s, t_end=10.0, save_step=1.0)
    g = (src / "modules" / "globals.f90").read_text()
    assert "integration_time = 10.0D0" in g and "resolution = 7500.0D0" in g
    assert "wind_field(2) = -5.3D0" in (src / "ext_force" / "wind_forcing.f90").read_text()
    assert (root / "fortran" / "src" / "modules" / "globals.f90").read_text() == before


@needs_simp
@pytest.mark.skipif(not os.environ.get(simp_peer.ENV), reason=f"${simp_peer.ENV} not set")
def test_simp_runs_a_few_seconds(tmp_path):
    scene = scenes.load("nares_marquis")
    res = simp_peer.run(scene, 1.0, output_interval=0.5, work_dir=tmp_path)
    assert res.status == "ok", res.reason
    assert res.method == "simp" and res.steps >= 30
    assert res.t[0] == 0.0 and np.all(np.diff(res.t) > 0) and res.t[-1] >= 1.0
    sites = scene.particle_sites()
    # column j is particle j of our initial field; in a second the ice moves far less than a metre
    assert np.abs(res.fields["x"][-1] - sites[:, 0]).max() < 1.0
    assert np.abs(res.fields["y"][-1] - sites[:, 1]).max() < 1.0
    for name in ("u", "v", "h", "A", "p", "rho"):
        assert np.all(np.isfinite(res.fields[name])), name
    assert res.fields["h"][-1].min() > 0.99 and res.fields["A"][-1].max() <= 1.0
    assert res.area.shape == (len(sites),)
    assert not list(Path(tmp_path).glob("simp-*")), "the build directory is removed"
