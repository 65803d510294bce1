"""The C allocator of a sweep's worker processes: glibc's adaptive thresholds, not Dask's trim.

Dask's nanny starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536`` (its configuration
``distributed.nanny.pre-spawn-environ``), to hand freed memory back to the system. With glibc,
setting any malloc tunable that way also switches off its *adaptive* mmap threshold: every block
of 128 KiB or more is then a fresh ``mmap`` whose pages fault in one by one and go back to the
system when it is freed. A run allocates such blocks all the time (an ``(N, 3)`` array of doubles is
128 KiB from N = 5 462: the state's copies in ``engine.advance``, the samplers' frames), so in a
worker the kernel's page faults, not the physics, grew the run: St 1, phi 0.25, L 48 (N 6 600) took
21.4 s with the variable against 15.5 s without (system time 6.1 s against 0.4 s, 2.0 M against
76 k minor page faults; benchmarks/README.md, 0.6.4).

Two remedies, both here:

- :func:`dask_config_without_trim`: the configuration under which :func:`sheardiff.sweep.connect`
  starts its ``LocalCluster``, with the variable unset (it would otherwise also leak into this
  process and the processes it spawns later, such as the report's);
- :func:`restore_adaptive_thresholds`: in a worker started by someone else's scheduler (the
  variable already set), ``mallopt`` puts the thresholds where glibc's adaptive rule ends up
  (mmap threshold 32 MiB, trim threshold twice that). Called by every task
  (:func:`sheardiff.sweep.runner.execute_point`); it does nothing where the variable is unset or
  the C library is not glibc.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os

#: The environment variable that Dask's nanny sets for its workers.
TRIM_ENV = "MALLOC_TRIM_THRESHOLD_"
#: glibc's ``mallopt`` parameters (malloc.h).
M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
#: Where glibc's adaptive rule stops raising the mmap threshold on 64-bit systems
#: (``DEFAULT_MMAP_THRESHOLD_MAX``), and the trim threshold it then keeps (twice that). [bytes]
MMAP_THRESHOLD_MAX = 32 * 2**20
TRIM_THRESHOLD = 2 * MMAP_THRESHOLD_MAX


def dask_config_without_trim():
    """A ``dask.config.set`` context in which new nannies do not set :data:`TRIM_ENV`."""
    import dask

    return dask.config.set({f"distributed.nanny.pre-spawn-environ.{TRIM_ENV}": None})


@functools.lru_cache(maxsize=1)
def _glibc():
    """glibc's ``mallopt``, or None on another C library."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name)
        libc.gnu_get_libc_version  # only glibc has it
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        return None
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    return mallopt


def restore_adaptive_thresholds(*, force: bool = False) -> bool:
    """Set glibc's mmap and trim thresholds to the adaptive rule's final values when
    :data:`TRIM_ENV` is set in this process (or ``force``); True when it set them. Blocks below
    32 MiB then come from the heap again, and at most 64 MiB of free heap is kept."""
    if not (force or TRIM_ENV in os.environ):
        return False
    mallopt = _glibc()
    if mallopt is None:
        return False
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_MAX)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
