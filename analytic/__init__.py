"""Closed-form results: the straight-coast solution (Eqs. 39, 41), free drift (Eqs. 4-5
without stress) and the stability limits of the explicit scheme (Eqs. 29-30, 33-34); for the
sea-ice field's laws (docs/rheology.md), the elliptical rheology's closed forms (the free-edge
strengths, the one-cell channel, the straight coast) and free drift with quadratic drag."""

from .elliptical import (
    ChannelParams,
    EllipticalCoastSolution,
    channel_speed,
    channel_threshold_wind,
    straight_coast_elliptical,
    uniaxial_compressive_strength,
    uniaxial_tensile_strength,
)
from .free_drift import free_drift_velocity, momentum_residual, spin_up_time
from .quadratic_drag import quadratic_free_drift_velocity, quadratic_momentum_residual
from .stability import cfl_step, density_for_pressure, sound_speed, viscous_step, viscous_step_eq34
from .straight_coast import StraightCoastSolution, along_coast_speed, pressure_gradient, residuals, solve

__all__ = [
    "ChannelParams",
    "EllipticalCoastSolution",
    "channel_speed",
    "channel_threshold_wind",
    "quadratic_free_drift_velocity",
    "quadratic_momentum_residual",
    "straight_coast_elliptical",
    "uniaxial_compressive_strength",
    "uniaxial_tensile_strength",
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
