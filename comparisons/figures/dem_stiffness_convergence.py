"""The DEM converged in contact stiffness: against K1, the straight coast's steady speed against
Eq. 41, the corner's edge and probe against SPH's, the overlaps and the wall time, the seeds'
spread as error bars and pymunk's rigid floes as lines (the study: :mod:`comparisons.stiffness`)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from dem.numerics import OVERLAP_TARGET, PAPER_K1

from .. import stiffness as st
from .common import Section, finish, ticks_at

NAME = "dem_stiffness_convergence"


def cases(quick: bool):
    return st.cases(quick)


def _series(tab, scene, key, scale=1.0):
    fs = sorted(tab[scene])
    m, s = zip(*(st.spread(tab[scene][f], key) for f in fs))
    return np.array(fs) * PAPER_K1, np.array(m) * scale, np.array(s) * scale


def _errorbar(ax, tab, scene, key, scale=1.0, **kw):
    k, m, s = _series(tab, scene, key, scale)
    ax.errorbar(k, m, yerr=s, marker="o", ms=4, capsize=3, **kw)
    return k, m


def _rigid(ax, rows, key, scale=1.0, **kw):
    m, s = st.spread(rows, key)
    if m == m:
        ax.axhline(m * scale, **kw)
        if s > 0:
            ax.axhspan((m - s) * scale, (m + s) * scale, color=kw.get("color", "C2"), alpha=0.12, lw=0)
    return m


def _auto(ax, tab, scene, key, scale=1.0, color="C1"):
    """The shipped run at ``dem.K1 = "auto"`` (seed 1997), a star at its stiffness."""
    m = st.spread(tab[f"auto_{scene}"], key)[0]
    ax.plot([tab["auto_K1"][scene]], [m * scale], "*", ms=11, color=color, mec="k", mew=0.5,
            label=f'dem.K1 = "auto", {scene}, seed 1997')  # fmt: skip


def _row(tab, fct) -> tuple[str, str, str]:
    v, vs = st.spread(tab["straight"][fct], "v_vs_eq41")
    vl, vls = st.spread(tab["straight"][fct], "v_long_vs_eq41")
    ar, ars = st.spread(tab["corner"][fct], "edge_area")
    ed = st.spread(tab["corner"][fct], "edge_to_sph")[0]
    ov = [st.spread(tab[sc][fct], "max_overlap")[0] for sc in ("straight", "corner")]
    wall = [st.spread(tab[sc][fct], "wall")[0] for sc in ("straight", "corner")]
    return (
        f"K1 = {fct:g} x {PAPER_K1:g} N/m: v vs Eq. 41 (last quarter, day 2 on); edge area; edge to SPH; "
        "largest overlaps; wall",
        f"{100 * v:+.1f} +- {100 * vs:.1f} %, {100 * vl:+.1f} +- {100 * vls:.1f} %; "
        f"{ar / 1e6:.0f} +- {ars / 1e6:.0f} km^2; {ed / 1e3:.1f} km; {ov[0]:.3f} / {ov[1]:.3f}; "
        f"{wall[0]:.0f} / {wall[1]:.0f} s",
        "straight / corner (mean +- sd of the seeds)",
    )


def _auto_row(tab, scene) -> tuple[str, str, str]:
    row = tab[f"auto_{scene}"][0]
    if scene == "straight":
        main = f"v vs Eq. 41 {100 * row['v_vs_eq41']:+.1f} % (day 2 on {100 * row['v_long_vs_eq41']:+.1f} %)"
    else:
        main = f"edge area {row['edge_area'] / 1e6:.0f} km^2, edge to SPH {row['edge_to_sph'] / 1e3:.1f} km"
    return (
        f'dem.K1 = "auto" ({scene}, {tab["auto_K1"][scene]:.3g} N/m, seed 1997)',
        f"{main}; largest overlap {row['max_overlap']:.4f}; {row['wall']:.0f} s",
        f"overlap target {OVERLAP_TARGET:g}",
    )


def draw(runs, out_dir, quick: bool) -> Section:
    tab = st.table(runs, quick)
    sph = runs.summary(st.sph_corner_case(quick))
    fig, axes = plt.subplots(2, 3, figsize=(14, 8), layout="constrained")
    (a, b, c), (d, e, f) = axes

    _errorbar(a, tab, "straight", "v_vs_eq41", 100, color="C1", label="DEM, last quarter (mean, sd of seeds)")
    _errorbar(a, tab, "straight", "v_long_vs_eq41", 100, color="C5", ls="--", mfc="none",
              label="DEM, day 2 to the end")  # fmt: skip
    a.axhline(0.0, color="k", lw=1.2, label="Eq. 41")
    _auto(a, tab, "straight", "v_vs_eq41", 100)
    _rigid(a, tab["pymunk_straight"], "v_vs_eq41", 100, color="C2", label="pymunk (rigid), last quarter")
    _rigid(a, tab["pymunk_straight"], "v_long_vs_eq41", 100, color="C2", ls="--",
           label="pymunk, day 2 to the end")  # fmt: skip
    a.set(ylabel="interior v_mean / Eq. 41 - 1 (%)", title="(a) straight coast: along-coast speed")

    _errorbar(b, tab, "corner", "edge_area", 1e-6, color="C1", label="DEM")
    _auto(b, tab, "corner", "edge_area", 1e-6)
    area_sph = sph.get("edge_area_m2")
    if area_sph is not None:
        b.axhline(area_sph * 1e-6, color="C0", lw=1.2, label="SPH (C = 0.1)")
    _rigid(b, tab["pymunk_corner"], "edge_area", 1e-6, color="C2", label="pymunk (rigid)")
    b.set(ylabel="area inside the ice edge (km^2)", title="(b) corner coast: ice edge at the end")

    _errorbar(c, tab, "corner", "edge_to_sph", 1e-3, color="C1", label="DEM edge to SPH edge")
    _auto(c, tab, "corner", "edge_to_sph", 1e-3)
    _rigid(c, tab["pymunk_corner"], "edge_to_sph", 1e-3, color="C2", label="pymunk edge to SPH edge")
    _errorbar(c, tab, "corner", "tongue", 1e-3, color="C4", label="DEM tongue north of the corner")
    _rigid(c, tab["pymunk_corner"], "tongue", 1e-3, color="C2", ls="--", label="pymunk tongue")
    tongue_sph = sph.get("edge_max_y_m")
    if tongue_sph is not None:
        c.axhline((tongue_sph - st.CONVEX_CORNER_Y) * 1e-3, color="C0", lw=1.2, ls="--", label="SPH tongue")
    c.set(yscale="log", ylabel="distance (km)", title="(c) corner: edge against SPH's, and the tongue")

    _errorbar(d, tab, "corner", "probe_to_sph", 100, color="C1", label="DEM")
    _auto(d, tab, "corner", "probe_to_sph", 100)
    _rigid(d, tab["pymunk_corner"], "probe_to_sph", 100, color="C2", label="pymunk (rigid)")
    d.set(ylabel="mean |v - v_SPH| at the probe (cm/s)", title="(d) corner: probe series against SPH's")

    for scene, color in (("straight", "C1"), ("corner", "C3")):
        _errorbar(e, tab, scene, "max_overlap", color=color, label=f"largest, {scene}")
        _auto(e, tab, scene, "max_overlap", color=color)
        _errorbar(e, tab, scene, "mean_overlap", color=color, ls="--", mfc="none",
                  label=f"mean at the end, {scene}")  # fmt: skip
    _rigid(e, tab["pymunk_corner"], "max_overlap", color="C2", label="pymunk largest, corner")
    e.axhline(OVERLAP_TARGET, color="k", lw=0.8, ls=":", label="target of dem.K1 = auto")
    e.set(yscale="log", ylabel="overlap / smaller radius", title="(e) overlaps")

    for scene, color in (("straight", "C1"), ("corner", "C3")):
        _errorbar(f, tab, scene, "wall", color=color, label=f"DEM, {scene}")
        _auto(f, tab, scene, "wall", color=color)
    _rigid(f, tab["pymunk_corner"], "wall", color="C2", label="pymunk, corner")
    _rigid(f, tab["pymunk_straight"], "wall", color="C2", ls="--", label="pymunk, straight (5 copies)")
    f.set(yscale="log", ylabel="wall time of the run (s)", title="(f) cost")

    ks = np.array(st.factors(quick)) * PAPER_K1
    for ax in axes.flat:
        ax.set_xscale("log")
        ticks_at(ax, ks, "x", "{:.2g}")
        ax.set_xlabel("K1 (N/m)")
        ax.legend(fontsize=7)

    numbers = [_row(tab, fct) for fct in st.factors(quick)]
    for scene in ("straight", "corner"):
        numbers.append(_auto_row(tab, scene))
    pv, pl = (st.spread(tab["pymunk_straight"], k)[0] for k in ("v_vs_eq41", "v_long_vs_eq41"))
    pa, pe = (st.spread(tab["pymunk_corner"], k)[0] for k in ("edge_area", "edge_to_sph"))
    numbers.append(
        (
            "pymunk (seed 1997): v vs Eq. 41 (last quarter, day 2 on); edge area; edge to SPH",
            f"{100 * pv:+.1f} %, {100 * pl:+.1f} %; {pa / 1e6:.0f} km^2; {pe / 1e3:.1f} km",
            "the rigid limit",
        )
    )
    for row in tab["fine_coast"]:
        numbers.append(
            (
                f"straight coast at 100x, coast particles {st.FINE_COAST_SPACING:g} m apart (seed 1997)",
                f"v vs Eq. 41 {100 * row['v_vs_eq41']:+.1f} % "
                f"(days 2-12 {100 * row['v_long_vs_eq41']:+.1f} %); "
                f"steady {row['steady']}",
                "500 m apart: +13.8 %, not steady",
            )
        )
    for scene, key in st.KEYS:
        steps = ", ".join(
            f"{c['from']:g}-{c['to']:g}x: {100 * c['change']:.1f} +- {100 * c['sem']:.1f}"
            for c in st.changes(tab, scene, key)
        )
        numbers.append((f"change of {scene} {key} per factor of 3 (%, +- standard error)", steps, "< 2 %"))
    for upto in (max(st.factors(quick)), 30.0):
        found = [st.converged_factor(tab, noise=noise, upto=upto) for noise in (False, True)]
        numbers.append(
            (
                f"converged from, up to {upto:g}x (each step < 2 % per factor of 3; or < 2 standard errors)",
                " ; ".join("none" if f is None else f"{f:g} x {PAPER_K1:g} N/m" for f in found),
                f'dem.K1 = "auto": {tab["auto_K1"]["straight"]:.2g} N/m (straight), '
                f"{tab['auto_K1']['corner']:.2g} (corner)",
            )
        )
    return finish(
        fig,
        out_dir,
        NAME,
        "The DEM converged in contact stiffness",
        "Against the loading stiffness K1 (the tangential stiffness K1/3, the unloading spring K1/e^2 "
        "and the automatic step, as K1^(-1/2), follow it), each point the mean of three packing seeds "
        "(ice.seed 1997, 1, 2) with their standard deviation as the error bar; pymunk's rigid floes "
        "(same floes, seed 1997) as lines; the stars are the shipped runs at "
        'dem.K1 = "auto" (the default; seed 1997). (a) the straight coast\'s interior speed '
        "over the last quarter of 12 days and from day 2 to the end, against Eq. 41 (pymunk: 5 days, "
        "seed 1997); (b) the area "
        "inside the corner's ice edge at 9.5 days (1/2-coverage contour) and SPH's; (c) the "
        "symmetric mean distance from the DEM's edge to SPH's, and how far the tongue reaches north of "
        "the convex corner; (d) the velocity difference at the probe (140, 220) km from SPH's, "
        "averaged over the run; (e) the largest overlap over all steps and the mean over the "
        "contacts at the end, over the smaller radius; (f) the runs' stepping wall time.",
        numbers,
    )
