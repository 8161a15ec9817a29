"""Closed-form results: the straight-coast solution (Eqs. 39, 41), free drift (Eqs. 4-5
without stress) and the stability limits of the explicit scheme (Eqs. 29-30, 33-34)."""

from .free_drift import free_drift_velocity, momentum_residual, spin_up_time
from .stability import cfl_step, density_for_pressure, sound_speed, viscous_step, viscous_step_eq34
from .straight_coast import StraightCoastSolution, along_coast_speed, pressure_gradient, residuals, solve

__all__ = [
    "StraightCoastSolution",
    "along_coast_speed",
    "cfl_step",
    "density_for_pressure",
    "free_drift_velocity",
    "momentum_residual",
    "pressure_gradient",
    "residuals",
    "solve",
    "sound_speed",
    "spin_up_time",
    "viscous_step",
    "viscous_step_eq34",
]
