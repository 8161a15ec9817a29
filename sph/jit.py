"""Numba options, in one place.

Pair loops use ``FASTMATH`` (reassociation and contraction only) so LLVM can vectorise their
reductions; the results are still deterministic for a given build and independent of the
thread count, because each particle's sums run on one thread in a fixed neighbour order.
The flags allow neither ``nnan`` nor ``ninf``, so the NaN and overflow checks fused into the
closing loop of a step cannot be optimised away.
"""

from __future__ import annotations

from numba import njit

FASTMATH = {"reassoc", "contract"}

#: scalar helpers inlined into the loops
inline = njit(inline="always", cache=True, fastmath=FASTMATH, nogil=True)
#: scalar helpers that must keep IEEE semantics (NaN tests)
strict_inline = njit(inline="always", cache=True, nogil=True)
#: serial kernels
serial = njit(cache=True, nogil=True)
#: particle-parallel pair loops
parallel = njit(parallel=True, cache=True, fastmath=FASTMATH, nogil=True)
#: parallel loops with IEEE semantics
parallel_strict = njit(parallel=True, cache=True, nogil=True)
