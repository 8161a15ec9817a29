"""Fig. 8: velocity profiles at 16 h for three wall stiffnesses beta_bc (C = 0.03)."""

from __future__ import annotations

import matplotlib.pyplot as plt

from .common import STRAIGHT, Reading, Section, case, save
from .straight_common import profile_panel

NAME = "fig08_beta_bc"
STARS = (0.1, 1.0, 10.0)


def cases(quick: bool):
    hours = {} if quick else {"time__t_end": 57600.0}
    return [case(STRAIGHT, quick=quick, sph__C=0.03, sph__beta_bc_star=b, **hours) for b in STARS]


def draw(runs, out_dir, quick: bool) -> Section:
    fig, ax = plt.subplots(figsize=(6, 4))
    numbers = []
    base = None
    for c, b, color in zip(cases(quick), STARS, ("C1", "C0", "C2")):
        run = runs[c]
        s = Reading(run.summary)
        profile_panel(ax, run, f"beta_bc / (rho Delta^3 f^2) = {b:g}", "v", color, show_analytic=(b == STARS[-1]))
        base = s.get("v_mean") if b == 1.0 else base
        gap = s.get("min_coast_gap_seen_m")
        numbers.append(
            (
                f"beta* = {b:g} ({run.result.params['beta_bc']:.3g} N/m): v_mean, closest approach to the wall",
                f"{s.get('v_mean'):.5f}, {gap:.0f} m (overlap {3500 - gap:.0f} m)",
                "paper: independent once large enough",
            )
        )
    t = runs[cases(quick)[0]].result.t_end_s / 3600
    ax.set_title(f"{t:.0f} h, C = 0.03")
    path = save(fig, out_dir, NAME)
    vs = [Reading(runs.summary(c)).get("v_mean") for c in cases(quick)]
    numbers.append(
        (
            "largest change of v_mean for a 10x stiffer wall",
            f"{100 * max(abs(vs[1] - vs[0]) / vs[1], abs(vs[2] - vs[1]) / vs[1]):.3f} %",
            "< 1 % (issue 3)",
        )
    )
    return Section(
        NAME,
        "Fig. 8: wall stiffness beta_bc",
        [path],
        "The wall spring constant in Fig. 8's dimensionless form, beta_bc / (rho Delta^3 f^2) (its "
        "three values are not given in the paper; ours are 0.1, 1 and 10, i.e. 6.5e5-6.5e7 N/m). "
        "The overlap of the wall column with the wall shrinks as 1/beta_bc, and the speed profile "
        "does not change.",
        numbers,
    )
