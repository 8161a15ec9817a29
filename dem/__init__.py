"""Discrete floes: the DEM of Gutfraind & Savage (1997), Section 5, and a pymunk baseline.

``dem.Simulation`` (method "dem"): disks with latching-spring normal contacts and
incrementally slipping friction (Walton & Braun 1986), fixed coast particles, wind, water
drag, Coriolis and a water-drag torque; kernels in :mod:`dem.contacts`.
``dem.rigid.PymunkSimulation`` (method "pymunk"): the same floes as rigid pymunk circles with
impulse-based hard contacts. Both read only ``scenes`` (never another method).

Imports are lazy so that ``import dem`` stays cheap and pymunk is loaded only when used.
"""

__all__ = ["Simulation", "PymunkSimulation", "DEMNumerics", "PymunkNumerics"]


def __getattr__(name):
    if name == "Simulation":
        from .solver import Simulation
        return Simulation
    if name == "PymunkSimulation":
        from .rigid import PymunkSimulation
        return PymunkSimulation
    if name in ("DEMNumerics", "PymunkNumerics"):
        from . import numerics
        return getattr(numerics, name)
    raise AttributeError(f"module 'dem' has no attribute {name!r}")
