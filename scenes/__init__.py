"""Problem definitions shared by every method: physical parameters, wind, coasts, the initial
ice field, times, probes and boxes (where the ice's motion is reported), read from TOML scene files and validated.

>>> import scenes
>>> scene = scenes.load("straight_coast", overrides=["time.t_end=57600"])
>>> scene.physics.rho, scene.wind.speed
(910.0, 9.3)
"""

from .coast import Coast, CoastGeometry, CoastSet
from .drift import free_drift_velocity
from .errors import SceneError
from .files import apply_overrides, available, load, parse_override, read_table
from .ice import Floe, IceField
from .limits import Demand, ResourceError, RunLimits
from .markers import Box, Gate, Probe
from .ocean import Ocean
from .params import PhysicalParams, Wind, wind_drag
from .rheology import Rheology
from .scene import Domain, Scene, TimeSpec

__all__ = [
    "Box",
    "Coast",
    "CoastGeometry",
    "CoastSet",
    "Demand",
    "Domain",
    "Floe",
    "Gate",
    "IceField",
    "Ocean",
    "PhysicalParams",
    "Probe",
    "ResourceError",
    "Rheology",
    "RunLimits",
    "Scene",
    "SceneError",
    "TimeSpec",
    "Wind",
    "apply_overrides",
    "available",
    "free_drift_velocity",
    "load",
    "parse_override",
    "read_table",
    "wind_drag",
]
