"""The methods a scene may name: the one list of them.

A scene file carries one section of numerics per method (``[sph]``, ``[dem]``, ...), so the
scene format is where the list of methods starts. Each entry names where the method's
``Simulation`` lives as ``"package.module:Class"``; scenes/ imports none of them (the methods
import scenes/, never the other way), it only names them. ``comparisons.methods`` imports the
class when a run needs it. A new method is registered here, and from then on the scene format
accepts its section and the conformance test (tests/comparisons/test_method_contract.py) runs it.
"""

from __future__ import annotations

#: method name (as on the command line and as a scene section) -> "module:Class"
METHODS: dict[str, str] = {
    "sph": "sph:Simulation",
    "dem": "dem:Simulation",
    "pymunk": "dem.rigid:PymunkSimulation",
    "grid": "grid:Simulation",
}

#: the scene sections of method numerics, in the order above
METHOD_SECTIONS: tuple[str, ...] = tuple(METHODS)
