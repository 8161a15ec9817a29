"""Discrete floes: the DEM of Gutfraind & Savage (1997), Section 5, and a pymunk baseline.

``dem.Simulation`` (method "dem"): disks with latching-spring normal contacts and
incrementally slipping friction (Walton & Braun 1986), fixed coast particles, wind, water
drag, Coriolis and a water-drag torque. Its rooms: :mod:`dem.numerics` (the ``[dem]`` and
``[pymunk]`` sections and the cost estimates), :mod:`dem.floes` and :mod:`dem.packing` (the
floe field), :mod:`dem.contacts` (contact laws), :mod:`dem.forcing` (external forces),
:mod:`dem.neighbours` (cell and Verlet lists), :mod:`dem.kernels` (the compiled time loop),
:mod:`dem.solver` (the class) and :mod:`dem.jit` (numba options, the cache refresh).
``dem.rigid.PymunkSimulation`` (method "pymunk"): the same floes as rigid pymunk circles with
impulse-based hard contacts; pymunk is imported only when one is built. Both read only
``scenes`` (never another method).
"""

from . import kernels, packing  # noqa: F401  (so the cache refresh sees every compiled function)
from .jit import refresh_stale_caches
from .numerics import DEMNumerics, PymunkNumerics
from .rigid import PymunkSimulation
from .solver import Simulation

refresh_stale_caches(__name__)

__all__ = ["Simulation", "PymunkSimulation", "DEMNumerics", "PymunkNumerics"]
