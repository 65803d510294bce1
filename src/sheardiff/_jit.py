"""The numba flags of sheardiff's ``@njit`` kernels: one set for everything, one exception; and
the guard that keeps their on-disk cache from outliving the sources.

``cache=True`` keeps compiled kernels on disk so that a second process (a test run,
a Dask worker, the CLI) does not pay the compile time again. ``fastmath`` stays off:
contact times and collision rules must be reproducible bit for bit from (params, seed).
``nogil=True`` releases the GIL inside a kernel (it changes no arithmetic), so that a run's
samplers can work in a second thread while the engine's kernel runs (``Simulation.run``).

:data:`REDUCTION_FLAGS` lets LLVM reorder the additions of a sum (``reassoc``, ``nsz``), so that
it can vectorise it. It is used only for the analysis' accumulation of sums over particles (the
multi-tau correlator), never by the engine: there it changes a sum by a few units in its last
place, the same on one machine, and it cannot feed back into a trajectory.

Stale caches (:func:`drop_stale_caches`, run once when this module is imported). numba checks a
cached kernel only against its *own* source file: ``engine.run_steps`` calls
``collide.drift``, which is compiled into it, so after an edit of ``collide.py`` alone the cache
of ``run_steps`` still holds the old drift (and, when a record such as the event calendar gained
a field, crashes on the new one). The package's kernel sources (the files that mention numba)
are therefore hashed at import; when the hash differs from the one stored beside the caches, every cached kernel of the package is
deleted and compiled afresh. An installed release changes all its files at once, so this only
ever acts in a working tree; a tree that cannot be written is left alone.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

JIT_FLAGS = dict(cache=True, fastmath=False, error_model="numpy", nogil=True)
REDUCTION_FLAGS = dict(cache=True, fastmath={"reassoc", "nsz"}, error_model="numpy", nogil=True)

#: Name of the file, in the package's top ``__pycache__``, that holds the hash of the sources the
#: cached kernels were compiled from.
STAMP_NAME = "sheardiff-kernels.sha256"


def source_digest(root: Path) -> str:
    """SHA-256 of the kernel sources under ``root``: every ``*.py`` file that mentions numba
    (relative paths and contents, sorted). Only such a file can hold a kernel or a function
    compiled into one, so an edit elsewhere (a figure, the CLI) keeps the caches."""
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        text = f.read_bytes()
        if b"numba" in text:
            h.update(f.relative_to(root).as_posix().encode() + b"\0")
            h.update(text + b"\0")
    return h.hexdigest()


def drop_stale_caches(root: Path) -> bool:
    """Delete numba's cache files (``*.nbi``, ``*.nbc``) under ``root`` when its sources changed
    since they were written (module docstring); returns True when it deleted them. Never raises
    for a file system that refuses (a read-only install keeps its caches)."""
    try:
        digest = source_digest(root)
        stamp = root / "__pycache__" / STAMP_NAME
        try:
            if stamp.read_text() == digest:
                return False
        except OSError:
            pass
        for pattern in ("*.nbi", "*.nbc"):
            for f in root.rglob(pattern):
                if f.parent.name == "__pycache__":
                    f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{STAMP_NAME}.{os.getpid()}.tmp")
        tmp.write_text(digest)
        os.replace(tmp, stamp)
        return True
    except OSError:
        return False


def is_compiled(dispatcher) -> bool:
    """Whether ``dispatcher`` (an ``@njit`` kernel) will start without compiling: it has a version
    in this process, or numba's on-disk cache holds an index for it (written by an earlier
    process; a cold cache means a compile of the engine of about a minute on one core). A plain
    function (``NUMBA_DISABLE_JIT=1``) and a numba whose cache layout this does not know count as
    compiled (no notice rather than a wrong one)."""
    signatures = getattr(dispatcher, "signatures", None)
    if signatures is None or signatures:  # NUMBA_DISABLE_JIT (a plain function), or compiled here
        return True
    try:
        return Path(dispatcher._cache._cache_file._index_path).exists()
    except AttributeError:
        return True


drop_stale_caches(Path(__file__).resolve().parent)
