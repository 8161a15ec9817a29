"""The progress line of a run: simulated time, steps per second and an estimate of the time left.

``broken-ice run`` redraws one line on a terminal (and writes a line every 10 % otherwise); each
case of a sweep, running in its own worker process, writes whole lines once it has run for a few
seconds, so short cases stay quiet and several workers do not overwrite each other's line.

Before a method's first run in an environment its numba kernels compile, 3 to 50 s of
silence after an estimate of a few seconds; :func:`compile_note` gives the line that says so,
printed by the commands (``broken-ice run``, ``sweep``, ``figures``) and by the library only
through a progress callback's ``note``. The cache is cold when none of the method's compiled
functions has a current entry in numba's on-disk index (``<function>-<line>.pyXY.nbi``, in the
package's ``__pycache__`` or under ``NUMBA_CACHE_DIR``), read through the functions' own cache
objects so the rules are numba's: an index of another numba version or of an edited source
file does not count, nor one a method's ``jit.refresh_stale_caches`` flushed. A choice of
numerics whose kernels live apart (:data:`COLD_PARTS`) is judged by that module alone.
"""

from __future__ import annotations

import math
import sys
import time

from scenes.limits import human_duration

from .methods import package_of, simulation_class

#: Wall time of a method's compilation in a cold cache, s: its first run less a warm one, on the
#: 2-core machine of docs/performance.md (section "Compiling the kernels").
COMPILE_S = {"sph": 22.0, "dem": 9.0, "pymunk": 3.0, "grid": 8.0}
#: Numerics choices whose kernels live in a module of their own, compiled on the first run that
#: makes the choice: ``(method, key, value): (module, compile s)``.
COLD_PARTS = {("sph", "stress", "implicit"): ("sph.implicit", 28.0)}


class Progress:
    """Called as ``progress(t, t_end, steps)`` after every chunk of a run (``runner.execute``).

    Parameters
    ----------
    label : str
        Printed first (``"sph straight_coast"``).
    enabled : bool
        False prints nothing.
    stream : file, optional
        Default stderr.
    lines : bool, optional
        Whole lines instead of one redrawn line; default: whole lines unless ``stream`` is a
        terminal.
    delay_s : float
        Print nothing before this much wall time has passed (sweep cases: 5 s).
    every_s : float
        In line mode, a line at least every this many seconds of wall time as well as every 10 %.
    """

    def __init__(
        self,
        label: str,
        enabled: bool = True,
        stream=None,
        *,
        lines: bool | None = None,
        delay_s: float = 0.0,
        every_s: float = math.inf,
    ):
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled
        tty = getattr(self.stream, "isatty", lambda: False)()
        self.redraw = tty if lines is None else not lines
        self.delay_s = delay_s
        self.every_s = every_s
        self.start = time.perf_counter()
        self.first: tuple[float, float, int] | None = None  # (wall, t, steps) at the first call
        self.last = -math.inf
        self.last_pct = -10
        self.drawn = False

    def note(self, text: str) -> None:
        """One line of its own (for example the run's estimate), before the progress line."""
        if self.enabled:
            self.stream.write(f"{self.label}: {text}\n")
            self.stream.flush()

    def __call__(self, t: float, t_end: float, steps: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.first is None:
            self.first = (now, t, steps)
        frac = min(1.0, t / t_end) if t_end > 0 else 1.0
        pct = int(100 * frac)
        wall = now - self.start
        if wall < self.delay_s and not self.drawn:  # a short run stays quiet, its end too
            return
        if self.redraw:
            if now - self.last < 0.2 and frac < 1:
                return
        elif pct < self.last_pct + 10 and now - self.last < self.every_s and frac < 1:
            return
        self.last, self.last_pct = now, pct
        self.stream.write(
            ("\r" if self.redraw else "") + self.line(now, t, t_end, steps, pct) + ("" if self.redraw else "\n")
        )
        self.stream.flush()
        self.drawn = True

    def line(self, now: float, t: float, t_end: float, steps: int, pct: int) -> str:
        """``label [####......]  40%  t = 8.00 / 20.00 h  1.2e+04 steps  3400 steps/s  left ~4 s``."""
        w0, t0, s0 = self.first
        span = now - w0
        rate = (steps - s0) / span if span > 0 else math.nan
        sim_rate = (t - t0) / span if span > 0 else math.nan  # simulated s per wall s
        left = (t_end - t) / sim_rate if sim_rate > 0 else math.nan
        bar = "#" * (pct // 5) + "." * (20 - pct // 5)
        unit, scale = ("days", 86400.0) if t_end >= 3 * 86400 else ("h", 3600.0)
        left_text = human_duration(left) if math.isfinite(left) else "?"
        rate_text = f"{rate:.3g}" if math.isfinite(rate) else "?"
        return (
            f"{self.label} [{bar}] {pct:3d}%  t = {t / scale:.2f} / {t_end / scale:.2f} {unit}  "
            f"{steps} steps  {rate_text} steps/s  wall {human_duration(now - self.start)}  left ~{left_text}"
        )

    def done(self) -> None:
        if self.enabled and self.redraw and self.drawn:
            self.stream.write("\n")
            self.stream.flush()


def compile_note(method: str, numerics: dict | None = None) -> str | None:
    """``"compiling kernels (first run of this method in this environment, about N s)"`` when
    ``method``'s numba cache is cold for a run with ``numerics`` (module docstring), else None."""
    numerics = numerics or {}
    parts = [(module, s) for (m, k, v), (module, s) in COLD_PARTS.items() if m == method and str(numerics.get(k)) == v]
    if kernels_cold(method):
        seconds = COMPILE_S.get(method, 0.0) + sum(s for _, s in parts)
    else:
        seconds = sum(s for module, s in parts if kernels_cold(method, module))
    if not seconds:
        return None
    return f"compiling kernels (first run of this method in this environment, about {seconds:.0f} s)"


def kernels_cold(method: str, module: str | None = None) -> bool:
    """Whether none of the cached numba functions of ``method``'s package (or of ``module`` of
    it alone) has a current entry in numba's on-disk cache; False when it cannot tell."""
    # numba is imported here, not with this module, so that the command line stays quick to
    # start for runs it refuses; the method's import below pays for it anyway.
    from numba.core.registry import CPUDispatcher

    simulation_class(method)  # imports the method's modules (compiling nothing)
    prefix = module or package_of(method)
    found = False
    for name, mod in list(sys.modules.items()):
        if name != prefix and not name.startswith(prefix + "."):
            continue
        for obj in list(vars(mod).values()):
            index = getattr(getattr(obj, "_cache", None), "_cache_file", None)
            if not isinstance(obj, CPUDispatcher) or index is None:  # not cached on disk
                continue
            found = True
            try:
                if index._load_index():
                    return False
            except Exception:  # noqa: BLE001 (an index being written, numba's internals changed: say nothing)
                return False
    return found
