"""What a run will ask of the machine, estimated before anything is built (issue 15).

``estimate(scene, method, numerics)`` returns a :class:`scenes.limits.Demand`: the particles,
floes or cells the run allocates, its peak memory, its steps and its wall time, from the
resolved scene alone (counts from the ice region and the spacing or the floe sizes, never by
generating them), and ``check`` refuses a demand above the scene's ``[run]`` caps with one
message (:func:`scenes.limits.check`). ``load(name, overrides, method)`` loads a scene with the
check as its precheck, so a refused scene never builds its lattice. The command line's
``run``, ``sweep`` and ``figures`` and :func:`comparisons.runner.execute` all check.

Each method's estimate is a function ``estimate(scene, numerics) -> dict`` with

``count`` (int), ``what`` (str, plural: "particles", "floes", "cells")
    What the run allocates per item.
``bytes`` (float)
    Peak memory of the method's own arrays, B (the recorded outputs are added here).
``steps``, ``seconds`` (float or None)
    Expected steps to the end time and their wall time, s (None when the method cannot tell).
``lengths`` (dict)
    The scene or numerics lengths that set ``count`` (``{"ice.spacing": 7.1}``; a pair for a
    range such as ``ice.floe_diameter``), m, for the hint that scene lengths are in metres.
``recorded``, ``fields`` (int, optional)
    Items and fields recorded at each output (default ``count`` and 7).

The SPH, DEM and pymunk estimates are below; another method provides the same function as
``estimate`` in its ``<package>.numerics`` module and is found there (the grid's:
``grid.numerics.estimate``).

The per-item figures are measurements on the 2-core development machine (``broken-ice bench``,
docs/bench.json and docs/performance.md); they are estimates, meant to tell a run of minutes
from one of days and megabytes from terabytes, not to predict a run to 10 %.
"""

from __future__ import annotations

import importlib
import math

import scenes
from scenes.limits import Demand
from scenes.limits import check as check_demand

from . import sections
from .methods import package_of

# -- measured per-item figures ------------------------------------------------------------------

#: SPH peak RSS per particle, B: docs/bench.json "sph_bytes_per_particle" (1e6 particles, 720 B).
SPH_BYTES_PER_PARTICLE = 720.0
#: SPH wall time per particle-step, s: docs/bench.json "sizes", 3.1e-7 on one core (the run's
#: loop uses one below sph.solver.PARALLEL_MIN_PARTICLES) and 1.6e-7 on both (n = 1e6).
SPH_SECONDS_PER_PARTICLE_STEP = {1: 3.1e-7, "all": 1.6e-7}
#: DEM allocated bytes per floe (contact slots, histories, lists), B: `broken-ice bench`,
#: "floe_sizes" (tracemalloc's peak at 1e4 floes, 1810 B; the RSS is lower, 570 B, until the
#: contact slots of a jammed pack are touched).
DEM_BYTES_PER_FLOE = 1850.0
#: DEM wall time per floe-step in a jammed pack, s: docs/bench.json, 824 floes at 3980 steps/s.
DEM_SECONDS_PER_FLOE_STEP = 3.1e-7
#: DEM packing of the initial field, s per floe (``floe_sizes``: 3.6e-3 at 1e5 floes).
DEM_PACKING_SECONDS_PER_FLOE = 4e-3
#: Fixed coast particles: B each on an open coast (90 measured) and on a periodic one (2.7 kB,
#: the coast sampled 16 times finer to find one period).
COAST_BYTES_OPEN, COAST_BYTES_PERIODIC = 100.0, 3000.0
#: pymunk peak RSS per body, B (``floe_sizes``: 3.7 kB at 1e5 bodies; Chipmunk's own memory).
PYMUNK_BYTES_PER_BODY = 3700.0
#: pymunk wall time per body-step, s: docs/bench.json, 824 bodies at 460 steps/s.
PYMUNK_SECONDS_PER_BODY_STEP = 2.6e-6
#: Bytes per recorded value (one float64 of one field of one item at one output): the record, the
#: stacked copy, the written copy and the summary's temporaries. Measured 26 B and 21 B with
#: 25,600 and 102,400 SPH particles (121 and 61 outputs).
OUTPUT_BYTES_PER_VALUE = 32.0
#: Fields recorded per item at each output when a method does not say (SPH: x y u v rho p eta).
OUTPUT_FIELDS = 7


def estimate(scene: scenes.Scene, method: str, numerics: dict | None = None) -> Demand:
    """What a run of ``scene`` by ``method`` asks of the machine (see the module docstring).

    Raises
    ------
    SceneError
        When the method's numerics are invalid (the same message the run would give).
    """
    scene = scene.for_method(method)
    numerics = scene.numerics(method) if numerics is None else dict(numerics)
    est = estimator(method)(scene, numerics)
    n_out = len(scene.time.output_times())
    recorded = est.get("recorded", est["count"])
    outputs = recorded * n_out * est.get("fields", OUTPUT_FIELDS) * OUTPUT_BYTES_PER_VALUE
    return Demand(who=method, count=int(est["count"]), what=est["what"], bytes=float(est["bytes"]) + outputs,
                  steps=est.get("steps"), seconds=est.get("seconds"), lengths=dict(est.get("lengths", {})))


def check(scene: scenes.Scene, method: str, numerics: dict | None = None) -> Demand:
    """:func:`estimate`, refused with :class:`scenes.limits.ResourceError` above the caps."""
    demand = estimate(scene, method, numerics)
    check_demand(scene, demand)
    return demand


def load(name_or_path, overrides, method: str, numerics: dict | None = None) -> scenes.Scene:
    """``scenes.load`` with every method section's keys checked (:func:`comparisons.sections.check`)
    and :func:`check` run on the validated scene, both before its lattice is built."""
    def precheck(scene):
        sections.check(scene, method)
        check(scene, method, numerics)
    return scenes.load(name_or_path, overrides, precheck=precheck)


def estimator(method: str):
    """The estimate function of a method: built in below, or ``<package>.numerics.estimate``."""
    if method in BUILT_IN:
        return BUILT_IN[method]
    module = importlib.import_module(f"{package_of(method)}.numerics")
    fn = getattr(module, "estimate", None)
    if fn is None:
        raise NotImplementedError(f"{package_of(method)}.numerics has no estimate(scene, numerics); "
                                  "see comparisons.budget")
    return fn


# -- the methods' estimates --------------------------------------------------------------------

def sph_estimate(scene: scenes.Scene, numerics: dict) -> dict:
    """SPH: one particle per lattice site; the step of Eq. 29 at rest (the sound speed only grows
    under compression, so this is the longest step the run takes and the fewest steps)."""
    import analytic
    from sph.numerics import SPHNumerics
    from sph.solver import PARALLEL_MIN_PARTICLES
    num = SPHNumerics.from_scene(scene, numerics)
    ice = scene.ice
    if ice.floes or ice.region_kind == "rectangle":
        n = ice.site_count()
    else:
        n = min(ice.site_count(), int(math.ceil(ice.area() / ice.spacing**2)))
    # Pairs per particle grow with the square of the kernel's reach (3 h at the default 3, 1).
    reach = max(1.0, (num.cutoff * num.h / (3.0 * num.delta)) ** 2)
    c0 = analytic.sound_speed(num.rho_0, num.gamma, num.rho_max, num.rho_0)
    if num.dt_mode == "fixed":
        dt = num.dt_fixed
    else:
        dt = analytic.cfl_step(num.C if num.dt_mode == "cfl" else num.auto_C_max, num.h, c0)
    steps = math.ceil(scene.time.t_end / dt)
    rate = SPH_SECONDS_PER_PARTICLE_STEP[1 if n < PARALLEL_MIN_PARTICLES or num.threads == 1 else "all"]
    return {"count": n, "what": "particles", "bytes": n * SPH_BYTES_PER_PARTICLE * reach,
            "steps": float(steps), "seconds": steps * n * rate * reach,
            "lengths": {"ice.spacing": ice.spacing}}


def _floes(scene: scenes.Scene, max_fill: float) -> tuple[int, dict]:
    """The floe count the packing will be asked for, and the lengths that set it."""
    ice = scene.ice
    if ice.floes:
        return len(ice.floes), {}
    from dem.floes import floe_count
    d_min, d_max = ice.floe_diameter
    n = floe_count(min(ice.concentration, max_fill), ice.area(), d_min, d_max)
    return max(n, 1), {"ice.floe_diameter": (d_min, d_max)}


def _lightest_mass(scene: scenes.Scene) -> float:
    """Mass of the lightest floe the field can hold, kg: the smallest diameter."""
    ice = scene.ice
    d = min((f.diameter for f in ice.floes), default=ice.floe_diameter[0])
    return scene.physics.rho * scene.physics.h_ice * math.pi * d * d / 4.0


def dem_estimate(scene: scenes.Scene, numerics: dict) -> dict:
    """DEM: the floes, their contact slots and the coast particles; the automatic step is
    ``dt_fraction`` times the unloading contact period of two of the lightest floes, as
    :class:`dem.Simulation` sets it."""
    from dem.numerics import DEMNumerics
    num = DEMNumerics.from_scene(scene, numerics)
    n, lengths = _floes(scene, num.max_fill)
    n_coast = 0
    coast_bytes = 0.0
    if scene.coast is not None:
        period = scene.domain.periodic_y
        n_coast = int(math.ceil((period or scene.coast.geometry.length) / num.coast_particle_spacing))
        coast_bytes = n_coast * (COAST_BYTES_PERIODIC if period else COAST_BYTES_OPEN)
        for key in ("coast_particle_spacing", "coast_particle_diameter"):
            if key in numerics:  # the defaults follow the floe sizes
                lengths[f"dem.{key}"] = getattr(num, key)
    if num.dt_mode == "auto":
        m = _lightest_mass(scene)
        m_red = m / 2.0 if n >= 2 else m
        dt = num.dt_fraction * 2.0 * math.pi * math.sqrt(m_red / num.K2)
    else:
        dt = num.dt_fixed
    steps = math.ceil(scene.time.t_end / dt)
    seconds = steps * n * DEM_SECONDS_PER_FLOE_STEP + (0.0 if scene.ice.floes else n * DEM_PACKING_SECONDS_PER_FLOE)
    return {"count": n, "what": "floes", "bytes": n * DEM_BYTES_PER_FLOE + coast_bytes,
            "steps": float(steps), "seconds": seconds, "lengths": lengths}


def pymunk_estimate(scene: scenes.Scene, numerics: dict) -> dict:
    """pymunk: one body per floe and periodic copy (a periodic strip runs as several copies)."""
    from dem.numerics import PymunkNumerics
    num = PymunkNumerics.from_scene(scene, numerics)
    n, lengths = _floes(scene, num.max_fill)
    copies = num.periodic_copies if scene.domain.periodic_y else 1
    bodies = n * copies
    steps = math.ceil(scene.time.t_end / num.dt)
    seconds = steps * bodies * PYMUNK_SECONDS_PER_BODY_STEP + (0.0 if scene.ice.floes else n * DEM_PACKING_SECONDS_PER_FLOE)
    return {"count": bodies, "what": "bodies", "bytes": bodies * PYMUNK_BYTES_PER_BODY,
            "steps": float(steps), "seconds": seconds, "lengths": lengths, "recorded": n}


BUILT_IN = {"sph": sph_estimate, "dem": dem_estimate, "pymunk": pymunk_estimate}
