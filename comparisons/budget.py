"""What a run will ask of the machine, estimated before anything is built.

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

Each method's class offers it as the static method ``estimate`` (the method contract,
:class:`comparisons.methods.Simulation`), written beside its numerics (``sph.numerics.estimate``,
``dem.numerics.estimate`` and ``pymunk_estimate``, ``grid.numerics.estimate``); this module only
dispatches and adds the recorded outputs. The per-item figures there are measurements on the
2-core development machine (docs/performance.md); they are estimates, meant to tell a run of
minutes from one of days and megabytes from terabytes, not to predict a run to 10 %.
"""

from __future__ import annotations

import scenes
from scenes.limits import Demand
from scenes.limits import check as check_demand

from . import sections
from .methods import simulation_class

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
    return Demand(
        who=method,
        count=int(est["count"]),
        what=est["what"],
        bytes=float(est["bytes"]) + outputs,
        steps=est.get("steps"),
        seconds=est.get("seconds"),
        lengths=dict(est.get("lengths", {})),
    )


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
    """The estimate function of a method: its class's ``estimate(scene, numerics)``."""
    return simulation_class(method).estimate
