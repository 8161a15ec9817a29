"""Cases shared by the corner-coast figures (Figs. 10-12 and ours)."""

from __future__ import annotations

import numpy as np

from .common import CORNER, case


def sph(quick: bool, C: float = 0.1, corners: str = "rounded"):
    extra = {} if corners == "rounded" else {"coast__corners": corners}
    return case(CORNER, "sph", quick=quick, sph__C=C, **extra)


def dem(quick: bool):
    return case(CORNER, "dem", quick=quick)


def pymunk(quick: bool):
    return case(CORNER, "pymunk", quick=quick)


def nearest_output(result, t: float) -> int:
    return int(np.argmin(np.abs(result.t - t)))
