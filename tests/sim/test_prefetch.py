"""The prefetch hint changes no value: compiled into a kernel it leaves every array and every
result as they were, and under NUMBA_DISABLE_JIT=1 it is a plain no-op."""
import os
import subprocess
import sys

import numpy as np
from numba import njit

from sheardiff.sim.prefetch import prefetch_row


@njit(cache=False)
def _row_sums(x2, i1, idx, hint):
    """Sums rows of a float (N, 3) and an int (N,) array in the order ``idx``; with ``hint`` the
    next rows are prefetched first."""
    s = 0.0
    k = 0
    for j in range(idx.shape[0]):
        r = idx[j]
        if hint and j + 1 < idx.shape[0]:
            prefetch_row(x2, idx[j + 1])
            prefetch_row(i1, idx[j + 1])
        s += x2[r, 0] + x2[r, 1] + x2[r, 2]
        k += i1[r]
    return s, k


@njit(cache=False)
def _chained(rows, x3, idx, hint):
    """An int32 index and a 3-d array, as in the neighbour rows."""
    s = 0.0
    for j in range(idx.shape[0]):
        r = idx[j]
        if hint:
            prefetch_row(rows, r)
            prefetch_row(x3, rows[r, 0])
        s += x3[r, 1, 1] * rows[r, 6]
    return s


def test_a_prefetched_kernel_reads_and_returns_exactly_what_a_plain_one_does():
    rng = np.random.default_rng(3)
    x2 = rng.normal(size=(50_000, 3))
    i1 = rng.integers(-9, 9, size=50_000)
    idx = rng.permutation(50_000)
    before = (x2.copy(), i1.copy())
    assert _row_sums(x2, i1, idx, True) == _row_sums(x2, i1, idx, False)
    np.testing.assert_array_equal(x2, before[0])
    np.testing.assert_array_equal(i1, before[1])
    # and the hint is really there (not silently the no-op): one prefetch per array in the IR
    ir = next(iter(_row_sums.inspect_llvm().values()))
    assert ir.count("call void @llvm.prefetch") >= 2


def test_the_hint_takes_any_integer_row_index_of_an_array_of_any_rank():
    rng = np.random.default_rng(4)
    rows = rng.integers(0, 9, size=(1000, 7), dtype=np.int32)
    idx = rng.permutation(1000).astype(np.int32)
    x3 = rng.normal(size=(1000, 2, 2))
    assert _chained(rows, x3, idx, True) == _chained(rows, x3, idx, False)


def test_without_jit_the_hint_is_a_python_no_op():
    code = ("import numpy as np; from sheardiff.sim.prefetch import prefetch_row; "
            "a = np.arange(6.0).reshape(3, 2); assert prefetch_row(a, 1) is None; "
            "assert a.tolist() == [[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]]; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, "NUMBA_DISABLE_JIT": "1"},
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "ok"
