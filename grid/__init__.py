"""An Eulerian finite-difference viscous-plastic model of the same broken ice: the method the
paper argues against (Sections 6.1, 6.2, 7), with the SPH's physics exactly.

``Simulation(scene, numerics)`` runs a scene on an Arakawa C grid with a fully implicit step;
see ``grid.implicit`` for the step, ``grid.numerics`` for the choices, docs/grid.md for what
they measure.
"""

# imported so that the cache refresh sees their compiled functions
from . import elliptical, kernels, mevp, momentum  # noqa: F401
from .jit import refresh_stale_caches
from .numerics import GridNumerics
from .solver import Simulation
from .solver_elliptical import EllipticalSimulation

Simulation.elliptical_class = EllipticalSimulation

refresh_stale_caches(__name__)

__all__ = ["GridNumerics", "Simulation"]
