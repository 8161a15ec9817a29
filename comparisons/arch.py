"""Arch or flow: whether the ice jams upstream of a gate, when, and where the arch sits.

The verdict comes from the gate's mass-flux series alone (:mod:`comparisons.gates`), by the
rule of docs/strait.md: the ice **arches** when ``|F_m|`` stays below 1 % of its first-day peak
(the largest ``|F_m|`` at outputs within the first day) at every output of a stretch of at
least one whole day; the arch forms at the start of the first such stretch (``t_arch_s``, the
first output of it). Otherwise the ice **flows**, provided the series could have shown an arch:
it runs at least two days (the first day, which sets the peak, and one more); a shorter series,
or one whose first-day peak is zero (no ice reached the gate), is **undecided**. An arch that
breaks later (``|F_m|`` back above the threshold after the stretch) is still an arch, with the
time it broke (``t_break_s``) and, when the ice arched again for a whole day or more and held
to the end, the time that last arch formed (``t_rearch_s``). A series that ends below the threshold, for less than a day, is
**undecided** too: the jam may be an arch the run stopped too soon to see (the DEM at floe
friction 0.9 in the strait's 20 km channel: two runs below it for their last 3 and 9 h of six
days, which the rule once called flow).

A pack that never flows has no flowing peak to fall from, and the rule above would call it flow
(the elliptical law's grid Picard on the strait: 73 kg/s at its first-day peak, 6e8 kg through in
six days). So, given the **free-drift flux** across the gate (``free_flux``: rho_i h A times the
free drift's component along the gate's normal times the gate's length, the flux of ice that no
stress held back), a series of at least two days whose ``|F_m|`` stays below 1 % of it at every
output, and is not zero throughout (ice reached the gate), is an arch **held from the start**:
``t_arch_s`` is its first output, and it never broke.

Where the arch sits is read from the fields (:func:`position`): the arch is the downstream face
of the ice at rest. Across the gate's span, in strips one Delta (or one cell) wide, the ice at
rest (speed below ``results.MOVING_SPEED``, 1 cm/s; grid cells at least half full, inside the
grid's edge) that lies furthest
downstream marks the arch in that strip; ``distance_m`` is the mean over the strips of its
distance upstream of the gate's line (negative: downstream of it), with the strips' smallest
and largest distances (the arch's sag) and the fraction of the strips that hold ice at rest.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .results import MOVING_SPEED, is_grid

DAY = 86400.0
ARCH_FRACTION = 0.01
#: the end of the reason of an arch held from the start, which readers of a summary match
HELD = "held from the start"


@dataclass(frozen=True)
class Verdict:
    """What a gate's flux series says: ``regime`` is "arch", "flow" or "undecided"."""

    regime: str
    reason: str
    peak_kg_s: float | None = None
    threshold_kg_s: float | None = None
    t_arch_s: float | None = None
    t_break_s: float | None = None
    t_rearch_s: float | None = None

    def to_dict(self) -> dict:
        return {("arch_" + k if not k.startswith("t_") else k): v for k, v in asdict(self).items()}


def detect(
    t: np.ndarray,
    mass_flux: np.ndarray,
    fraction: float = ARCH_FRACTION,
    window: float = DAY,
    free_flux: float | None = None,
) -> Verdict:
    """The verdict of a mass-flux series (kg s^-1) over the outputs ``t`` (s), with the gate's
    free-drift flux ``free_flux`` (kg s^-1) when known; see the module."""
    t = np.asarray(t, dtype=float)
    f = np.abs(np.asarray(mass_flux, dtype=float))
    if len(t) < 2 or t[-1] - t[0] < window - 1e-6:
        return Verdict(
            "undecided",
            f"the series spans {(t[-1] - t[0]) / DAY if len(t) else 0:.3g} days: "
            "less than the first day that sets the peak",
        )
    first = t <= t[0] + window + 1e-6
    peak = float(np.nanmax(f[first]))
    if free_flux is not None and free_flux > 0 and t[-1] - t[0] >= 2 * window - 1e-6:
        top = float(np.nanmax(f))
        if 0 < top < fraction * free_flux:
            return Verdict(
                "arch",
                f"|F| < {fraction:.0%} of the free-drift flux across the gate ({free_flux:.3g} kg/s) at every "
                f"output of the {(t[-1] - t[0]) / DAY:.3g} days (at most {top:.3g} kg/s): {HELD}",
                peak,
                fraction * free_flux,
                float(t[0]),
            )
    if not peak > 0:
        return Verdict("undecided", "no ice crossed the gate in the first day (zero peak)", peak_kg_s=peak)
    thr = fraction * peak
    below = np.isfinite(f) & (f < thr)
    # where the stretch below the threshold that runs to the end begins (if the series ends below it)
    end_start = float(t[np.nonzero(~below)[0][-1] + 1]) if below[-1] else None
    i = 0
    while i < len(t):
        if not below[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(t) and below[j + 1]:
            j += 1
        if t[j] - t[i] >= window - 1e-6:
            after = np.nonzero(~below[j + 1 :])[0]
            t_break = float(t[j + 1 + after[0]]) if after.size else None
            held = t_break is not None and end_start is not None and t[-1] - end_start >= window - 1e-6
            t_rearch = end_start if held else None
            why = (
                f"|F| < {fraction:.0%} of the first-day peak from {t[i] / DAY:.3g} d for "
                f"{(t[j] - t[i]) / DAY:.3g} d"
                + (f"; broke at {t_break / DAY:.3g} d" if t_break else "; held to the end")
                + (f"; arched again from {t_rearch / DAY:.3g} d to the end" if t_rearch is not None else "")
            )
            return Verdict("arch", why, peak, thr, float(t[i]), t_break, t_rearch)
        i = j + 1
    if end_start is not None:
        return Verdict(
            "undecided",
            f"|F| < {fraction:.0%} of the first-day peak for the last "
            f"{(t[-1] - end_start) / 3600:.3g} h, less than the whole day an arch needs: "
            "the series ends too soon to tell",
            peak,
            thr,
        )
    if t[-1] - t[0] < 2 * window - 1e-6:
        return Verdict(
            "undecided",
            f"no whole day below {fraction:.0%} of the peak, but the series spans only "
            f"{(t[-1] - t[0]) / DAY:.3g} days (two are needed to tell flow)",
            peak,
            thr,
        )
    return Verdict("flow", f"|F| never stayed below {fraction:.0%} of the first-day peak for a whole day", peak, thr)


def position(result, gate, k: int = -1, flow_sign: float = 1.0) -> dict:
    """Where the ice at rest ends, upstream of ``gate``, at output ``k`` (see the module).

    ``flow_sign`` is the sign of the flux when the ice flows (that of the first-day peak): +1
    when the ice moves towards the left of a -> b. Returns ``distance_m`` (mean over strips,
    upstream positive), ``distance_min_m``, ``distance_max_m`` and ``strips_at_rest`` (fraction),
    or ``{"distance_m": None}`` when no ice across the gate is at rest."""
    x, y = result.fields["x"][k], result.fields["y"][k]
    speed = np.hypot(result.fields["u"][k], result.fields["v"][k])
    ice = np.isfinite(x) & np.isfinite(speed)
    if is_grid(result):  # grid cells: those inside its 1/2 edge (comparisons.edges)
        ice &= result.fields["rho"][k] >= 0.5 * result.params["rho_0"]
    a, b = np.asarray(gate.a, dtype=float), np.asarray(gate.b, dtype=float)
    tx, ty = (b - a) / gate.length
    nx, ny = gate.normal
    lateral = (x - a[0]) * tx + (y - a[1]) * ty
    downstream = flow_sign * ((x - a[0]) * nx + (y - a[1]) * ny)
    width = result.params["lattice"]["dx"] if is_grid(result) else result.scene.ice.spacing
    edges = np.arange(0.0, gate.length + width, width)
    strips = np.digitize(lateral, edges) - 1
    inside = ice & (lateral >= 0) & (lateral <= gate.length)
    rest = inside & (speed < MOVING_SPEED)
    fronts, wet = [], 0
    for s in range(len(edges) - 1):
        if not np.any(inside & (strips == s)):
            continue  # land or open water across this strip
        wet += 1
        sel = rest & (strips == s)
        if np.any(sel):
            fronts.append(-float(np.max(downstream[sel])))
    if not fronts:
        return {"distance_m": None, "distance_min_m": None, "distance_max_m": None, "strips_at_rest": 0.0}
    return {
        "distance_m": float(np.mean(fronts)),
        "distance_min_m": float(np.min(fronts)),
        "distance_max_m": float(np.max(fronts)),
        "strips_at_rest": len(fronts) / wet,
    }
