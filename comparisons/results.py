"""What the derived numbers need to know of a run's result, whatever method produced it.

Every module that reads a result (the summary, probes, gates, edges, the arch rule, the figures)
asks here whether the result's items are grid cells, so that question is answered one way: by
the method contract's ``mass`` field (:class:`comparisons.methods.Simulation`), which only the
cells of a grid carry, since they hold different amounts of ice. It also holds the speed below
which ice counts as at rest, which the summary and the arch rule share.
"""

from __future__ import annotations

#: m/s: ice "faster than 1 cm/s" is moving; slower, at rest
MOVING_SPEED = 0.01


def is_grid(result) -> bool:
    """Whether a result's items are grid cells (fixed, each holding its own ``mass`` of ice)
    rather than particles or floes. A grid result also reports its ``lattice`` in ``params``."""
    return "mass" in result.fields
