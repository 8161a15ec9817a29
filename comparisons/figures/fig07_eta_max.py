"""Fig. 7: velocity profiles at dt = 11 s for eta_max = 1e11 and 5e9."""

from __future__ import annotations

import matplotlib.pyplot as plt

from .common import STRAIGHT, Reading, Section, case, save
from .straight_common import profile_panel

NAME = "fig07_eta_max"
ETAS = (1e11, 5e9)


def cases(quick: bool):
    return [case(STRAIGHT, quick=quick, sph__dt=11.0, sph__eta_max=e) for e in ETAS]


def draw(runs, out_dir, quick: bool) -> Section:
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6), sharey=True)
    numbers = []
    for ax, c, eta, color in zip(axes, cases(quick), ETAS, ("C3", "C0")):
        run = runs[c]
        s = Reading(run.summary)
        profile_panel(ax, run, f"eta_max = {eta:g}", "v", color)
        ax.set_title(
            f"eta_max = {eta:g} kg/(m s), dt = 11 s\ndispersion {100 * s.get('v_dispersion'):.2f} %, "
            f"at eta_max {100 * s.get('eta_capped_fraction', 0):.0f} % of the time",
            fontsize=9,
        )
        numbers.append(
            (
                f"eta_max = {eta:g}: status, v_mean, dispersion",
                f"{s.summary['status']}, {s.get('v_mean'):.5f}, {100 * s.get('v_dispersion'):.2f} %",
                "paper: fluctuating" if eta == 1e11 else "paper: stable",
            )
        )
    axes[1].set_ylabel("")
    fig.suptitle("dt = 11 s (C ~ 0.05): does the viscous limit Eq. 34 control the step?")
    path = save(fig, out_dir, NAME)
    a, b = (Reading(runs.summary(c)) for c in cases(quick))
    both_stable = a.ok and b.ok and a.get("v_dispersion") < 0.02
    verdict = (
        f"Here both runs are stable at 11 s (dispersion {100 * a.get('v_dispersion'):.2f} % with 1e11), "
        "far above Eq. 34's 0.45 s: in plastic flow the Mohr-Coulomb stress does not grow with the strain "
        "rate (its deviator is P sin(phi) whatever the rate), so a perturbation meets no viscous "
        f"stiffness; eta_max is reached in only {100 * a.get('eta_capped_fraction', 0):.2g} % of the "
        "compressed particle-steps with 1e11. With 5e9 the ice is mostly viscous and the profile is smooth."
        if both_stable
        else f"Here eta_max = 1e11 gives status {a.summary['status']} with dispersion "
        f"{100 * a.get('v_dispersion'):.2f} %, and 5e9 status {b.summary['status']}."
    )
    return Section(
        NAME,
        "Fig. 7: eta_max = 1e11 against 5e9 at dt = 11 s",
        [path],
        "The paper finds large fluctuations at dt = 11 s with eta_max = 1e11 and a stable run with "
        "5e9, and concludes that the viscous limit (Eq. 34: 0.45 s and 8.9 s) controls the step. " + verdict,
        numbers,
    )
