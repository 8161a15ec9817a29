"""The roofline of the SPH pair passes on this machine (``broken-ice bench``, part ``roofline``).

Three ceilings, each measured here, and where each pass sits under them:

- **compute**: the peak rate of multiply-adds on one core (``roofline_kernels.multiply_adds``,
  eight dependent FMAs per element over independent elements in the first-level cache), divided by
  the floating-point operations per real pair that the compiled pass executes;
- **memory**: STREAM's triad on one core (``roofline_kernels.triad``, 3 arrays of 256 MB), divided
  by the bytes a pass must move to and from memory per real pair: every array it reads once, every
  array it writes twice (the store allocates the line first), its neighbour list included;
- **gathers**: the passes' memory access alone (``roofline_kernels.gathered_loads_store`` and
  ``_read``): the five fields each pass gathers through the same lists, and the one store (pass 1)
  or load (pass 2) of the list's kernel factor per entry, on the same particles, one core; the
  faster of the two probes is the ceiling of every pass.

The operations per pair are counted from the machine code, not from the source: the pass is
compiled afresh (numba will not show the code of a cached function), its innermost loops that
gather are found in the assembly, and their vector instructions counted, lanes times one operation
(an FMA two; comparisons, conversions and the mask are not counted), divided by the list entries
one trip of the loop covers. The open-domain loop is the one without the byte load of the periodic
image; the bench's patch is open. Times the list entries per real pair. What runs once per
particle (the yield test, the stress, the horizontal sums of the vector accumulators) is not in
these counts; the gap between a pass and the gather ceiling is mostly that.
"""

from __future__ import annotations

import math
import re
import time
import warnings
from functools import partial

import numba
import numpy as np

from sph import kernels, stepping

from . import roofline_kernels as rk
from .timing import all_threads, best_time, set_threads

#: elements of each triad array: 256 MB, far beyond any cache
TRIAD_N = 1 << 25
#: elements per thread of the multiply-add probe: 2 kB, in the first-level cache
FMA_N = 256

#: vector registers' lanes of float64
_LANES = {"zmm": 8, "ymm": 4, "xmm": 2}
#: operations per lane of the counted instructions; packed forms only (the loops are vectorised)
_FLOPS = {
    "vfmadd": 2,
    "vfmsub": 2,
    "vfnmadd": 2,
    "vfnmsub": 2,
    "vaddpd": 1,
    "vsubpd": 1,
    "vmulpd": 1,
    "vdivpd": 1,
    "vminpd": 1,
    "vmaxpd": 1,
    "vsqrtpd": 1,
}


def cpu() -> dict:
    """What the compiler sees of this CPU: its name and the vector extensions the loops may use."""
    import llvmlite.binding as ll

    features = ll.get_host_cpu_features()
    return {
        "llvm_cpu": ll.get_host_cpu_name(),
        "avx2": bool(features.get("avx2", False)),
        "avx512f": bool(features.get("avx512f", False)),
        "fma": bool(features.get("fma", False)),
    }


def peak_flops(threads: int, reps: int = 5) -> float:
    """Floating-point operations per second of ``threads`` threads, multiply-adds only."""
    set_threads(threads)
    y = np.full((threads, FMA_N), 0.5)
    rounds = 20_000
    rk.multiply_adds(y, 0.999999, 1e-7, 1)
    t = best_time(lambda: rk.multiply_adds(y, 0.999999, 1e-7, rounds), reps)
    set_threads(all_threads())
    return 16.0 * rounds * y.size / t


def triad_bandwidth(threads: int, reps: int = 5) -> float:
    """STREAM triad bytes per second of ``threads`` threads."""
    set_threads(threads)
    a = np.zeros(TRIAD_N)
    b = np.full(TRIAD_N, 1.0)
    c = np.full(TRIAD_N, 2.0)
    rk.triad(a, b, c, 3.0)
    t = best_time(lambda: rk.triad(a, b, c, 3.0), reps)
    set_threads(all_threads())
    return 24.0 * TRIAD_N / t


def _fresh_assembly(dispatcher) -> str:
    """The assembly of ``dispatcher``'s first compiled signature, compiled anew with its options."""
    opts = {k: v for k, v in dispatcher.targetoptions.items() if k not in ("cache", "nopython")}
    sig = dispatcher.signatures[0]
    fresh = numba.njit(**opts)(dispatcher.py_func)
    fresh.compile(sig)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fresh.inspect_asm(sig)


def innermost_gather_loops(asm: str) -> list[dict]:
    """The innermost loops of ``asm`` that gather: per loop its entries per trip (the largest
    immediate added to a register, the vectorised induction step), its counted operations per trip,
    its gathers, and whether it loads the periodic image (a sign-extending byte load)."""
    lines = asm.splitlines()
    labels = {}
    for i, line in enumerate(lines):
        m = re.match(r"^(\.LBB\d+_\d+):", line)
        if m:
            labels[m.group(1)] = i
    spans = []
    for i, line in enumerate(lines):
        m = re.match(r"\s+j\w+\s+(\.LBB\d+_\d+)", line)
        if m and m.group(1) in labels and labels[m.group(1)] < i:
            spans.append((labels[m.group(1)], i))
    loops = []
    for lo, hi in spans:
        if any(lo <= a and b <= hi and (a, b) != (lo, hi) for a, b in spans):
            continue  # holds another loop
        body = lines[lo : hi + 1]
        gathers = [b for b in body if "vgather" in b]
        if not gathers:
            continue
        flops = 0
        for b in body:
            op = b.split()[0] if b.split() else ""
            for name, per_lane in _FLOPS.items():
                if op.startswith(name):
                    reg = re.findall(r"%(zmm|ymm|xmm)\d+", b)
                    flops += per_lane * _LANES[reg[-1]] if reg else 0
                    break
        steps = [int(m.group(1)) for b in body for m in [re.match(r"\s+addq\s+\$(\d+), %r\w+$", b)] if m]
        gather_bytes = sum(8 * _LANES[re.findall(r"%(zmm|ymm|xmm)\d+", b)[-1]] for b in gathers)
        loops.append(
            {
                "entries_per_trip": max(steps) if steps else 1,
                "flops_per_trip": flops,
                "gathers_per_trip": len(gathers),
                "gathered_bytes_per_trip": gather_bytes,
                "periodic": any("vpmovsxb" in b for b in body),
            }
        )
    return loops


def pass_census(dispatcher) -> dict:
    """Operations and gathered bytes per list entry of the open-domain vector loop of a pass
    (the widest of its innermost gathering loops that does not load the periodic image)."""
    found = innermost_gather_loops(_fresh_assembly(dispatcher))
    loops = [c for c in found if not c["periodic"]] or found  # a pass with one loop for both
    if not loops:  # a CPU without vector gathers: the loop is not vectorised, nothing to count
        raise RuntimeError(f"no vectorised gathering loop in the machine code of {dispatcher.__name__}")
    main = max(loops, key=lambda c: c["entries_per_trip"])
    e = main["entries_per_trip"]
    return {
        "flops_per_entry": main["flops_per_trip"] / e,
        "gathered_bytes_per_entry": main["gathered_bytes_per_trip"] / e,
        "gathers_per_entry": main["gathers_per_trip"] / e,
        "entries_per_trip": e,
        "loops_found": len(loops),
    }


def _streamed_bytes(reads, writes) -> int:
    """Bytes moved to and from memory when every array is streamed once: reads once, writes twice."""
    return sum(a.nbytes for a in reads) + 2 * sum(a.nbytes for a in writes)


def memory_bytes(sim) -> dict:
    """Compulsory memory traffic of each pass of ``sim`` (open domain), in bytes per pass."""
    n_entries = int(sim.nl_start[-1])
    nl, nl_g = sim.nl[:n_entries], sim.nl_g[:n_entries]
    strain = _streamed_bytes(
        (sim.x, sim.y, sim.u, sim.v, sim.rho, sim.vol, sim.nl_start, nl),
        (sim.drho, sim.p, sim.eta, sim.sxx, sim.syy, sim.txy, nl_g),
    )
    force = _streamed_bytes(
        (sim.x, sim.y, sim.u, sim.v, sim.rho, sim.sxx, sim.syy, sim.txy, sim.nl_start, nl, nl_g),
        (sim.ax, sim.ay),
    )
    return {"strain": strain, "force": force}


def gather_ceiling(sim, which: str, reps: int = 15, min_total: float = 5.0) -> float:
    """Seconds per sweep, on one thread (best of ``reps``), of the memory access alone of pass
    ``which`` ("strain" or "force") over ``sim``'s lists: ``roofline_kernels.gathered_loads_*``."""
    set_threads(1)
    out = np.empty(sim.n)
    g = sim.nl_g.copy()
    if which == "strain":
        fields, probe = (sim.x, sim.y, sim.u, sim.v, sim.vol), rk.gathered_loads_store
    else:
        fields, probe = (sim.x, sim.y, sim.sxx, sim.syy, sim.txy), rk.gathered_loads_read

    def sweep():
        probe(*fields, sim.nl_start, sim.nl, g, out)

    sweep()
    t = best_time(sweep, reps, min_total)
    set_threads(all_threads())
    return t


def bench_roofline(measured: dict, n: int, quick: bool) -> dict:
    """The roofline of the two pair passes: the machine's ceilings, each pass's counted operations
    and bytes per real pair, and the measured pair rates of ``measured`` (``bench_pairs``' keys)
    placed under them. ``n`` particles, as ``bench_pairs`` used."""
    from .sph import count_pairs, disordered_sim, patch_scene

    t0 = time.perf_counter()
    reps = 3 if quick else 5
    out = {
        "roofline_peak_flops_per_s_1_core": peak_flops(1, reps),
        "roofline_peak_flops_per_s_all_cores": peak_flops(all_threads(), reps),
        "roofline_triad_bytes_per_s_1_core": triad_bandwidth(1, reps),
        "roofline_triad_bytes_per_s_all_cores": triad_bandwidth(all_threads(), reps),
    }
    sim = disordered_sim(patch_scene(n))
    pairs = count_pairs(sim)
    entries = int(sim.nl_start[-1])
    traffic = memory_bytes(sim)
    # Both passes gather five fields per entry; the faster of the two probes is the ceiling of both
    # (which of them is faster changes from run to run: the difference is the probes' noise).
    t_gather = min(
        gather_ceiling(sim, which, reps=reps * 3, min_total=2.0 if quick else 5.0) for which in ("strain", "force")
    )
    out["roofline_gather_pairs_per_s_per_core"] = pairs / t_gather
    passes = {}
    for name, fn in (("strain", kernels.strain_pass), ("force", kernels.force_pass)):
        census = pass_census(fn)
        flops_pair = census["flops_per_entry"] * entries / pairs
        bytes_pair = traffic[name] / pairs
        ceilings = {
            "compute": out["roofline_peak_flops_per_s_1_core"] / flops_pair,
            "memory": out["roofline_triad_bytes_per_s_1_core"] / bytes_pair,
            "gathers": pairs / t_gather,
        }
        rate = measured.get(f"sph_{name}_pairs_per_s_per_core", math.nan)
        placed = passes[name] = _placed(
            census,
            flops_pair,
            ceilings,
            rate,
            memory_bytes_per_pair=bytes_pair,
            intensity_flops_per_byte=flops_pair / bytes_pair,
        )
        out[f"roofline_{name}_bound"] = placed["bound"]
        out[f"roofline_{name}_reachable_pairs_per_s"] = ceilings[placed["bound"]]
        out[f"roofline_{name}_fraction"] = placed["fraction_of_bound"]
        out[f"roofline_{name}_flops_per_pair"] = flops_pair
        out[f"roofline_{name}_bytes_per_pair"] = bytes_pair
    if quick:  # compiling the implicit passes afresh for their census costs minutes: not in the smoke test
        out["roofline_implicit_note"] = "the implicit product's roofline is not measured with --quick"
    else:
        out.update(_implicit_products(n, pairs, out["roofline_peak_flops_per_s_1_core"], passes, reps))
    both = 2.0 / (
        1.0 / out["roofline_strain_reachable_pairs_per_s"] + 1.0 / out["roofline_force_reachable_pairs_per_s"]
    )
    out["roofline_reachable_pairs_per_s"] = both
    out["roofline_fraction"] = measured.get("sph_pairs_per_s_per_core", math.nan) / both
    out["roofline"] = {
        "pairs": pairs,
        "entries": entries,
        "n": sim.n,
        "passes": passes,
        "wall_s": time.perf_counter() - t0,
    }
    return out


def _implicit_products(n: int, pairs: int, peak: float, passes: dict, reps: int) -> dict:
    """The implicit step's matrix-free product (``sph.gmres``: ``gradient_pass`` then
    ``divergence_pass`` on a Krylov vector), one core, on the same patch with implicit stress:
    pairs per second of each pass, their counted operations, and the compute and gather ceilings
    (both passes gather five fields and read the list's kernel factor, as the force pass does;
    their memory traffic, the linearisation's coefficients included, is not counted here)."""
    from sph import gmres as G
    from sph import implicit_operator as op

    from .sph import args_by_name, disordered_sim, implicit_linearisation, patch_scene

    sim = disordered_sim(patch_scene(n), numerics={"stress": "implicit"})
    dt, step = implicit_linearisation(sim)
    zu, zv = step["zu"], step["zv"]
    G._precondition(sim.co, step["ru"], step["rv"], zu, zv)  # a Krylov vector, as GMRES's first
    krylov = {"u": zu, "v": zv, "dt": dt}
    grad = partial(
        op.gradient_pass, *args_by_name(op.gradient_pass, step, sim, u_prev=zu, v_prev=zv, linearise=False, **krylov)
    )
    div = partial(
        op.divergence_pass,
        *args_by_name(
            op.divergence_pass, step, sim, un=zu, vn=zv, residual=False, ou=step["wu"], ov=step["wv"], **krylov
        ),
    )
    set_threads(1)
    grad()
    div()
    times = {"gradient": best_time(grad, reps * 3, 5.0), "divergence": best_time(div, reps * 3, 5.0)}
    set_threads(all_threads())
    gather = passes["force"]["ceilings_pairs_per_s"]["gathers"]
    out = {}
    entries = int(sim.nl_start[-1])
    for name, fn in (("gradient", op.gradient_pass), ("divergence", op.divergence_pass)):
        census = pass_census(fn)
        flops_pair = census["flops_per_entry"] * entries / pairs
        placed = _placed(census, flops_pair, {"compute": peak / flops_pair, "gathers": gather}, pairs / times[name])
        passes[f"implicit_{name}"] = placed
        out[f"roofline_implicit_{name}_pairs_per_s"] = placed["measured_pairs_per_s"]
        out[f"roofline_implicit_{name}_fraction"] = placed["fraction_of_bound"]
        out[f"roofline_implicit_{name}_flops_per_pair"] = flops_pair
    return out


def _placed(census: dict, flops_pair: float, ceilings: dict, rate: float, **extra) -> dict:
    """A pass placed under its ceilings (pairs per second): which binds, and the fraction of it
    that the measured ``rate`` reaches; ``census`` (:func:`pass_census`) and ``extra`` beside."""
    bound = min(ceilings, key=ceilings.get)
    return {
        **census,
        "flops_per_pair": flops_pair,
        **extra,
        "ceilings_pairs_per_s": ceilings,
        "bound": bound,
        "measured_pairs_per_s": rate,
        "measured_flops_per_s": rate * flops_pair,
        "fraction_of_bound": rate / ceilings[bound],
    }


def _tiled_orders(sim, tiles) -> dict:
    """Visiting orders of ``sim``'s particles: storage order, and column tiles of each width in
    ``tiles`` within each of the passes' chunks."""
    cx = sim.pcell % int(sim.grid_i[0])
    nchunk = min(stepping.N_CHUNKS, sim.n)
    orders = {"storage": np.arange(sim.n)}
    for width in tiles:
        visit = np.empty(sim.n, dtype=np.int64)
        for c in range(nchunk):
            lo, hi = c * sim.n // nchunk, (c + 1) * sim.n // nchunk
            idx = np.arange(lo, hi)
            visit[lo:hi] = idx[np.lexsort((idx, cx[lo:hi] // width))]
        orders[f"column tiles of {width} cells"] = visit
    return orders


def _shuffled_storage(sim, seed: int = 0):
    """``sim``'s five gathered fields and lists with the particles stored in a random order (the
    same neighbours, in the same order per particle): ``(fields, nl_start, nl, inverse)``."""
    perm = np.random.default_rng(seed).permutation(sim.n)
    inv = np.empty_like(perm)
    inv[perm] = np.arange(sim.n)
    start = sim.nl_start.astype(np.int64)
    new_start = np.zeros(sim.n + 1, dtype=np.uint64)
    new_start[1:] = np.cumsum(np.diff(start)[perm])
    idx = np.concatenate([np.arange(start[p], start[p + 1]) for p in perm])
    nl = inv[sim.nl[: int(start[-1])][idx]].astype(np.uint32)
    return [a[perm].copy() for a in (sim.x, sim.y, sim.u, sim.v, sim.vol)], new_start, nl, inv


def _strain_sweep(sim, visit, nl_start, nl, nl_g):
    """One call of the strain pass's pair loop (``roofline_kernels.strain_loop_in_order``) on
    ``sim``'s particles through the lists given, visiting them in the order ``visit``: the call,
    and the (4, n) array its sums land in."""
    out = np.zeros((4, sim.n))
    return partial(
        rk.strain_loop_in_order, visit, sim.x, sim.y, sim.u, sim.v, sim.vol, nl_start, nl, nl_g, sim.prm, out
    ), out


def locality(sizes=(10_000, 1_000_000), tiles=(16, 64), rounds: int = 2, min_total: float = 1.0) -> list[dict]:
    """Whether the order of the particles in memory costs at large sizes (not part of the bench;
    docs/performance.md): the strain pass's pair loop (``roofline_kernels.strain_loop_in_order``),
    one thread, on open patches of ``sizes``, visiting the particles in storage order (cell-sorted)
    and in column tiles of ``tiles`` cells within each chunk (a cache blocking that keeps the bits),
    alternating over ``rounds``; and for the largest size with the particles stored in a random
    order. Pairs per second, and whether each order gave the same bits as storage order."""
    from .sph import count_pairs, disordered_sim, patch_scene

    set_threads(1)
    rows = []
    for n in sizes:
        sim = disordered_sim(patch_scene(n))
        pairs = count_pairs(sim)
        ref = None
        for r in range(rounds):
            for name, visit in _tiled_orders(sim, tiles).items():
                sweep, out = _strain_sweep(sim, visit, sim.nl_start, sim.nl, sim.nl_g)
                sweep()
                t = best_time(sweep, 5, min_total)
                ref = out if ref is None else ref
                rows.append(
                    {
                        "n": sim.n,
                        "round": r,
                        "order": name,
                        "pairs_per_s": pairs / t,
                        "same_bits": bool(np.array_equal(out, ref)),
                    }
                )
        if n == max(sizes):
            fields, nl_start, nl, inv = _shuffled_storage(sim)
            out = np.zeros((4, sim.n))
            sweep = partial(
                rk.strain_loop_in_order, np.arange(sim.n), *fields, nl_start, nl, np.empty(nl.shape[0]), sim.prm, out
            )
            sweep()
            t = best_time(sweep, 3, min_total)
            rows.append(
                {
                    "n": sim.n,
                    "round": 0,
                    "order": "random storage",
                    "pairs_per_s": pairs / t,
                    "same_bits": bool(np.array_equal(out[:, inv], ref)),
                }
            )
    set_threads(all_threads())
    return rows


def _list_shape(sim, within_cutoff: bool, pad: int):
    """``sim``'s neighbour lists reshaped: the self entries and the padding dropped, and with
    ``within_cutoff`` the skin's entries too (farther than the cut-off at the current positions);
    then each run padded with the particle itself to a multiple of ``pad`` (1: no padding). The
    entries keep their order. Returns ``(nl_start, nl)``."""
    start = sim.nl_start.astype(np.int64)
    nl = sim.nl[: int(start[-1])].astype(np.int64)
    owner = np.repeat(np.arange(sim.n), np.diff(start))
    keep = nl != owner
    if within_cutoff:
        d2 = (sim.x[owner] - sim.x[nl]) ** 2 + (sim.y[owner] - sim.y[nl]) ** 2
        keep &= d2 < sim.prm.cut2 * sim.prm.h**2
    counts = np.bincount(owner[keep], minlength=sim.n)
    padded = -(-counts // pad) * pad
    new_start = np.zeros(sim.n + 1, dtype=np.uint64)
    new_start[1:] = np.cumsum(padded)
    out = np.repeat(np.arange(sim.n), padded)  # the padding: the particle itself
    first = new_start[:-1].astype(np.int64)
    kept_owner = owner[keep]
    rank = np.arange(kept_owner.size) - np.repeat(np.cumsum(counts) - counts, counts)
    out[first[kept_owner] + rank] = nl[keep]
    return new_start, out.astype(np.uint32)


def list_shapes(n: int = 100_000, rounds: int = 3, min_total: float = 1.0) -> list[dict]:
    """What the list entries that are not real pairs cost (not part of the bench;
    docs/performance.md): the strain pass's pair loop (``roofline_kernels.strain_loop_in_order``,
    one thread, storage order) on an open patch of ``n`` particles through its lists as built
    (the skin's entries, the self entry, padding to ``sph.neighbours.LIST_PAD``) and reshaped by
    :func:`_list_shape`: without self and padding (a scalar remainder per run), within the cut-off
    only, and within the cut-off padded again. Pairs (real ones, the same count for every shape)
    per second and list entries per pair, alternating the shapes over ``rounds``. The sums differ
    in their last bits between shapes (another lane gets each term). A list within the cut-off holds
    only at the positions it was made at, so the last row of each round times its making
    (``roofline_kernels.compact_within``, once a step) on the same lists."""
    from sph.neighbours import LIST_PAD

    from .sph import count_pairs, disordered_sim, patch_scene

    set_threads(1)
    sim = disordered_sim(patch_scene(n))
    pairs = count_pairs(sim)
    shapes = {
        f"as built (skin, self, padded to {LIST_PAD})": (sim.nl_start, sim.nl[: int(sim.nl_start[-1])]),
        "skin, no self, no padding": _list_shape(sim, False, 1),
        "within the cut-off, no padding": _list_shape(sim, True, 1),
        f"within the cut-off, padded to {LIST_PAD}": _list_shape(sim, True, LIST_PAD),
    }
    kept = np.empty_like(sim.nl)
    count = np.empty(sim.n, dtype=np.int64)
    compact = partial(rk.compact_within, sim.x, sim.y, sim.nl_start, sim.nl, sim.prm.cut2 * sim.prm.h**2, kept, count)

    def row(r, shape, entries, t, sum_dudx):
        return {
            "n": sim.n,
            "round": r,
            "shape": shape,
            "entries_per_pair": entries / pairs,
            "pairs_per_s": pairs / t,
            "ms_per_sweep": 1e3 * t,
            "sum_dudx": sum_dudx,
        }

    rows = []
    for r in range(rounds):
        for name, (nl_start, nl) in shapes.items():
            sweep, out = _strain_sweep(sim, np.arange(sim.n), nl_start, nl, np.empty(nl.shape[0]))
            sweep()
            rows.append(row(r, name, int(nl_start[-1]), best_time(sweep, 5, min_total), float(out[0].sum())))
        compact()
        t = best_time(compact, 5, min_total)
        rows.append(row(r, "the compaction to within the cut-off (once a step)", int(count.sum()), t, float("nan")))
    set_threads(all_threads())
    return rows


def draw(res: dict, path) -> None:
    """The roofline figure of a bench result ``res`` (its ``roofline`` part) to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    peak = res["roofline_peak_flops_per_s_1_core"]
    bw = res["roofline_triad_bytes_per_s_1_core"]
    ai = np.logspace(-1, 2.5, 200)
    fig, ax = plt.subplots(figsize=(7, 4.8))
    ax.loglog(
        ai,
        np.minimum(peak, bw * ai) / 1e9,
        "k-",
        lw=2,
        label=f"one core: FMA peak {peak / 1e9:.1f} Gflop/s, triad {bw / 1e9:.1f} GB/s",
    )
    colours = {"strain": "tab:blue", "force": "tab:orange"}
    for name, p in res["roofline"]["passes"].items():
        if "intensity_flops_per_byte" not in p:
            continue  # the implicit products: their memory traffic is not counted
        x = p["intensity_flops_per_byte"]
        gather_flops = p["ceilings_pairs_per_s"]["gathers"] * p["flops_per_pair"]
        ax.hlines(
            gather_flops / 1e9,
            x / 3,
            x * 3,
            colors=colours[name],
            linestyles="--",
            label=f"{name} pass: the gather ceiling ({p['ceilings_pairs_per_s']['gathers']:.3g} pairs/s)",
        )
        ax.plot(
            x,
            p["measured_flops_per_s"] / 1e9,
            "o",
            color=colours[name],
            ms=9,
            label=f"{name} pass: {p['measured_pairs_per_s']:.3g} pairs/s, {p['flops_per_pair']:.0f} flop/pair",
        )
    ax.set_xlabel("arithmetic intensity (flop per byte of memory traffic)")
    ax.set_ylabel("floating-point rate (Gflop/s, one core)")
    ax.set_title("SPH pair passes against this machine's roofline")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
