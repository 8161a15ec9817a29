"""The roofline's counts (``comparisons.bench.roofline``): operations read off machine code, and the
compulsory memory traffic of a pass. No time is checked."""

import numpy as np
import pytest

from comparisons.bench import roofline as R

#: a made-up loop: one 8-wide FMA (16 flop), one 4-wide multiply (4), a compare (not counted),
#: two 8-wide gathers, 8 entries a trip; and an outer loop around it, which holds it
ASM = """
.LBB0_1:
\tvmovupd\t(%rax), %zmm1
.LBB0_2:
\tvgatherqpd\t(%rcx,%zmm7,8), %zmm6 {%k1}
\tvgatherqpd\t(%rdx,%zmm7,8), %zmm5 {%k1}
\tvfmadd231pd\t%zmm4, %zmm6, %zmm27
\tvmulpd\t%ymm1, %ymm2, %ymm3
\tvcmpltpd\t%zmm12, %zmm7, %k0
\taddq\t$8, %rbx
\tcmpq\t%rbx, %r9
\tjne\t.LBB0_2
\taddq\t$1, %r8
\tjne\t.LBB0_1
"""


def test_census_counts_lanes_and_skips_the_outer_loop():
    loops = R.innermost_gather_loops(ASM)
    assert len(loops) == 1
    (loop,) = loops
    assert loop["entries_per_trip"] == 8
    assert loop["flops_per_trip"] == 16 + 4
    assert loop["gathers_per_trip"] == 2
    assert loop["gathered_bytes_per_trip"] == 2 * 64
    assert not loop["periodic"]


def test_a_loop_that_loads_the_periodic_image_is_marked():
    loops = R.innermost_gather_loops(ASM.replace("\tvmulpd", "\tvpmovsxbd\t(%rcx,%rbx), %ymm8\n\tvmulpd"))
    assert loops[0]["periodic"]


def test_the_strain_pass_is_counted_from_its_compiled_loop():
    """The pass compiled afresh has a vectorised gathering loop; its count lies between the exp
    polynomial's own operations (about 30 as written) and four times that, and it gathers the
    five fields of each neighbour."""
    from comparisons.bench import sph as B
    from sph import kernels

    sim = B.disordered_sim(B.patch_scene(400))
    B.passes(sim)[0]()
    try:
        census = R.pass_census(kernels.strain_pass)
    except RuntimeError as err:  # a CPU without vector gathers
        pytest.skip(str(err))
    assert 30 <= census["flops_per_entry"] <= 120
    # x, y, u, v and vol of each neighbour, whatever the vector width
    assert census["gathered_bytes_per_entry"] == 5 * 8


def test_memory_traffic_counts_reads_once_and_writes_twice():
    from comparisons.bench import sph as B

    sim = B.disordered_sim(B.patch_scene(400))
    e = int(sim.nl_start[-1])
    n = sim.n
    traffic = R.memory_bytes(sim)
    # pass 1 reads six particle arrays, the list starts and the list; writes six arrays and nl_g
    assert traffic["strain"] == 6 * 8 * n + 8 * (n + 1) + 4 * e + 2 * (6 * 8 * n + 8 * e)
    # pass 2 reads eight particle arrays, the list starts, the list and nl_g; writes the two accelerations
    assert traffic["force"] == 8 * 8 * n + 8 * (n + 1) + 4 * e + 8 * e + 2 * (2 * 8 * n)
    assert np.dtype(sim.nl.dtype).itemsize == 4


def test_the_order_particles_are_visited_or_stored_in_leaves_the_sums_bit_for_bit():
    """Each particle's sums run over its own list in a fixed order, so neither the visiting order
    (column tiles) nor where the particles sit in memory may change a bit of them."""
    rows = R.locality(sizes=(900,), tiles=(4,), rounds=1, min_total=0.0)
    assert {r["order"] for r in rows} == {"storage", "column tiles of 4 cells", "random storage"}
    assert all(r["same_bits"] for r in rows)


def test_reshaped_lists_hold_every_real_pair_once_and_only_pad_with_the_particle_itself():
    """The list-shape probe's lists (docs/performance.md, "Fewer entries per pair"): within the
    cut-off they hold exactly the k-d tree's pairs; padded, every run is a multiple of the pad and
    the extra entries are the particle itself, an exact zero term, so the probe's sums agree."""
    from comparisons.bench import sph as B

    sim = B.disordered_sim(B.patch_scene(900))
    pairs = B.count_pairs(sim)
    for within, pad in ((False, 1), (True, 1), (True, 8)):
        start, nl = R._list_shape(sim, within, pad)
        counts = np.diff(start.astype(np.int64))
        assert np.all(counts % pad == 0)
        owner = np.repeat(np.arange(sim.n), counts)
        real = nl != owner
        if within:
            assert int(real.sum()) == pairs
        for i in (0, sim.n // 2, sim.n - 1):
            built = sim.nl[int(sim.nl_start[i]) : int(sim.nl_start[i + 1])]
            mine = nl[int(start[i]) : int(start[i + 1])]
            kept = built[built != i]
            if within:
                d2 = (sim.x[i] - sim.x[kept]) ** 2 + (sim.y[i] - sim.y[kept]) ** 2
                kept = kept[d2 < sim.prm.cut2 * sim.prm.h**2]
            assert list(mine[mine != i]) == list(kept)  # the same neighbours, in the same order
    rows = R.list_shapes(n=900, rounds=1, min_total=0.0)
    assert len({r["shape"] for r in rows}) == 5
    assert min(r["entries_per_pair"] for r in rows) == 1.0
    assert rows[-1]["entries_per_pair"] == 1.0  # the compaction keeps exactly the real pairs
    sums = [r["sum_dudx"] for r in rows[:-1]]
    assert np.allclose(sums, sums[0], rtol=1e-9, atol=1e-18)
