import os

# Keep numba's compiled kernels between test sessions (and CI steps) and make the
# thread count explicit so bit-for-bit comparisons are meaningful.
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".numba-cache"))
