"""dem.jit: an edit of any DEM source refreshes the cached kernels of every DEM module."""

from pathlib import Path

import pytest

import dem
from dem import contacts, forcing, jit, kernels, neighbours, packing


def test_a_stale_digest_flushes_every_dem_kernel(monkeypatch):
    cache = kernels.advance._cache
    if not hasattr(cache, "cache_path"):
        pytest.skip("numba caching is off")
    stamp = Path(cache.cache_path) / "dem.sources.sha256"
    assert stamp.exists()  # written when dem was imported
    digest = stamp.read_text()
    flushed = []
    monkeypatch.setattr(type(cache), "flush", lambda self: flushed.append(self))
    try:
        stamp.write_text("the digest before an edit of dem/forcing.py")
        jit.refresh_stale_caches(dem.__name__)
    finally:
        stamp.write_text(digest)
    for fn in (
        kernels.advance,
        contacts.compute_forces,
        contacts.normal_force,
        forcing.add_external,
        neighbours.neighbour_lists,
        packing.separate,
    ):
        assert any(c is fn._cache for c in flushed), fn
    flushed.clear()
    jit.refresh_stale_caches(dem.__name__)  # up to date: nothing flushed
    assert flushed == []
