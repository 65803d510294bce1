"""Discrete particle simulation: numba kernels (box, cells, nlist, drag, collide, seed), the
kernel records (records) and the engine.

Public entry points live in :mod:`sheardiff.sim.engine`: ``init``, ``advance``. The time step
comes in ``SimParams.dt`` (rules in ``sheardiff.settings``). Import order has no cycle: ``seed``
and the kernels import nothing from the engine, and nothing in ``sim/`` imports ``sheardiff.theory``.

numba's on-disk cache (``cache=True``) keys a kernel on its *own* source file only, but the
engine kernel inlines functions from the other files of this package. So that an edit of, say,
``collide.py`` can never leave a stale compiled ``engine.run_steps`` behind, cache entries older
than the newest source file of ``sheardiff/sim`` (or ``sheardiff/_jit.py``) are removed on import.
"""
from __future__ import annotations

from pathlib import Path


def _drop_stale_numba_caches() -> None:
    here = Path(__file__).parent
    try:
        sources = list(here.glob("*.py")) + [here.parent / "_jit.py"]
        newest = max(p.stat().st_mtime for p in sources if p.exists())
        cache = here / "__pycache__"
        if not cache.is_dir():
            return
        for index in cache.glob("*.nbi"):
            if index.stat().st_mtime < newest:
                stem = index.name[: -len(".nbi")]
                for f in [index, *cache.glob(stem + ".*.nbc")]:
                    try:
                        f.unlink()
                    except OSError:
                        pass
    except (OSError, ValueError):
        pass


_drop_stale_numba_caches()
