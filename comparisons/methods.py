"""The methods the harness can run, and the one interface each of them offers.

The list of methods is :data:`scenes.methods.METHODS` (the scene format names the method
sections, so the list lives at the bottom); this module turns a name into its class and says,
as :class:`Simulation`, what every class must offer. tests/comparisons/test_method_contract.py
checks every registered method against it.

Methods never import each other or this package; the registry imports them lazily so a
method's import cost is paid only when it runs.
"""

from __future__ import annotations

import importlib
from typing import Any, ClassVar, Protocol

import numpy as np

import scenes
from scenes.methods import METHODS


class Simulation(Protocol):
    """A method: a class built as ``Simulation(scene, numerics)`` where ``numerics`` is the
    method's section of the scene (``scene.numerics("sph")``) with overrides applied; the class
    validates it (raising :class:`scenes.SceneError` naming the field) and offers what follows.
    """

    method: ClassVar[str]
    """Its name, as on the command line."""
    params: dict
    """The resolved numerics (defaults filled in), JSON-able. Written to ``params.json``."""
    n: int
    """Number of moving particles or floes (or cells)."""
    t: float
    """Simulated time so far, s."""
    steps: int
    """Steps taken so far."""
    status: str
    """``"ok"``, or ``"unstable"``."""
    reason: str
    """Empty while ``"ok"``; when unstable, names the step, time, dt and what blew up."""

    def __init__(self, scene: scenes.Scene, numerics: dict | None = None) -> None: ...

    def advance(self, t_target: float, max_steps: int) -> bool:
        """Run compiled steps until ``t == t_target`` exactly (the last step is shortened to
        land on it), ``max_steps`` more steps were taken, or the run went unstable. Returns
        whether ``t_target`` was reached. How the steps are grouped into calls never changes
        the result."""
        ...

    def fields(self) -> dict[str, np.ndarray]:
        """Per-particle arrays in the initial particle order: at least ``x, y, u, v`` (m,
        m s^-1) and ``area`` (m^2 of sea the particle stands for); ``rho`` (kg m^-3) and ``p``
        (Pa) when the method has them; ``r`` (m) and ``omega`` (s^-1) for floes; ``mass`` (kg)
        for grid cells, which hold different amounts of ice (the cells are the particles, zero
        where no ice is; :func:`comparisons.results.is_grid` reads a result by this field)."""
        ...

    def state(self) -> dict[str, Any]:
        """Everything needed to continue bit for bit (numpy arrays and scalars)."""
        ...

    def restore(self, state: dict[str, Any]) -> None:
        """Continue from a :meth:`state`: the run then ends bit for bit where an uninterrupted
        one does."""
        ...

    def diagnostics(self) -> dict:
        """Scalar statistics of the run so far (JSON-able): for example ``dt_min_s``,
        ``rho_max_seen``, ``max_overlap_ratio``, ``min_coast_gap_m``."""
        ...

    @staticmethod
    def estimate(scene: scenes.Scene, numerics: dict) -> dict:
        """What a run will ask of the machine, from the resolved scene alone (nothing built):
        ``count`` (int) and ``what`` (plural: "particles", "floes", "cells"), ``bytes`` (peak
        memory of the method's own arrays, B), ``steps`` and ``seconds`` (float or None when
        the method cannot tell), ``lengths`` (the scene or numerics lengths that set ``count``,
        m) and optionally ``recorded`` and ``fields`` (items and fields recorded at each
        output). Raises :class:`scenes.SceneError` for invalid numerics, as the constructor
        does. :mod:`comparisons.budget` adds the recorded outputs and checks the caps."""
        ...


def _entry(method: str) -> tuple[str, str]:
    module, _, cls = METHODS[method].partition(":")
    return module, cls


def simulation_class(method: str) -> type[Simulation]:
    """The Simulation class of a method name."""
    module, cls = _entry(method)
    # Deliberately imported here, not at the top: a method's import (numba, pymunk) is paid
    # only by the runs that use it.
    return getattr(importlib.import_module(module), cls)


def package_of(method: str) -> str:
    """Top-level package holding a method's code (used for the code version in cache keys)."""
    return _entry(method)[0].split(".")[0]
