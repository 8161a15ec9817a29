"""``broken-ice bench``: speed, scaling and memory of the methods, measured in one run on this machine.

One module per method (:mod:`.sph`, :mod:`.dem`, :mod:`.grid`), one for the peers (:mod:`.peers`:
pymunk, numpy, PySPH), one for the roofline (:mod:`.roofline`, its probes compiled in
:mod:`.roofline_kernels`), and :mod:`.table`, which runs them all and writes the table and the JSON.

Every figure is a minimum over repetitions (other jobs may share the machine; the load
averages at the start and the end are recorded beside the figures). Nothing here asserts a
time. The figures:

1. SPH pair interactions per second per core, strain-rate pass and force pass separately, on a
   100,000-particle patch. A pair interaction is one (i, k) term with |r_i - r_k| < cut-off,
   k != i, counted once per pass per ordered pair (counted exactly with a k-d tree).
2. The parallel speed-up of the two passes on all cores against one, and whether the results
   are the same bits.
3. Cost per particle-step (one core, and all cores) and peak memory per particle for 1e3 ... 1e6
   particles, each size in a fresh process: peak RSS above the process's RSS before the
   simulation was built (``/proc/self/clear_refs``), and tracemalloc's peak of numpy allocations.
4. The straight coast at C = 0.005 for 16 h: wall time and steps (the paper: 7.5 CPU hours).
5. DEM steps per second on the 824-floe corner scene against the pymunk backend, same step.
6. The SPH step against ``comparisons.baselines.sph_numpy`` on the same particles.
7. The two pair loops against PySPH (``comparisons.baselines.pysph_peer``, extra ``[peers]``).
8. Time to the answer: steps of ``sph.dt = "auto"`` against C = 0.005 to the same profile.
9. The grid method: cell-steps per second on the corner coast, and the cost ratio
   SPH / grid: the wall time each needs to bring the straight coast's v_mean within 1 % of
   Eq. 41 (the cheapest of SPH at C = 0.3, 0.1, 0.05 and of the grid at 14, 7 km that does).
10. Memory per floe of the DEM and per body of pymunk, and the DEM's packing time per floe, for
   1e3 ... 1e5 floes of 4-10 km in free drift, each size in a fresh process as in 3 (peak RSS
   and tracemalloc's peak; the DEM's contact slots are allocated zeroed, so its RSS stays below
   the allocation until a jammed pack touches them). ``comparisons.budget`` uses these figures.
11. The implicit SPH step: one Newton linear solve on the corner's jammed pack and on a patch,
   the compiled matrix-free GMRES against scipy.sparse, and the chatter of the jammed pack.
12. The roofline of the pair passes (:mod:`.roofline`): this machine's FMA peak and STREAM triad,
   the cost of the passes' gathered loads alone, the operations per pair counted in the passes'
   machine code and their memory traffic per pair; each pass's ceiling and the fraction of it
   reached, the implicit step's matrix-free product beside them; with ``--json FILE`` the figure
   ``roofline.png`` beside the file.
"""

from .sph import disordered_sim, implicit_linearisation, passes, patch_scene
from .table import main

__all__ = ["disordered_sim", "implicit_linearisation", "main", "passes", "patch_scene"]
