"""Speed against accuracy for the jammed corner: the error of the jammed state against the
converged reference versus wall time, for the explicit SPH from the paper's C = 0.1 down to
fixed steps below Eq. 34, and the implicit SPH (``sph.stress = "implicit"``) from C = 0.1 up.

The jammed state after four days: the probe's mean v over its last day (day 3-4)
and the mean speed in the box "jammed" (100 < x < 135 km, 150 < y < 298 km) at the end. The
reference for each eta_max is the explicit scheme at fixed steps below Eq. 34 (dt < Delta^2 rho
/ eta_max), halved at least twice, extrapolated to dt = 0 (``converged``). These runs are long
(hours of wall time at eta_max = 1e11): the figure is drawn only by ``broken-ice figures
--long`` (or ``--only corner_speed_vs_accuracy``), and in ``--quick`` on the coarse scene.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib import ticker

from ..jam import (
    TOLERANCE,
    error,
    explicit_C_case,
    explicit_dt_case,
    extrapolated,
    halving_change,
    implicit_case,
    missing_reference,
    plan,
    reference,
    speedups,
)
from ..jam import cases as cases  # noqa: F401 (the figure's cases are the study's)
from .common import Section, fmt, save

NAME = "corner_speed_vs_accuracy"  # in LONG_FIGURES: drawn by ``figures --long`` (and ``--quick``)
PARTIAL = True  # ``figures --cached`` draws it from the runs there are (see ``draw``)


def _plain_log_ticks(axis, values):
    """Log-axis ticks at 1, 2, 5 per decade (1 per decade beyond two decades), written plainly ("20",
    not "2x10^1"), minor ticks unlabelled: the default labels the minor ticks of a narrow range, and
    they collide."""
    lo, hi = min(values), max(values)
    wide = hi > 300.0 * lo
    axis.set_major_locator(ticker.LogLocator(base=10.0, subs=(1.0,) if wide else (1.0, 2.0, 5.0)))
    axis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(ticker.NullFormatter())


def _label(run) -> str:
    p = run.result.params
    if p.get("stress") == "implicit":
        return f"C={fmt(p['C'])}"
    return f"dt={fmt(p['dt_fixed'])} s" if p.get("dt_mode") == "fixed" else f"C={fmt(p['C'])}"


def draw(runs, out_dir, quick: bool) -> Section:
    etas = list(plan(quick))
    fig, axes = plt.subplots(1, len(etas), figsize=(6.2 * len(etas), 4.8), squeeze=False, layout="constrained")
    numbers = []
    for ax, eta in zip(axes[0], etas):
        p = plan(quick)[eta]
        ax.set_title(f"eta_max = {eta:g} kg m^-1 s^-1")
        lacking = missing_reference(runs, quick, eta)
        if lacking:  # figures --cached, before the reference's runs are all there
            text = "reference runs not computed yet: dt = " + ", ".join(f"{d:g}" for d in lacking) + " s"
            ax.text(0.5, 0.5, text.replace(": ", ":\n"), transform=ax.transAxes, ha="center", va="center")
            ax.set_axis_off()
            numbers.append((f"eta_max = {eta:g}: reference", "not drawn", text))
            continue
        ref = reference(runs, quick, eta)
        numbers.append(
            (
                f"eta_max = {eta:g}: reference probe v over the last day (m/s), jammed box speed (m/s)",
                f"{ref['probe']:.5f} +- {ref['probe_unc']:.5f}, {ref['box']:.5f} +- {ref['box_unc']:.5f}",
                "explicit at dt = " + ", ".join(f"{d:g}" for d in p["dt"]) + " s, extrapolated to dt = 0 "
                "where the sequence is geometric (else its finest run)",
            )
        )
        numbers.append(
            (
                f"eta_max = {eta:g}: explicit sequence, probe / box (m/s)",
                "; ".join(f"{a:.5f} / {b:.5f}" for a, b in zip(ref["probe_seq"], ref["box_seq"])),
                "falls with dt: not converged at the paper's C = 0.1",
            )
        )
        # Where neither sequence converges geometrically the reference is the finest run itself
        # (``converged``): its error is zero by construction, so it is not drawn as a point.
        finest_is_ref = not extrapolated(ref)
        finest = explicit_dt_case(quick, eta, p["dt"][-1])
        unc = 100 * max(ref["probe_unc"] / abs(ref["probe"]), ref["box_unc"] / abs(ref["box"]))
        if finest_is_ref:
            numbers.append(
                (
                    f"eta_max = {eta:g}: reference",
                    f"the dt = {p['dt'][-1]:g} s run",
                    "the sequence is not geometric (ratios "
                    f"{ref['probe_ratio']:.2f}, {ref['box_ratio']:.2f}): no extrapolation; "
                    f"uncertainty = the last change, {unc:.1f} %",
                )
            )
        groups = (
            (
                "explicit SPH",
                "s",
                "C3",
                [explicit_C_case(quick, eta, C) for C in p["C"]] + [explicit_dt_case(quick, eta, d) for d in p["dt"]],
            ),
            ("implicit SPH", "o", "C0", [implicit_case(quick, eta, C) for C in p["implicit"]]),
        )
        walls, errors = [], [100 * TOLERANCE]
        for name, marker, color, cs in groups:
            pts = []
            for c in cs:
                if c not in runs:  # figures --cached: not computed yet
                    numbers.append((f"eta_max = {eta:g}, {name} {c.overrides}", "not computed yet", ""))
                    continue
                if finest_is_ref and c == finest:
                    ax.text(
                        0.98,
                        0.97,
                        f"reference: the dt = {p['dt'][-1]:g} s run ({runs.summary(c).get('wall_time_s', 0):.0f} s)",
                        transform=ax.transAxes,
                        ha="right",
                        va="top",
                        fontsize=8,
                        color=color,
                    )
                    continue
                run = runs[c]
                s = run.summary
                e = error(s, ref)
                wall = max(float(s.get("wall_time_s") or 0.0), 1e-2)
                if e == e:
                    pts.append((wall, max(e, 1e-4), _label(run)))
                    walls.append(wall)
                    errors.append(100 * max(e, 1e-4))
                numbers.append(
                    (
                        f"eta_max = {eta:g}, {name} {_label(run)}: error, wall time, steps",
                        f"{100 * e:.1f} %, {wall:.0f} s, {s.get('steps')}"
                        if e == e
                        else f"{s.get('status')}: {str(s.get('reason'))[:80]}",
                        f"within {100 * TOLERANCE:.0f} %?" if e == e else "",
                    )
                )
            if pts:  # joined in the plan's order, the step falling (wall times vary with the machine's load)
                ax.loglog(
                    [q[0] for q in pts], [100 * q[1] for q in pts], marker=marker, color=color, ls="-", label=name
                )
                for k, (w, e, lab) in enumerate(pts):
                    ax.annotate(
                        lab,
                        (w, 100 * e),
                        fontsize=7,
                        xytext=(4, (3, -9, 13, -19, 23, -29, 33)[k % 7]),
                        textcoords="offset points",
                        color=color,
                    )
        ax.axhline(100 * TOLERANCE, color="0.4", ls="--", lw=1, label="15 % of the reference")
        bottom = min(errors + [unc]) / 2
        ax.axhspan(bottom, unc, color="0.88", zorder=0, label="reference uncertainty")
        ax.set_ylim(bottom=bottom)
        _plain_log_ticks(ax.xaxis, walls or [1.0])
        _plain_log_ticks(ax.yaxis, errors)
        ax.set(xlabel="wall time of the run (s)", ylabel="jammed-state error (%)")
        halving = halving_change(runs, quick, eta)
        if halving is not None:
            numbers.append(
                (
                    f"eta_max = {eta:g}: implicit C = {fmt(halving['C'])} -> {fmt(halving['C'] / 2)}, "
                    "change of probe / box",
                    f"{100 * halving['probe']:.1f} % / {100 * halving['box']:.1f} %",
                    "issue 13: < 5 %",
                )
            )
    # One legend below the panels: inside, it sits on the cheap, accurate corner where the implicit runs are.
    handles, names = max((ax.get_legend_handles_labels() for ax in axes[0]), key=lambda hn: len(hn[1]))
    if names:
        fig.legend(handles, names, loc="outside lower center", ncol=len(names), fontsize=8)
    days = "1 day, coarse scene" if quick else "4 days"
    fig.suptitle(f"Corner coast, jammed pack after {days}: error against the converged reference vs cost")
    path = save(fig, out_dir, NAME)
    for eta, sp in speedups(runs, quick).items():
        label = lambda c: _label(runs[c]) if c is not None else "none"
        numbers.append(
            (
                f"eta_max = {eta:g}: cheapest run within 15 %, explicit / implicit",
                f"{label(sp['explicit'])} ({sp['explicit_wall_s']:.0f} s) / {label(sp['implicit'])} "
                f"({sp['implicit_wall_s']:.0f} s)",
                "",
            )
        )
        numbers.append(
            (
                f"eta_max = {eta:g}: sph_implicit_corner_speedup",
                f"{sp['speedup']:.1f}" if sp["speedup"] else "n/a",
                "issue 13: >= 5",
            )
        )
    return Section(
        NAME,
        "Jammed corner: speed against accuracy, explicit and implicit SPH",
        [path],
        "The error of the jammed state (the probe's mean v over the last day and the mean speed in the "
        "jammed box at the end, the larger of the two relative errors) against the reference, the explicit "
        "scheme at fixed steps below Eq. 34 extrapolated to dt = 0, versus the wall time of the run. The "
        "explicit scheme's creep follows its step even below Eq. 34; the implicit step's does not. Wall "
        "times are those of the runs when computed (on a shared machine: compare like with like).",
        numbers,
    )
