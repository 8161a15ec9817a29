"""The cases the figures and the benchmarks ask for: shipped scenes with canonical overrides.

Cases are built from the shipped scenes and sorted overrides, so two figures (or a figure and a
benchmark) asking for the same run share one cache entry. ``quick`` swaps in coarse, short versions
for the smoke tests.
"""

from __future__ import annotations

from .sweep import Case

STRAIGHT = "straight_coast"
CORNER = "corner_coast"
STRAIT = "strait"

# Quick mode: the straight coast for 4 h (not steady: a smoke test), the corner coast at twice
# the spacing and floe size for one day.
QUICK = {
    STRAIGHT: {"time.t_end": 14400.0},
    CORNER: {
        "ice.spacing": 14200.0,
        "coast.corner_radius": 14200.0,
        "ice.floe_diameter": "[8000.0, 20000.0]",
        "time.t_end": 86400.0,
        "time.output_interval": 10800.0,
    },
    # the strait at twice the spacing and floe size (its coasts' corner radius stays 5 km) for one
    # day: too short to tell an arch, a smoke test of the figure
    STRAIT: {
        "ice.spacing": 10000.0,
        "ice.floe_diameter": "[5600.0, 14000.0]",
        "time.t_end": 86400.0,
        "time.output_interval": 10800.0,
        "grid.dx": 10000.0,
    },
}


def fmt(value) -> str:
    """The shortest text that reads back as exactly this value (``1e+11``, ``0.005``)."""
    if isinstance(value, float):
        for digits in range(1, 18):
            text = f"{value:.{digits}g}"
            if float(text) == value:
                return text
        return repr(value)
    return str(value)


def case(scene: str, method: str = "sph", quick: bool = False, **sets) -> Case:
    """A case of a shipped scene with overrides given as ``section__key=value`` keywords."""
    items = dict(QUICK.get(scene, {})) if quick else {}
    items.update({k.replace("__", "."): v for k, v in sets.items()})
    return Case(scene, method, tuple(sorted(f"{k}={fmt(v)}" for k, v in items.items())))
