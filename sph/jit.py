"""Numba options, in one place.

Pair loops use ``FASTMATH`` (reassociation only) so LLVM can vectorise their reductions; the
results are still deterministic for a given build and independent of the thread count,
because each particle's sums run on one thread in a fixed neighbour order. The flags allow
neither ``nnan`` nor ``ninf``, so the NaN and overflow checks fused into the closing loop of a
step cannot be optimised away.

Contraction into FMAs (``contract``) is allowed only in the strain-rate pass
(``FASTMATH_FMA``). Where it was also allowed in the closing pass, a process that compiled the
kernels gave a few accelerations an ulp away from a process that loaded them from the cache:
numba links a freshly compiled callee's IR into the time loop and optimises it again there,
which fuses other multiply-adds, while a cached callee is linked as finished code. The chaos of
the straight coast amplified that to a visible difference of v_mean between a fresh clone and a
warm cache. Without contraction there the two agree bit for bit (test
``test_freshly_compiled_and_cached_kernels_give_the_same_bits``); the strain pass, whose exp
polynomial gains most from FMAs, gives the same bits either way.

The pair loops call ``prefer_512_bit_vectors()`` first thing in their prange bodies. LLVM's
tuning for some AVX-512 CPUs prefers 256-bit vectors, so the pair loops were vectorised 4 doubles
wide although the cores run 8-wide AVX-512. The hint sets LLVM's per-function attribute
``"prefer-vector-width"="512"`` on the function that holds the loop (numba's parfor body), the
equivalent of gcc's ``-mprefer-vector-width=512`` for those functions alone; the strain-rate pass
gains most, the force pass (gather-bound) little (docs/performance.md has the timings). The
setting is in the compiled code of these functions, not in the process:
``NUMBA_CPU_FEATURES=...,-prefer-256-bit`` gives the same vectors but numba reads it once per
process when the first function compiles, so results would depend on what compiled first. On a
CPU without AVX-512 the hint does nothing.
"""

from __future__ import annotations

from numba import njit, types
from numba.extending import intrinsic

FASTMATH = {"reassoc"}
#: the strain-rate pass may also contract multiply-adds into FMAs (its exp polynomial runs faster);
#: elsewhere contraction is off, see the module docstring
FASTMATH_FMA = {"reassoc", "contract"}

#: scalar helpers inlined into the loops
inline = njit(inline="always", cache=True, fastmath=FASTMATH, nogil=True)
#: scalar helpers that must keep IEEE semantics (NaN tests)
strict_inline = njit(inline="always", cache=True, nogil=True)
#: serial kernels
serial = njit(cache=True, nogil=True)
#: particle-parallel pair loops
parallel = njit(parallel=True, cache=True, fastmath=FASTMATH, nogil=True)
#: the strain-rate pass
parallel_fma = njit(parallel=True, cache=True, fastmath=FASTMATH_FMA, nogil=True)
#: parallel loops with IEEE semantics
parallel_strict = njit(parallel=True, cache=True, nogil=True)


@intrinsic
def prefer_512_bit_vectors(typingctx):
    """Let LLVM vectorise the calling function 512 bits wide (see the module docstring)."""

    def codegen(context, builder, signature, args):
        # llvmlite's FunctionAttributes accepts only the attributes it knows by name; string
        # attributes are written out as given.
        set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        return context.get_dummy_value()

    return types.none(), codegen


def refresh_stale_caches(package: str) -> None:
    """Flush the on-disk numba caches of a package when any of its source files changed.

    numba's cache notices edits to the file that defines a jitted function, not to the jitted
    helpers it calls or inlines from other files: after an edit of ``sph/eos.py`` the cached
    ``sph/kernels.py`` loops would still run the old equation of state. A digest of all the
    package's sources is kept beside the cache; when it differs, every cached function of the
    package is recompiled.
    """
    import hashlib
    import sys
    from pathlib import Path

    from numba.core.registry import CPUDispatcher

    root = Path(sys.modules[package].__file__).parent
    digest = hashlib.sha256()
    for f in sorted(root.glob("*.py")):
        digest.update(f.name.encode())
        digest.update(f.read_bytes())
    dispatchers = []
    for name, module in list(sys.modules.items()):
        if name == package or name.startswith(package + "."):
            dispatchers += [
                v for v in vars(module).values() if isinstance(v, CPUDispatcher) and hasattr(v._cache, "cache_path")
            ]
    if not dispatchers:
        return
    stamp = Path(dispatchers[0]._cache.cache_path) / f"{package}.sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for d in dispatchers:
            d._cache.flush()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only cache: numba itself will then not cache either
        pass
