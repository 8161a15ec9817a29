"""What we learn from the methods: cached runs, sweeps, figures, benchmarks, output formats and
the ``broken-ice`` command.

>>> import comparisons
>>> ds = comparisons.open_run("runs/sc")        # doctest: +SKIP
"""

from .formats import open_run

__all__ = ["open_run"]
