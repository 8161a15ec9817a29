"""Compiled probes of the machine for the roofline (``comparisons.bench.roofline``): the memory
bandwidth (a STREAM triad), the peak rate of multiply-adds, and the cost of the pair passes'
gathered loads alone, through the same neighbour lists.

Compiled with the same options as the SPH pair loops (``sph.jit``): reassociation and contraction
allowed, so LLVM vectorises them the same way and as wide; no I/O here."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sph.jit import prefer_512_bit_vectors
from sph.kernels import _velocity_gradient_term
from sph.stepping import N_CHUNKS, chunk

_FAST = {"reassoc", "contract"}


@njit(parallel=True, fastmath=_FAST, cache=True, nogil=True)
def triad(a, b, c, s):
    """STREAM's triad, ``a = b + s c``: 24 bytes moved per element by STREAM's count (two loads,
    one store; the cache line that the store allocates is not counted, as STREAM does not)."""
    for i in prange(a.shape[0]):
        a[i] = b[i] + s * c[i]


@njit(parallel=True, fastmath=_FAST, cache=True, nogil=True)
def multiply_adds(y, a, b, reps):
    """``reps`` rounds of eight dependent multiply-adds on every element of ``y`` (small enough to
    stay in the first-level cache): ``16 * reps * y.size`` floating-point operations. The elements
    are independent chains, so out-of-order execution overlaps them and the FMA units, not their
    latency, set the pace. One row of ``y`` per thread."""
    n = y.shape[1]
    for t in prange(y.shape[0]):
        for _ in range(reps):
            for i in range(n):
                v = y[t, i]
                v = v * a + b
                v = v * a + b
                v = v * a + b
                v = v * a + b
                v = v * a + b
                v = v * a + b
                v = v * a + b
                v = v * a + b
                y[t, i] = v


@njit(parallel=True, fastmath=_FAST, cache=True, nogil=True)
def gathered_loads_store(f0, f1, f2, f3, f4, nl_start, nl, nl_g, out):
    """The strain-rate pass's memory access and nothing more: per particle, over its neighbour
    list, the five fields it gathers (``x, y, u, v, vol``) summed, and one store per list entry
    (pass 1 stores the kernel gradient factor). Four additions per entry are all the arithmetic."""
    for i in prange(out.shape[0]):
        s = 0.0
        for k in range(nl_start[i], nl_start[i + 1]):
            j = nl[k]
            t = f0[j] + f1[j] + f2[j] + f3[j] + f4[j]
            nl_g[k] = t
            s += t
        out[i] = s


@njit(parallel=True, fastmath=_FAST, cache=True, nogil=True)
def gathered_loads_read(f0, f1, f2, f3, f4, nl_start, nl, nl_g, out):
    """The force pass's memory access and nothing more: the five fields it gathers (``x, y`` and
    the three stresses) and one contiguous load of ``nl_g`` per list entry, summed."""
    for i in prange(out.shape[0]):
        s = 0.0
        for k in range(nl_start[i], nl_start[i + 1]):
            j = nl[k]
            s += (f0[j] + f1[j] + f2[j] + f3[j] + f4[j]) * nl_g[k]
        out[i] = s


@njit(parallel=True, fastmath=_FAST, cache=True, nogil=True)
def strain_loop_in_order(visit, x, y, u, v, vol, nl_start, nl, nl_g, prm, out):
    """The strain-rate pass's pair loop (``sph.kernels.strain_pass`` without its per-particle
    stress), visiting the particles of each of the pass's chunks in the order ``visit``: the same
    work per particle whatever the order, so the same bits; only the caches see a difference.
    Sums into the rows of ``out``."""
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    for c in prange(nchunk):
        prefer_512_bit_vectors()
        lo, hi = chunk(c, nchunk, n)
        for m in range(lo, hi):
            i = visit[m]
            xi = x[i]
            yi = y[i]
            ui = u[i]
            vi = v[i]
            dudx = 0.0
            dudy = 0.0
            dvdx = 0.0
            dvdy = 0.0
            for k in range(nl_start[i], nl_start[i + 1]):
                j = nl[k]
                a, b, cc, d, nl_g[k] = _velocity_gradient_term(xi - x[j], yi - y[j], u[j] - ui, v[j] - vi, vol[j], prm)
                dudx += a
                dudy += b
                dvdx += cc
                dvdy += d
            out[0, i] = dudx
            out[1, i] = dudy
            out[2, i] = dvdx
            out[3, i] = dvdy


@njit(parallel=True, fastmath=_FAST, cache=True, nogil=True)
def compact_within(x, y, nl_start, nl, reach2, out, count):
    """Each particle's list entries closer than ``sqrt(reach2)`` at the current positions, copied
    in order to the front of its run in ``out`` (the same starts), their number to ``count``: the
    per-step compaction a list without the skin's entries would need."""
    for i in prange(x.shape[0]):
        xi = x[i]
        yi = y[i]
        lo = np.int64(nl_start[i])
        m = lo
        for k in range(lo, np.int64(nl_start[i + 1])):
            j = nl[k]
            dx = xi - x[j]
            dy = yi - y[j]
            if dx * dx + dy * dy < reach2 and j != i:
                out[m] = j
                m += 1
        count[i] = m - lo
