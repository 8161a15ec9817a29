"""Numba options for the grid kernels, in one place.

Every kernel keeps IEEE semantics (no fastmath): without reassociation the results are the same
bits compiled fresh or loaded from the cache. The kernels are serial (the Picard assembly loops
are a small part of a step, the sparse LU factorisation is most of it) but for the elliptical
mEVP iteration (``grid.mevp.solve``, ``parallel``), which is all of its step: its loops over rows
of cells run on numba's threads, each entry written by its own row and nothing summed across
rows, so its bits do not depend on the thread count either (tests/grid/test_mevp.py).
``error_model="numpy"`` lets a division by zero give inf or NaN, which the checks of a step
catch, instead of raising inside a loop.

numba's on-disk cache notices edits to the file that defines a jitted function, not to the
jitted helpers it inlines from other files (``grid/eos.py``, ``grid/rheology.py``, ...), so
:func:`refresh_stale_caches` flushes the package's cache when any of its sources changed (the
same rule as ``sph/jit.py``; methods share no code, so it is written here again).
"""

from __future__ import annotations

from numba import njit

#: scalar helpers inlined into the kernels
inline = njit(inline="always", cache=True, nogil=True, error_model="numpy")
#: serial kernels
kernel = njit(cache=True, nogil=True, error_model="numpy")
#: kernels whose loops over rows of cells run on threads (``numba.prange``), with IEEE semantics as
#: the serial ones: each entry is written by one row's body, from arrays no other row writes in
#: that loop, and nothing is summed across rows, so the bits do not depend on the thread count
parallel = njit(parallel=True, cache=True, nogil=True, error_model="numpy")


def refresh_stale_caches(package: str) -> None:
    """Flush the on-disk numba caches of ``package`` when any of its source files changed."""
    import hashlib
    import sys
    from pathlib import Path

    from numba.core.registry import CPUDispatcher

    root = Path(sys.modules[package].__file__).parent
    digest = hashlib.sha256()
    for f in sorted(root.glob("*.py")):
        digest.update(f.name.encode() + f.read_bytes())
    found = [
        v
        for name, m in list(sys.modules.items())
        if name == package or name.startswith(package + ".")
        for v in vars(m).values()
        if isinstance(v, CPUDispatcher) and hasattr(v._cache, "cache_path")
    ]
    if not found:
        return
    stamp = Path(found[0]._cache.cache_path) / f"{package}.sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for d in found:
            d._cache.flush()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only cache: numba itself will then not cache either
        pass
