"""Numba options for every DEM kernel, in one place.

``cache=True`` keeps compiled kernels between runs. Numba's cache is invalidated only when the
file holding a jitted function changes, not when a jitted function it calls from another file
does; so every kernel that the time loop calls lives in :mod:`dem.contacts`, and the packing
kernels in :mod:`dem.packing` are self-contained. ``error_model="numpy"`` makes a division by
zero give inf or NaN (caught by the instability checks) instead of raising inside the loop.
"""

JIT = dict(cache=True, nogil=True, error_model="numpy")
