"""veris and our grid side by side on Mehlmann et al.'s (2021) box: the thickness and the shear
deformation at the comparison time (day 2; log colour scale for the shear), and the domain-mean
speed and kinetic energy of both against time. Both run the elliptical law with mEVP on the same
cells, step and iterations (:mod:`comparisons.peer_compare`); veris's run is read from the cache
(``<cache>/veris/``), computed when it is missing and veris is installed (the extra ``[veris]``).
The agreement numbers are also written as ``mehlmann_box.csv`` (SI units)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from .. import peer_compare as pc
from ..baselines import veris_peer
from .common import Section, colour_top, map_axes, save

NAME = "mehlmann_box"
#: its veris run takes minutes on JAX (about 1,400 steps of 400 iterations), an hour on numpy
LONG = True
#: quick: 16 km cells, 5 min steps, 300 iterations, 6 hours (a smoke test, not the benchmark)
QUICK = pc.Numerics(dx=16000.0, dt=300.0, alpha=300.0, beta=300.0, iterations=300, t_end=21600.0)


def numerics(quick: bool) -> pc.Numerics:
    return QUICK if quick else pc.Numerics()


def cases(quick: bool):
    return [pc.grid_case(numerics(quick))]


def draw(runs, out_dir, quick: bool) -> Section:
    num = numerics(quick)
    (c,) = cases(quick)
    g = runs[c]
    ours = g.result
    # the veris run sits in the same cache as the grid's (<cache>/grid/<scene>/<entry>)
    veris = pc.veris_run(num, scene=ours.scene, cache_dir=Path(g.path).parents[2])
    t_cmp = float(ours.t[-1])
    fig = plt.figure(figsize=(13, 8), layout="constrained")
    gs = fig.add_gridspec(2, 3)
    x0, x1, y0, y1 = ours.scene.ice.bounds()
    bounds = (x0, x1, y0, y1)
    runs_shown = [("our grid (mEVP)", ours)]
    if veris is not None:
        runs_shown.append(("veris " + veris_peer.PINNED, veris))
    maps = {}
    for label, r in runs_shown:
        k = int(np.argmin(np.abs(np.asarray(r.t) - t_cmp)))
        maps[label] = {n: pc.cell_map(r, n, k, num.dx, x0, y0) for n in ("h", "shear")}
    h_all = [m["h"] for m in maps.values()]
    h_lo = min(float(np.nanpercentile(h, 1)) for h in h_all)
    h_hi = colour_top(h_all, 0.99)
    s_all = [m["shear"] for m in maps.values()]
    s_hi = colour_top(s_all, 0.999)
    s_lo = max(s_hi * 1e-4, 1e-12)
    extent = (x0 / 1e3, x1 / 1e3, y0 / 1e3, y1 / 1e3)
    for col, label in enumerate(("veris " + veris_peer.PINNED, "our grid (mEVP)")):
        rows = (("h", "mean thickness h (m)"), ("shear", "shear deformation (s$^{-1}$)"))
        for row, (name, title) in enumerate(rows):
            ax = fig.add_subplot(gs[row, col])
            letter = "abde"[2 * row + col]
            ylabel = "y (km)" if col == 0 else None
            if label not in maps:
                ax.text(0.5, 0.5, "veris not installed\n(pip install '.[veris]')", ha="center", va="center",
                        transform=ax.transAxes)  # fmt: skip
                map_axes(ax, bounds, title=f"({letter}) {label}: {title}", ylabel=ylabel)
                continue
            val = maps[label][name]
            if name == "h":
                im = ax.imshow(val, origin="lower", extent=extent, vmin=h_lo, vmax=h_hi, cmap="viridis")
            else:
                im = ax.imshow(np.clip(val, s_lo, None), origin="lower", extent=extent,
                               norm=LogNorm(vmin=s_lo, vmax=s_hi), cmap="magma")  # fmt: skip
            map_axes(ax, bounds, title=f"({letter}) {label}: {title}", ylabel=ylabel)
            ax.grid(False)
            if col == 1:
                fig.colorbar(im, ax=ax, shrink=0.85, label=title)
    so = pc.series(ours)
    sv = pc.series(veris) if veris is not None else None
    ax = fig.add_subplot(gs[0, 2])
    ax.plot(so["t"] / 86400, so["mean_speed"], color="C3", label="our grid")
    if sv is not None:
        ax.plot(sv["t"] / 86400, sv["mean_speed"], "--", color="k", label="veris")
    ax.set(xlabel="time (days)", ylabel="domain-mean speed (m/s)", title="(c) mean ice speed")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(gs[1, 2])
    ax.plot(so["t"] / 86400, so["kinetic_energy"] / 1e9, color="C3", label="our grid")
    if sv is not None:
        ax.plot(sv["t"] / 86400, sv["kinetic_energy"] / 1e9, "--", color="k", label="veris")
    ax.set(xlabel="time (days)", ylabel="kinetic energy (GJ)", title="(f) kinetic energy of the ice")
    ax.legend(fontsize=8)
    path = save(fig, out_dir, NAME)
    files = [path]
    numbers = []
    if veris is not None:
        cmp = pc.compare(ours, veris, t_cmp)
        meta = {
            "veris": veris.diagnostics.get("veris_version"),
            "veris backend": veris.diagnostics.get("backend"),
            "cells": f"{veris.params['n']} x {veris.params['n']} of {num.dx:g} m",
            "dt_s": num.dt,
            "mevp": f"alpha {num.alpha:g}, beta {num.beta:g}, {num.iterations} iterations",
        }
        files.append(pc.write_csv(cmp, Path(out_dir) / f"{NAME}.csv", meta))
        per_step_ours = g.summary.get("wall_time_s", np.nan) / max(ours.steps, 1)
        numbers = [
            (
                f"pattern correlation at {t_cmp / 86400:.2g} days: h, shear (log10 shear)",
                f"{cmp['h']['pattern_correlation']:.3f}, {cmp['shear']['pattern_correlation']:.3f} "
                f"({cmp['shear']['pattern_correlation_log10']:.3f})",
                "1 is the same pattern",
            ),
            (
                "Kolmogorov-Smirnov distance: h, shear",
                f"{cmp['h']['ks_distance']:.3f}, {cmp['shear']['ks_distance']:.3f}",
                "0 is the same distribution",
            ),
            (
                "median shear ours / veris (s^-1)",
                f"{cmp['shear']['p50_ours']:.3g} / {cmp['shear']['p50_veris']:.3g}",
                "",
            ),
            (
                "domain-mean speed at the end ours / veris (m/s); largest relative difference over the run",
                f"{cmp['mean_speed_at_compare_ours']:.4f} / {cmp['mean_speed_at_compare_veris']:.4f}; "
                f"{cmp['mean_speed_max_rel_diff']:.3f}",
                "",
            ),
            (
                "wall time per step ours / veris (s)",
                f"{per_step_ours:.3g} / {veris.diagnostics.get('wall_per_step_s', np.nan):.3g} "
                f"({veris.diagnostics.get('backend')})",
                "issue 25: bench key grid_vs_veris_speedup, target >= 3",
            ),
        ]
    return Section(
        NAME,
        "veris and our grid on Mehlmann et al.'s (2021) box",
        files,
        "Elliptical law (P* 27.5 kN/m^2, C 20, e 2, delta_min 2e-9 s^-1, Delta regularised by the sum "
        "as veris does), quadratic drag, the moving anticyclone and the ocean gyre; both with mEVP "
        f"(alpha {num.alpha:g}, beta {num.beta:g}, {num.iterations} iterations, dt {num.dt:g} s) on "
        f"{num.dx / 1e3:g} km cells. (a, b) mean thickness and (d, e) shear deformation at "
        f"{t_cmp / 86400:.2g} days, veris left, ours right, on shared scales; (c) domain-mean speed and "
        "(f) kinetic energy against time.",
        numbers,
    )
