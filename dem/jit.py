"""Numba options for every DEM kernel, in one place, and the refresh of stale caches.

``cache=True`` keeps compiled kernels between runs. ``error_model="numpy"`` makes a division by
zero give inf or NaN (caught by the instability checks) instead of raising inside the loop. No
fastmath: every kernel keeps IEEE semantics, so results are the same bits compiled fresh or
loaded from the cache.

numba's on-disk cache notices edits to the file that defines a jitted function, not to the
jitted helpers it calls from other files (the contact laws of ``dem/contacts.py`` called from the
time loop of ``dem/kernels.py``), so :func:`refresh_stale_caches` flushes the package's cache
when any of its sources changed (the same rule as ``sph/jit.py`` and ``grid/jit.py``; methods
share no code, so it is written here again).
"""

from __future__ import annotations

JIT = dict(cache=True, nogil=True, error_model="numpy")


def refresh_stale_caches(package: str) -> None:
    """Flush the on-disk numba caches of ``package`` when any of its source files changed.

    A digest of all the package's sources is kept beside the cache; when it differs, every
    cached function of the package's loaded modules is recompiled. Call it once all the
    package's kernel modules are imported.
    """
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
