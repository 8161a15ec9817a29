"""Convergence of the straight coast: error against dt, against Delta, and against the number of
rows of the periodic strip (how few rows does the straight coast need?); and the grid method's
error against its cell size, with the observed order."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .common import STRAIGHT, Reading, Section, case, finish, ticks_at
from .straight_common import PAPER_C, QUICK_C

NAME = "convergence"
DELTAS_FULL = (14000.0, 7000.0, 3500.0)
DELTAS_QUICK = (14000.0, 7000.0)
ROWS_FULL = (1, 2, 4, 8, 16)
ROWS_QUICK = (1, 4)
GRID_DX_FULL = (14000.0, 7000.0, 3500.0, 1750.0)
GRID_DX_QUICK = (14000.0, 7000.0)
DEFAULT_DELTA = 7000.0  # the straight_coast scene's spacing ...
DEFAULT_ROWS = 16  # ... and rows


def c_list(quick):
    return QUICK_C if quick else PAPER_C + (0.1, 0.3)


def dt_cases(quick):
    return [case(STRAIGHT, quick=quick, sph__C=c, sph__eta_max=1e11) for c in c_list(quick)]


def delta_cases(quick):
    out = []
    for d in DELTAS_QUICK if quick else DELTAS_FULL:
        # The scene's own spacing is the dt case itself: the same run, one cache entry.
        extra = {} if d == DEFAULT_DELTA else {"ice__spacing": d}
        out.append(case(STRAIGHT, quick=quick, sph__C=0.01, sph__eta_max=1e11, **extra))
    return out


def row_cases(quick):
    out = []
    for n in ROWS_QUICK if quick else ROWS_FULL:
        L = DEFAULT_DELTA * n
        extra = {} if n == DEFAULT_ROWS else {"domain__periodic_y": L, "ice__region__y": f"[0.0, {L!r}]"}
        out.append(case(STRAIGHT, quick=quick, sph__C=0.01, sph__eta_max=1e11, **extra))
    return out


GRID_STRIP = 14000.0  # rows of the grid's convergence runs: a strip 14 km long (1 to 8 rows)


def grid_cases(quick, strip: bool = True):
    """The grid at each cell size. The straight coast is uniform along the coast, so a periodic
    strip of 14 km (1 to 8 rows) gives the 16-row scene's profile (docs/performance.md) at an eighth of the cost; ``strip=False`` runs the scene's 112 km."""
    extra = {"domain__periodic_y": GRID_STRIP, "ice__region__y": f"[0.0, {GRID_STRIP!r}]"} if strip else {}
    return [
        case(STRAIGHT, "grid", quick=quick, grid__dx=d, **extra) for d in (GRID_DX_QUICK if quick else GRID_DX_FULL)
    ]


def cases(quick: bool):
    return dt_cases(quick) + delta_cases(quick) + row_cases(quick) + grid_cases(quick)


def observed_orders(dx, err):
    """log(e_i / e_{i+1}) / log(dx_i / dx_{i+1}) for successive resolutions."""
    return [
        float(np.log(err[i] / err[i + 1]) / np.log(dx[i] / dx[i + 1]))
        if err[i] > 0 and err[i + 1] > 0
        else float("nan")
        for i in range(len(dx) - 1)
    ]


def draw(runs, out_dir, quick: bool) -> Section:
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.9), layout="constrained")
    numbers = []
    # (a) against dt
    dts, ev, ep, s_list = [], [], [], []
    for c in dt_cases(quick):
        s = Reading(runs.summary(c))
        if s.ok:
            dts.append(s.get("dt_s"))
            ev.append(s.get("v_rel_error"))
            ep.append(s.get("p_slope_rel_error"))
            s_list.append(s)
    finest = s_list[0].get("v_mean") if s_list else float("nan")
    ax = axes[0]
    ax.loglog(dts, ev, "o-", label="|v_mean - Eq. 41| / Eq. 41")
    ax.loglog(dts, ep, "s-", label="|dP/dx - Eq. 39| / Eq. 39")
    ax.loglog(
        dts[1:],
        [abs(s.get("v_mean") - finest) / finest for s in s_list[1:]],
        "^--",
        label="|v_mean - finest run| / finest",
    )
    ax.set(xlabel="time step dt (s)", ylabel="relative error", title="(a) against the step (Delta = 7 km)")
    ticks_at(ax, dts)
    ax.legend(fontsize=7)
    for s, dt in zip(s_list, dts):
        numbers.append(
            (
                f"dt = {dt:.3g} s: v error vs Eq. 41, dP/dx error",
                f"{100 * s.get('v_rel_error'):.2f} %, {100 * s.get('p_slope_rel_error'):.1f} %",
                "issue 3: <= 2 %, <= 5 % at C = 0.01",
            )
        )
    # (b) against Delta
    ds, ev, ep = [], [], []
    for c in delta_cases(quick):
        s = Reading(runs.summary(c))
        if s.ok:
            ds.append(runs[c].result.scene.ice.spacing / 1e3)
            ev.append(s.get("v_rel_error"))
            ep.append(s.get("p_slope_rel_error"))
            numbers.append(
                (
                    f"Delta = {ds[-1]:g} km ({s.get('n_particles')} particles): v error, dP/dx error",
                    f"{100 * ev[-1]:.2f} %, {100 * ep[-1]:.1f} %",
                    "Eq. 41 / Eq. 39",
                )
            )
    ax = axes[1]
    ax.loglog(ds, ev, "o-", label="v_mean vs Eq. 41")
    ax.loglog(ds, ep, "s-", label="dP/dx vs Eq. 39")
    ax.set(
        xlabel="particle spacing Delta = h (km)", ylabel="relative error", title="(b) against the resolution (C = 0.01)"
    )
    ticks_at(ax, ds)
    ax.legend(fontsize=7)
    # (c) against rows
    rows, ev, ep, walls = [], [], [], []
    for c, n in zip(row_cases(quick), ROWS_QUICK if quick else ROWS_FULL):
        s = Reading(runs.summary(c))
        rows.append(n)
        ev.append(s.get("v_rel_error") if s.ok else float("nan"))
        ep.append(s.get("p_slope_rel_error") if s.ok else float("nan"))
        walls.append(s.get("wall_time_s"))
        numbers.append(
            (
                f"{n} rows ({16 * n} particles): v error, dP/dx error, wall time",
                f"{100 * ev[-1]:.2f} %, {100 * ep[-1]:.1f} %, {walls[-1]:.1f} s" if s.ok else s.summary["status"],
                "16 rows in the paper",
            )
        )
    ax = axes[2]
    ax.semilogy(rows, ev, "o-", label="v_mean vs Eq. 41")
    ax.semilogy(rows, ep, "s-", label="dP/dx vs Eq. 39")
    ax.set(
        xlabel="rows in the periodic strip", ylabel="relative error", title="(c) against the strip's rows", xscale="log"
    )
    ticks_at(ax, rows, template="{:.0f}")
    ax.legend(fontsize=7)
    # (d) the grid against its cell size
    gdx, gev, gep = [], [], []
    for c in grid_cases(quick):
        s = Reading(runs.summary(c))
        if s.ok:
            gdx.append(runs[c].result.params["dx"] / 1e3)
            gev.append(s.get("v_rel_error_late"))
            gep.append(s.get("p_slope_rel_error"))
            errors = f"{100 * gev[-1]:.2f} %, {100 * gep[-1]:.2f} %, {s.get('wall_time_s'):.1f} s"
            numbers.append(
                (
                    f"grid, dx = {gdx[-1]:g} km: v error, dP/dx error, wall time",
                    errors,
                    "issue 14: <= 1 %, <= 3 % at 7 km",
                )
            )
    ax = axes[3]
    ax.loglog(gdx, gev, "o-", color="C3", label="v_mean vs Eq. 41")
    ax.loglog(gdx, gep, "s-", color="C4", label="dP/dx vs Eq. 39")
    ov, op = observed_orders(gdx, gev), observed_orders(gdx, gep)
    for i in range(len(ov)):
        ax.annotate(
            f"p = {ov[i]:.2f}",
            (np.sqrt(gdx[i] * gdx[i + 1]), np.sqrt(gev[i] * gev[i + 1])),
            fontsize=7,
            xytext=(0, 4),
            textcoords="offset points",
            ha="center",
            color="C3",
        )
    if ov:
        numbers.append(("grid: observed orders of the v error (coarse to fine)", ", ".join(f"{o:.2f}" for o in ov), ""))
        numbers.append(("grid: observed orders of the dP/dx error", ", ".join(f"{o:.2f}" for o in op), ""))
    ax.set(xlabel="grid cell size dx (km)", ylabel="relative error", title="(d) grid: against the cell size")
    ticks_at(ax, gdx)
    ax.legend(fontsize=7)
    return finish(
        fig,
        out_dir,
        NAME,
        "Convergence: step, resolution and rows of the strip; the grid's cell size",
        "Errors of the 20 h straight-coast profile against Eqs. 41 and 39. The analytic speed is a "
        "limit (the stress is assumed on the yield envelope everywhere), so the error against it "
        "need not vanish; the dashed curve in (a) compares with the finest step instead. In (c) "
        "the strip is periodic in y, so one row of particles (its periodic images do the rest) "
        "already represents the 1D problem; the neighbour search sums over every periodic image "
        "within the cut-off, so narrow strips are exact. (d) The grid method (implicit step, "
        "dt = 1 h) at 14, 7, 3.5 and 1.75 km on a periodic strip 14 km long (the profile is uniform along the coast), p the observed order between neighbours.",
        numbers,
    )
