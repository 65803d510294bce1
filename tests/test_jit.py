"""The guard of numba's on-disk cache (``sheardiff._jit.drop_stale_caches``): a kernel compiled
into another (``collide.drift`` inside ``engine.run_steps``) must not survive an edit of its own
file in the cache of the caller's."""
from sheardiff import _jit


def _tree(root):
    (root / "sim" / "__pycache__").mkdir(parents=True)
    (root / "__pycache__").mkdir()
    (root / "sim" / "collide.py").write_text("import numba\ndef drift():\n    return 1\n")
    (root / "sim" / "engine.py").write_text("import numba\ndef run_steps():\n    return 2\n")
    (root / "cli.py").write_text("def main():\n    return 0\n")  # no kernel
    cached = [root / "sim" / "__pycache__" / "engine.run_steps-1.py311.nbi",
              root / "sim" / "__pycache__" / "engine.run_steps-1.py311.1.nbc"]
    for f in cached:
        f.write_bytes(b"old machine code")
    return cached


def test_an_edit_of_a_callee_file_drops_the_callers_cached_kernels(tmp_path):
    cached = _tree(tmp_path)
    other = tmp_path / "sim" / "__pycache__" / "collide.cpython-311.pyc"  # not numba's: kept
    other.write_bytes(b"bytecode")
    assert _jit.drop_stale_caches(tmp_path)  # first sight of this tree: no stamp yet
    assert not any(f.exists() for f in cached) and other.exists()
    stamp = tmp_path / "__pycache__" / _jit.STAMP_NAME
    assert stamp.read_text() == _jit.source_digest(tmp_path)

    for f in cached:  # compiled again from the same sources: kept
        f.write_bytes(b"new machine code")
    assert not _jit.drop_stale_caches(tmp_path)
    assert all(f.exists() for f in cached)

    (tmp_path / "cli.py").write_text("def main():\n    return 1\n")  # no numba in it: caches kept
    assert not _jit.drop_stale_caches(tmp_path)
    assert all(f.exists() for f in cached)

    (tmp_path / "sim" / "collide.py").write_text("import numba\ndef drift():\n    return 3\n")  # the callee only
    assert _jit.drop_stale_caches(tmp_path)
    assert not any(f.exists() for f in cached)


def test_a_renamed_file_changes_the_digest_and_an_unwritable_tree_raises_nothing(tmp_path):
    _tree(tmp_path)
    d0 = _jit.source_digest(tmp_path)
    (tmp_path / "sim" / "engine.py").rename(tmp_path / "sim" / "engine2.py")
    assert _jit.source_digest(tmp_path) != d0
    assert not _jit.drop_stale_caches(tmp_path / "does-not-exist")  # nothing to hash or write: no error


def test_a_kernel_counts_as_compiled_in_process_or_with_an_index_on_disk(tmp_path):
    from types import SimpleNamespace

    index = tmp_path / "engine.run_steps-1.py311.nbi"

    def dispatcher(signatures):
        return SimpleNamespace(signatures=signatures,
                               _cache=SimpleNamespace(_cache_file=SimpleNamespace(_index_path=str(index))))

    assert not _jit.is_compiled(dispatcher([]))  # cold: the next call compiles
    index.write_bytes(b"index")
    assert _jit.is_compiled(dispatcher([]))  # an earlier process cached it
    index.unlink()
    assert _jit.is_compiled(dispatcher(["(float64,)"]))  # compiled in this process
    assert _jit.is_compiled(SimpleNamespace(signatures=[]))  # a numba whose cache layout is unknown: no notice
    assert _jit.is_compiled(lambda: None)  # NUMBA_DISABLE_JIT=1: njit gives the plain function


def test_the_engine_kernel_is_known_compiled_after_a_run():
    from sheardiff.params import SimParams
    from sheardiff.sim import engine

    p = SimParams(phi=0.1, St=5.0, L=12.0, seed=0)
    engine.advance(engine.init(p), p, 1)
    assert engine.kernels_compiled() and engine.run_steps.signatures
