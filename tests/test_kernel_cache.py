"""The guard against stale numba caches (numba checks only each cached function's own file)."""

from geardyn.kernels import _drop_stale_numba_cache


def test_cached_kernels_dropped_when_any_source_changes(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    _drop_stale_numba_cache(tmp_path)  # first import: stamp written
    for name in ("a.f-1.py311.nbi", "a.f-1.py311.1.nbc"):
        (cache / name).write_bytes(b"compiled")
    _drop_stale_numba_cache(tmp_path)  # unchanged sources: cache kept
    assert (cache / "a.f-1.py311.nbi").exists() and (cache / "a.f-1.py311.1.nbc").exists()
    (tmp_path / "b.py").write_text("y = 3\n")  # a callee changed in another file
    _drop_stale_numba_cache(tmp_path)
    assert not list(cache.glob("*.nb?"))
    (cache / "a.f-1.py311.nbi").write_bytes(b"compiled again")
    _drop_stale_numba_cache(tmp_path)  # new stamp matches: kept
    assert (cache / "a.f-1.py311.nbi").exists()
