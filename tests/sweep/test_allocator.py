"""The C allocator of a sweep's workers (``sheardiff.sweep.allocator``): Dask's
``MALLOC_TRIM_THRESHOLD_`` makes every large block fault its pages in afresh; the sweep's own
cluster starts without it and a task on another worker resets the thresholds."""
import os
import subprocess
import sys
import textwrap

import pytest

from sheardiff.sweep import allocator

GLIBC = allocator._glibc() is not None

_FAULTS = textwrap.dedent("""
    import resource, sys
    import numpy as np
    from sheardiff.sweep.allocator import restore_adaptive_thresholds

    def faults(n=400, size=40_000):  # (N, 3) doubles of N = 40 000: 960 KiB, 234 pages
        np.ones((size, 3)).sum()  # once, so that the heap has grown to it
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(n):
            np.ones((size, 3)).sum()
        return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0

    before = faults()
    reset = restore_adaptive_thresholds()
    print(before, reset, faults())
""")


@pytest.mark.skipif(not GLIBC, reason="glibc's mallopt only")
def test_with_the_trim_variable_each_large_block_faults_afresh_and_the_reset_stops_it():
    env = dict(os.environ, **{allocator.TRIM_ENV: "65536"})
    out = subprocess.run([sys.executable, "-c", _FAULTS], env=env, capture_output=True, text=True, check=True)
    before, reset, after = out.stdout.split()
    before, after = int(before), int(after)
    assert reset == "True"
    assert before >= 400 * 200  # every block's pages fault in again (234 pages each)
    assert after < before / 20  # from the heap, faulted once


def test_without_the_variable_the_thresholds_are_left_to_glibc(monkeypatch):
    monkeypatch.delenv(allocator.TRIM_ENV, raising=False)
    assert allocator.restore_adaptive_thresholds() is False


def test_the_sweeps_local_cluster_starts_its_workers_without_the_trim_variable(monkeypatch):
    from sheardiff.sweep import connect

    monkeypatch.delenv(allocator.TRIM_ENV, raising=False)
    with connect(workers=1) as client:
        seen = client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
    assert list(seen.values()) == [None]
    assert allocator.TRIM_ENV not in os.environ  # nor leaked into this process by the nanny
