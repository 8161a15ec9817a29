"""``broken-ice figures --quick`` draws every figure named in the contract (issue 6)."""

import subprocess
import sys

import pytest

from comparisons.figures import layout

CONTRACT = (
    "fig05_initial_straight.png",
    "fig06a_velocity_vs_x.png",
    "fig06b_pressure_vs_x.png",
    "fig07_eta_max.png",
    "fig08_beta_bc.png",
    "fig10_initial_corner.png",
    "fig11_corner_9_5_days.png",
    "fig12_probe_timeseries.png",
    "speed_vs_accuracy.png",
    "stability_map.png",
    "convergence.png",
    "sph_vs_dem_corner.png",
    "dem_stiffness_convergence.png",
    "corners_sharp_vs_rounded.png",
    "corner_coast.gif",
    "edge_sharpness.png",
    "grid_vs_sph_corner.png",
    "strait_arch.png",
    "arch_regime_map.png",
    "REPORT.md",
)


@pytest.mark.slow
def test_quick_figures_produce_every_file(tmp_path):
    out, cache = tmp_path / "figures", tmp_path / "cache"
    cmd = [
        sys.executable,
        "-m",
        "comparisons.cli",
        "figures",
        "--quick",
        "--out",
        str(out),
        "--cache",
        str(cache),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in CONTRACT:
        assert (out / name).exists() and (out / name).stat().st_size > 0, name
    report = (out / "REPORT.md").read_text()
    assert "Fig. 6a" in report and "Stability map" in report
    # No two texts of any figure overlap (checked as each figure was saved: comparisons.figures.layout),
    # and every picture was checked (none bypassed common.save).
    book = layout.read(out)
    pictures = sorted(p.name for p in out.iterdir() if p.suffix in (".png", ".gif"))
    assert sorted(book) == pictures
    assert {name: pairs for name, pairs in book.items() if pairs} == {}
    # A second call reads every run from the cache and draws again.
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0
    assert "cached" in again.stderr and " ok in " not in again.stderr
    # --only redraws one figure; REPORT.md keeps the others, marked as kept.
    only = subprocess.run(cmd + ["--only", "fig07_eta_max"], capture_output=True, text=True, timeout=600)
    assert only.returncode == 0, only.stderr[-3000:]
    kept = (out / "REPORT.md").read_text()
    assert kept.count("\n## ") == report.count("\n## ")
    assert kept.count("Kept from an earlier call") == report.count("\n## ") - 1


def test_cached_draws_a_long_figure_from_what_is_there_and_computes_nothing(tmp_path):
    from comparisons.figures import draw_all

    out, cache = tmp_path / "figures", tmp_path / "cache"
    draw_all(out, only=["corner_speed_vs_accuracy"], long=True, cached=True, cache_dir=cache, progress=False)
    assert (out / "corner_speed_vs_accuracy.png").stat().st_size > 0
    report = (out / "REPORT.md").read_text()
    assert report.count("reference runs not computed yet") == 2  # one per eta_max
    assert not cache.exists() or not any(cache.rglob("summary.json"))
    assert layout.read(out)["corner_speed_vs_accuracy.png"] == []


def test_only_keeps_the_other_sections_of_a_committed_report_without_stamps(tmp_path):
    """A fresh clone has figures/REPORT.md but not the stamps file (it is not committed): redrawing
    one figure must keep every other section of that report, verbatim and marked as kept, and drop
    none; a section whose files are gone, or a report of the other mode, is not kept."""
    from comparisons.figures import draw_all

    out = tmp_path / "figures"
    out.mkdir()
    (out / "fig05_initial_straight.png").write_bytes(b"png")
    (out / "strait_arch.png").write_bytes(b"png")
    fig05 = (
        "## Fig. 5: initial SPH particles, straight coast\n\n![fig05_initial_straight](fig05_initial_straight.png)\n\n"
        "A lattice.\n\n| quantity | ours | paper / analytic |\n|---|---|---|\n| particles | 256 | 256 |\n\n"
        "Runs behind it: 1, 27.3 s of stepping wall time in all."
    )
    gone = "## Fig. 7: eta_max\n\n![fig07_eta_max](fig07_eta_max.png)\n\nIts picture is not there."
    strait = (
        "## The strait\n\n![strait_arch](strait_arch.png)\n\nFour runs.\n\n*Kept from an earlier call: `--only` "
        "named other figures, so this one was neither redrawn nor checked against the current runs.*"
    )
    report = (
        "# broken-ice figures\n\nMode: full (paper resolution). Runs took 1 s.\n\n"
        + "\n\n".join([fig05, gone, strait])
        + "\n"
    )
    (out / "REPORT.md").write_text(report)
    draw_all(out, only=["analytic_profiles"], progress=False)
    text = (out / "REPORT.md").read_text()
    assert fig05 in text and strait in text and "Fig. 7" not in text
    assert text.index("Fig. 5") < text.index("Analytic straight-coast") < text.index("## The strait")
    assert text.count("Kept from an earlier call") == 2  # fig05 newly marked, the strait's once
    # A quick report's sections are not kept by a full call (nor the other way round).
    (out / "REPORT.md").write_text(report.replace("Mode: full (paper resolution)", "Mode: quick"))
    draw_all(out, only=["analytic_profiles"], progress=False)
    assert "Fig. 5" not in (out / "REPORT.md").read_text()


def test_a_figure_is_stamped_with_the_figure_modules_it_draws_with():
    # strait_elliptical and nares_arch draw with strait_arch's functions: an edit of strait_arch
    # must redraw them (it once left strait_elliptical's caption naming panels it does not have)
    import comparisons.figures as figures
    from comparisons.figures import nares_arch, strait_arch, strait_elliptical

    arch = figures.Path(strait_arch.__file__)
    assert arch in figures._figure_modules_used(strait_elliptical)
    assert arch in figures._figure_modules_used(nares_arch)
    assert figures.Path(strait_elliptical.__file__) not in figures._figure_modules_used(strait_elliptical)


def test_nares_arch_names_only_methods_it_has():
    # its quick, e-sweep, first-forcing-only and map selections name rows of METHODS by label: a
    # misspelt label would drop the row silently
    from comparisons.figures import nares_arch as n

    labels = {m[0] for m in n.METHODS}
    for chosen in (n.QUICK_METHODS, n.E_METHODS, n.FIRST_FORCING_ONLY):
        assert set(chosen) <= labels, set(chosen) - labels
    assert {m for m in n.MAPS if not m.startswith("DEM")} <= labels
    assert [lab for lab, *_ in n.table(True)] == list(n.QUICK_METHODS)


def test_the_regime_map_takes_the_rheology_as_a_dimension():
    # issue 26: Mohr-Coulomb's 126 cells and the elliptical law's at e = 2 to 1.4 (the implicit SPH
    # and both grid solvers); the 40 km channel at 5.3 m/s and e = 2 is strait_elliptical's runs
    from comparisons.figures import arch_regime_map, strait_elliptical

    full = arch_regime_map.cases(False)
    assert len(full) == len(set(full)) == 126 + 3 * 3 * 4 * 4
    ellipse = [c for c in full if "rheology.kind=elliptical" in c.overrides]
    assert {o for c in ellipse for o in c.overrides if o.startswith("rheology.e=")} == {
        "rheology.e=2",
        "rheology.e=1.8",
        "rheology.e=1.6",
        "rheology.e=1.4",
    }
    assert all("sph.stress=implicit" in c.overrides for c in ellipse if c.method == "sph")
    for quick in (False, True):
        assert set(strait_elliptical.cases(quick)) <= set(arch_regime_map.cases(quick))


def test_the_regime_maps_bound_met_mevp_meets_kimmritz_bound_and_the_default_does_not():
    # docs/strait.md: the default mEVP (alpha = beta = 300) flows where Picard holds; the map's
    # fourth elliptical row sets alpha beta above gamma of its own scene (5 km, the 600 s step)
    import warnings

    import grid
    from comparisons.figures import arch_regime_map as m

    default = next(r for r in m.ELLIPTICAL_RUNS if r[0] == "grid mEVP")
    bound_met = next(r for r in m.ELLIPTICAL_RUNS if r[0] == "grid mEVP, bound met")
    bound = m.elliptical_case(False, 9.3, 20e3, 1.4, bound_met)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the bound's warning would raise
        sim = grid.Simulation(bound.load_scene())
    assert sim.mevp_gamma <= 3300.0**2 < 1.05 * sim.mevp_gamma
    assert sim.num.mevp_iterations > sim.num.mevp_alpha
    with pytest.warns(UserWarning, match="Kimmritz"):
        grid.Simulation(m.elliptical_case(False, 9.3, 20e3, 1.4, default).load_scene())


def test_the_regime_map_shows_a_run_that_stopped_undecided_as_undecided_not_as_not_run():
    """A run that stopped early keeps its series: decided when the days it ran decide it, else
    undecided; only a case without a run is "not run" (None)."""
    from comparisons.figures import arch_regime_map as m

    class Runs(dict):
        def summary(self, c):
            return self[c]

    def summary(status, verdict):
        return {
            "status": status,
            "t_end_s": 0.3 * 86400,
            "reason": "Newton",
            "gates": {m.GATE: {"arch_regime": verdict}},
        }

    runs = Runs(a=summary("unstable", "undecided"), b=summary("unstable", "flow"), c=summary("ok", "arch"))
    assert [m.regime(runs, k) for k in "abcd"] == ["undecided", "flow", "arch", None]
    assert m.stopped(runs, "a").startswith("unstable at 0.30 d") and m.stopped(runs, "c") is None
