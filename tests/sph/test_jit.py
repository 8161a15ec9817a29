"""The 512-bit vector hint of ``sph.jit``: it must reach the compiled function, and on an
AVX-512 host the loop it marks must use 512-bit registers (else the pair loops silently fall
back to 4-wide vectors, a third slower, and nothing else would notice)."""

import os
import subprocess
import sys

import numpy as np
import pytest
from llvmlite import binding as llvm
from numba import njit, prange

from sph.jit import FASTMATH, prefer_512_bit_vectors


@njit(parallel=True, fastmath=FASTMATH)
def _hinted(a, out):
    for c in prange(out.shape[0]):
        prefer_512_bit_vectors()
        s = 0.0
        for i in range(a.shape[0]):
            s += a[i] * a[i]
        out[c] = s


@njit(parallel=True, fastmath=FASTMATH)
def _plain(a, out):
    for c in prange(out.shape[0]):
        s = 0.0
        for i in range(a.shape[0]):
            s += a[i] * a[i]
        out[c] = s


def _compiled(fn):
    a = np.linspace(0.0, 1.0, 1000)
    out = np.zeros(2)
    fn(a, out)
    sig = fn.signatures[0]
    return out, fn.inspect_llvm(sig), fn.inspect_asm(sig)


def test_hint_sets_the_attribute_and_changes_nothing_else():
    out_h, ir_h, _ = _compiled(_hinted)
    out_p, ir_p, _ = _compiled(_plain)
    assert '"prefer-vector-width"="512"' in ir_h
    assert '"prefer-vector-width"="512"' not in ir_p
    np.testing.assert_allclose(out_h, out_p, rtol=1e-13)  # only the summation order may differ
    np.testing.assert_allclose(out_h, np.sum(np.linspace(0.0, 1.0, 1000) ** 2), rtol=1e-13)


def test_hinted_loop_uses_512_bit_registers_on_avx512_hosts():
    if not llvm.get_host_cpu_features().get("avx512f", False):
        pytest.skip("host without AVX-512: the hint has nothing to widen to")
    _, _, asm_h = _compiled(_hinted)
    assert "zmm" in asm_h


_PAIR_LOOPS = r"""
from comparisons import bench
from sph import kernels
from llvmlite import binding as llvm
sim = bench.disordered_sim(bench.patch_scene(2000))
strain, force = bench.passes(sim)
strain(); force()
wide = llvm.get_host_cpu_features().get("avx512f", False)
for fn in (kernels.strain_pass, kernels.force_pass):
    sig = fn.signatures[0]
    assert '"prefer-vector-width"="512"' in fn.inspect_llvm(sig), fn.__name__
    assert not wide or "zmm" in fn.inspect_asm(sig), fn.__name__
print("ok")
"""


@pytest.mark.slow
def test_the_pair_loops_carry_the_hint(tmp_path):
    # numba's inspect_* show the code only of functions compiled in the process, so this
    # compiles the kernels into an empty cache in a subprocess.
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    proc = subprocess.run([sys.executable, "-c", _PAIR_LOOPS], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().endswith("ok")
