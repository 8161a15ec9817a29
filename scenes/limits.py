"""What a run may ask of the machine: the ``[run]`` section, and the one message that refuses more.

A unit slip is the commonest mistake with SI scene files: ``ice.spacing = 7.1`` (kilometres
meant, metres read) asks for some 8e8 particles, which would take the machine down instead of
getting an error. So before anything proportional to the ice is built (the lattice, the floes,
a method's arrays), what the run asks for is estimated (:class:`Demand`: particles, floes or
cells, peak bytes, steps and wall time; each method's estimate is in ``comparisons.budget``)
and compared with the caps of ``[run]``:

* ``max_memory_gb`` [the memory this machine has available when the run is checked:
  ``MemAvailable`` of ``/proc/meminfo``]: the largest estimated peak memory, GB (1e9 bytes);
* ``max_hours`` [24]: the longest estimated wall time, hours ("about a day").

A demand above a cap is refused with :class:`ResourceError` (a :class:`SceneError`, so the
command line exits with status 2): one message that leads, where a length is some thousand times
smaller than the scene's usual scale, with that length and the override probably meant (scene
lengths are in metres), then gives the count, the estimate, what the machine has and the key
that raises the cap. The caps never change a
result, so they are not part of the scene's physical key (cache entries do not depend on them).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field

from .errors import SceneError, check_keys, number

KEYS = ("max_memory_gb", "max_hours")
DEFAULT_MAX_HOURS = 24.0
#: Fallback when the machine says nothing about its memory, bytes.
FALLBACK_MEMORY = 4e9
#: A resolution length this many times smaller than the scene's usual one gets the metres hint.
HINT_FACTOR = 300.0
#: The usual resolution length of a scene is its ice region's smaller side over this (the shipped
#: scenes have 16-20 particles or floes across).
USUAL_ACROSS = 20.0


@dataclass(frozen=True)
class RunLimits:
    """The caps of ``[run]``.

    Attributes
    ----------
    max_memory_gb : float or None
        Cap on a run's estimated peak memory, GB; None: what the machine has available when
        the run is checked (:func:`available_memory`).
    max_hours : float
        Cap on a run's estimated wall time, h.
    """

    max_memory_gb: float | None = None
    max_hours: float = DEFAULT_MAX_HOURS

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "run") -> RunLimits:
        check_keys(table, set(KEYS), path)
        mem = table.get("max_memory_gb")
        if mem is not None:
            mem = number(mem, f"{path}.max_memory_gb", lo=0, lo_open=True, hi=1e9, unit="GB")
        hours = number(
            table.get("max_hours", DEFAULT_MAX_HOURS),
            f"{path}.max_hours",
            lo=0,
            lo_open=True,
            hi=1e7,
            unit="h",
        )
        return cls(max_memory_gb=mem, max_hours=hours)

    def memory_cap(self) -> tuple[float, str]:
        """The memory cap in bytes and where it comes from (for the message)."""
        if self.max_memory_gb is not None:
            return self.max_memory_gb * 1e9, "run.max_memory_gb"
        avail, how = available_memory()
        return avail, how


def available_memory() -> tuple[float, str]:
    """Bytes of memory available to a new run now, and how that was found.

    ``MemAvailable`` of ``/proc/meminfo`` (Linux: free memory plus what the kernel can reclaim);
    else the free physical pages (``os.sysconf``, an underestimate that leaves out caches);
    else 4 GB.
    """
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0, "available (MemAvailable of /proc/meminfo)"
    except OSError:
        pass
    try:
        pages = os.sysconf("SC_AVPHYS_PAGES")
        size = os.sysconf("SC_PAGE_SIZE")
        if pages > 0 and size > 0:
            return float(pages * size), "free (physical pages, os.sysconf)"
    except (ValueError, OSError, AttributeError):
        pass
    return FALLBACK_MEMORY, "assumed (the machine does not say)"


@dataclass(frozen=True)
class Demand:
    """What a run, or a scene's own set-up, asks of the machine (estimates, SI units).

    Attributes
    ----------
    who : str
        What asks: a method name (``"sph"``) or ``"the scene's lattice"``.
    count : int
        Particles, floes, cells or lattice sites.
    what : str
        Their name, plural (``"particles"``).
    bytes : float
        Estimated peak memory, B.
    steps : float or None
        Expected number of time steps (None when the method cannot tell).
    seconds : float or None
        Expected wall time, s (None when the method cannot tell).
    lengths : mapping
        The lengths that set ``count`` (``{"ice.spacing": 7.1}``, m; a pair for a range such as
        ``ice.floe_diameter``), for the metres hint.
    """

    who: str
    count: int
    what: str
    bytes: float
    steps: float | None = None
    seconds: float | None = None
    lengths: Mapping[str, float] = field(default_factory=dict)

    def describe(self) -> str:
        """One line for the progress output: ``839 particles, ~1.2e+04 steps, ~40 MB, ~1 min``."""
        parts = [f"{self.count:,} {self.what}"]
        if self.steps is not None:
            parts.append(f"~{self.steps:.3g} steps")
        parts.append(f"~{human_bytes(self.bytes)}")
        if self.seconds is not None:
            parts.append(f"~{human_duration(self.seconds)}")
        return ", ".join(parts)


class ResourceError(SceneError):
    """A run refused because its estimate exceeds a cap of ``[run]``.

    ``field`` is the cap exceeded (``run.max_memory_gb`` or ``run.max_hours``); the message is
    ``allowed`` alone, after the scene's source, because it leads with what the user most likely
    has to change (a length given in kilometres) rather than with the cap.
    """

    @staticmethod
    def _text(field, value, allowed, source) -> str:
        return f"{source}: {allowed}" if source else allowed


def check(scene, demand: Demand) -> None:
    """Refuse ``demand`` if it exceeds the scene's caps.

    Raises
    ------
    ResourceError
        Led by a length probably given in kilometres and the override meant (where one is),
        then the count, the estimate, what the machine has and the key that raises the cap.
    """
    limits: RunLimits = scene.run
    cap, how = limits.memory_cap()
    over_memory = demand.bytes > cap
    over_time = demand.seconds is not None and demand.seconds > limits.max_hours * 3600.0
    if not (over_memory or over_time):
        return
    small = _small_lengths(scene, demand.lengths)
    est = [f"about {human_bytes(demand.bytes)} of memory"]
    if demand.steps is not None:
        est.append(f"{demand.steps:.3g} steps")
    if demand.seconds is not None:
        est.append(f"{human_duration(demand.seconds)} of wall time")
    has = []
    if over_memory:
        has.append(
            f"this machine has {human_bytes(cap)} {how}"
            if how != "run.max_memory_gb"
            else f"the cap is run.max_memory_gb = {limits.max_memory_gb:g} GB"
        )
    if over_time:
        has.append(f"the cap on wall time is run.max_hours = {limits.max_hours:g} h")
    keys = []
    if over_memory:
        keys.append(f"run.max_memory_gb={_round_up(demand.bytes / 1e9)}")
    if over_time:
        keys.append(f"run.max_hours={_round_up(demand.seconds / 3600.0)}")
    sizes = (
        f"{', '.join(est)}; {' and '.join(has)}. Refused before anything was built; if this is meant, "
        f"raise the cap with --set {' --set '.join(keys)} (or a [run] section in the scene file)"
    )
    if small:
        # The likeliest fix first: the field and the length it probably meant; the sizes after.
        given = ", ".join(f"{k} = {_length(v)} m" for k, v in small.items())
        text = (
            f"{given} would need {demand.count:.3g} {demand.what} for {demand.who}. "
            f"{metres_hint(scene, demand.lengths)}. As given: {sizes}"
        )
    else:
        lengths = ", ".join(f"{k} = {_length(v)} m" for k, v in demand.lengths.items())
        text = (
            f"{demand.who} would need {demand.count:.3g} {demand.what}"
            + (f" ({lengths})" if lengths else "")
            + f": {sizes}"
        )
    field_name = "run.max_memory_gb" if over_memory else "run.max_hours"
    value = float(f"{cap / 1e9:.3g}") if over_memory else limits.max_hours
    raise ResourceError(field_name, value, text)


def usual_length(scene) -> float | None:
    """The scene's usual resolution length, m: its ice region's smaller side over 20 (None for
    explicit floes, which have no region)."""
    if scene.ice.floes:
        return None
    x0, x1, y0, y1 = scene.ice.bounds()
    side = min(x1 - x0, y1 - y0)
    return side / USUAL_ACROSS if side > 0 else None


def _small_lengths(scene, lengths: Mapping[str, float]) -> dict:
    """The lengths at least 300 times smaller than the scene's usual resolution length
    (:func:`usual_length`), which were probably meant in kilometres."""
    usual = usual_length(scene)
    if usual is None:
        return {}
    return {k: v for k, v in lengths.items() if 0 < _smallest(v) and usual / _smallest(v) >= HINT_FACTOR}


def metres_hint(scene, lengths: Mapping[str, float]) -> str:
    """The hint that scene lengths are in metres, with the override that was probably meant, for
    the lengths at least 300 times smaller than the scene's usual resolution length
    (:func:`usual_length`); empty when none is."""
    small = _small_lengths(scene, lengths)
    if not small:
        return ""
    usual = usual_length(scene)
    meant = " ".join(f"--set {k}={_length(v, 1000.0)}" for k, v in small.items())
    items = ", ".join(f"{_length(v)} m is {usual / _smallest(v):.0f} times smaller" for v in small.values())
    return (
        f"Scene lengths are in metres: kilometres meant? then {meant} ({items} than this scene's usual "
        f"{usual:g} m, a twentieth of its ice region's smaller side)"
    )


def _smallest(v) -> float:
    return float(min(v)) if isinstance(v, (tuple, list)) else float(v)


def _length(v, scale: float = 1.0) -> str:
    """A length or a pair of lengths as the scene file writes them."""
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(f"{x * scale:g}" for x in v) + "]"
    return f"{v * scale:g}"


def human_bytes(b: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if b >= size:
            return f"{b / size:.3g} {unit}"
    return f"{b:.0f} B"


def human_duration(s: float) -> str:
    if s < 60:
        return f"{s:.2g} s"
    if s < 3600:
        return f"{s / 60:.2g} min"
    if s < 86400 * 3:
        return f"{s / 3600:.3g} h"
    return f"{s / 86400:.3g} days"


def _round_up(x: float) -> str:
    """A round number above x, for the suggested cap (two significant digits)."""
    if x <= 0 or not math.isfinite(x):
        return f"{x:g}"
    e = math.floor(math.log10(x)) - 1
    return f"{math.ceil(x / 10**e) * 10**e:g}"
