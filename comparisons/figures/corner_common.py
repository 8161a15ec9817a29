"""Cases shared by the corner-coast figures (Figs. 10-12 and ours)."""

from __future__ import annotations

import numpy as np

from .common import CORNER, QUICK, case


def sph(quick: bool, C: float = 0.1, corners: str = "rounded"):
    extra = {} if corners == "rounded" else {"coast__corners": corners}
    return case(CORNER, "sph", quick=quick, sph__C=C, **extra)


#: the implicit stress's Courant number for the corner figures (steps of about 430 s; C = 0.5, 1
#: and 2 give the same jammed state to 3 digits, docs/corner_coast.md)
IMPLICIT_C = 2.0


def sph_implicit(quick: bool, C: float = IMPLICIT_C):
    return case(CORNER, "sph", quick=quick, sph__C=C, sph__stress="implicit")


def dem(quick: bool):
    return case(CORNER, "dem", quick=quick)


def pymunk(quick: bool):
    return case(CORNER, "pymunk", quick=quick)


def nearest_output(result, t: float) -> int:
    return int(np.argmin(np.abs(result.t - t)))


def sph_and_dem(quick: bool):
    """The cases of a figure that sets SPH beside the DEM on the corner coast."""
    return [sph(quick), dem(quick)]


#: the grid's cell sizes for the corner figures, in units of the scene's spacing Delta
GRID_DX_FACTORS = (1.0, 2.0)


def grid(quick: bool, advection: str = "mc", dx_factor: float = 1.0):
    """A grid run of the corner coast: ``dx = dx_factor * Delta`` (Delta = 7.1 km, 14.2 km quick)."""
    spacing = QUICK[CORNER]["ice.spacing"] if quick else 7100.0
    extra = {} if advection == "mc" else {"grid__advection": advection}
    if dx_factor != 1.0:
        extra["grid__dx"] = dx_factor * spacing
    return case(CORNER, "grid", quick=quick, **extra)
