"""Fig. 6a: velocity against distance from the free edge after 20 h, for the paper's C values."""

from __future__ import annotations

from .common import Reading, Section, save
from .straight_common import c_cases, profile_row

NAME = "fig06a_velocity_vs_x"


def cases(quick: bool):
    return c_cases(quick)


def draw(runs, out_dir, quick: bool) -> Section:
    cs = cases(quick)
    fig, rows = profile_row(runs, cs, "v")
    numbers = []
    for ax, C, s in rows:
        ax.set_title(
            f"C = {C:g} (dt ~ {s.get('dt_s'):.2g} s)\ndispersion {100 * s.get('v_dispersion'):.2f} %", fontsize=9
        )
        numbers.append(
            (
                f"C = {C:g}: v_mean (m/s), error vs Eq. 41, dispersion",
                f"{s.get('v_mean'):.5f}, {100 * s.get('v_rel_error'):.2f} %, {100 * s.get('v_dispersion'):.2f} %",
                f"Eq. 41: {s.get('v_analytic'):.5f}",
            )
        )
    t = runs[cs[0]].result.t_end_s / 3600
    fig.suptitle(f"Along-coast speed after {t:.0f} h (eta_max = 1e11): every particle, by distance from the free edge")
    path = save(fig, out_dir, NAME)
    disp = {runs[c].result.params["C"]: Reading(runs.summary(c)).get("v_dispersion") for c in cs}
    vmean = [Reading(runs.summary(c)).get("v_mean") for c in cs]
    spread = (max(vmean) - min(vmean)) / min(vmean)
    d05, d01 = disp.get(0.05, 0.0), disp.get(0.01, float("inf"))
    falls = d05 > 0.01 and d05 > 3 * d01  # "large" dispersion that converges away
    verdict = (
        "The dispersion falls with C as the paper says."
        if falls
        else f"Here the profiles of all C agree within {100 * spread:.2f} % and the dispersion does not fall "
        "with C (" + ", ".join(f"{100 * d:.2f} % at C = {C:g}" for C, d in disp.items()) + "): the claim "
        "is not reproduced. The spread comes from a slow symmetry-breaking instability next to the coast, "
        "seeded by round-off after about 8 h, whose size hardly depends on the step (docs/straight_coast.md)."
    )
    return Section(
        NAME,
        "Fig. 6a: velocity against x for several time steps",
        [path],
        "Every particle's along-coast speed against its distance from the free edge; particles "
        "at the same x should collapse onto one point, so the spread within a column (the "
        "dispersion: mean column standard deviation over v_analytic) measures fluctuations. The "
        "paper reports a large dispersion at C = 0.05 and convergence only for C <= 0.01. " + verdict,
        numbers,
    )
