"""Fig. 6b: pressure against distance from the free edge after 20 h, with Eq. 39."""

from __future__ import annotations

from .common import Section, finish
from .straight_common import c_cases, profile_row

NAME = "fig06b_pressure_vs_x"


def cases(quick: bool):
    return c_cases(quick)


def draw(runs, out_dir, quick: bool) -> Section:
    fig, rows = profile_row(runs, cases(quick), "p")
    numbers = []
    for ax, C, s in rows:
        ax.set_title(f"C = {C:g}: slope error {100 * s.get('p_slope_rel_error'):.1f} %", fontsize=9)
        numbers.append(
            (
                f"C = {C:g}: dP/dx (Pa/m), slope error, worst column, odd-even amplitude (Pa)",
                f"{s.get('p_slope'):.4f}, {100 * s.get('p_slope_rel_error'):.1f} %, "
                f"{100 * s.get('p_rel_error'):.1f} %, {s.get('p_odd_even'):.0f}",
                f"Eq. 39: {s.get('p_slope_analytic'):.4f}",
            )
        )
    fig.suptitle("Pressure after the run, every particle; the line is Eq. 39")
    return finish(
        fig,
        out_dir,
        NAME,
        "Fig. 6b: pressure against x for several time steps",
        "Pressure rises linearly from the free edge as Eq. 39 says, with no influence of the time "
        "step (as in the paper). Column means alternate about the line: an odd-even mode. On a "
        "regular lattice the SPH gradient of a field alternating from column to column is exactly "
        "zero at the particles (the neighbours at +-n Delta cancel for any symmetric kernel), so "
        "neither the momentum nor the continuity equation feels or damps it; the free edge and "
        "the wall excite it. It causes the worst-column error; the fitted slope is unaffected.",
        numbers,
    )
