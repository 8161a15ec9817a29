"""Smoothed Particle Hydrodynamics with a Mohr-Coulomb viscous-plastic rheology and
frictional coast walls (Gutfraind & Savage 1997, Sections 3-4).

``Simulation(scene, numerics)`` runs a scene; see ``sph.kernels`` for the step,
``sph.numerics`` for the choices the paper leaves open.
"""

from .jit import refresh_stale_caches
from .numerics import SPHNumerics
from .solver import Simulation

refresh_stale_caches(__name__)

__all__ = ["SPHNumerics", "Simulation"]
