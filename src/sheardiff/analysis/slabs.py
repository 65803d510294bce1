"""Slab sums across the gradient direction (x2): counts, x2, C1 and C_i C_j per slab of ``[0, L)``.

The kernel behind :class:`sheardiff.samplers.Profiles` (homogeneity of the sheared state); checked
against ``numpy.bincount`` in the tests.
"""
from __future__ import annotations

from numba import njit

from sheardiff._jit import JIT_FLAGS

__all__ = ["add_slab_sums", "add_slab_sums_batch"]


def add_slab_sums(x2, C, L, count, sum_x2, sum_C1, sum_CC):
    """Add one sample to the slab sums (``n_bins = count.shape[0]`` equal slabs of ``[0, L)``):
    :func:`add_slab_sums_batch` of a batch of one.

    x2 : gradient coordinates, (N,). [a]; C : peculiar velocities, (N, 3). [gamma a]
    L : box side. [a]
    count, sum_x2, sum_C1 : (n_bins,); sum_CC : (n_bins, 3, 3) (symmetric), updated in place.
    """
    add_slab_sums_batch(x2[None], C[None], L, count, sum_x2, sum_C1, sum_CC)


@njit(**JIT_FLAGS)
def add_slab_sums_batch(x2, C, L, count, sum_x2, sum_C1, sum_CC):
    """Add ``n`` consecutive samples, in order, to the slab sums (one compiled call for a batch
    of frames; the same sums, to the bit, as one call per sample).

    x2 : (n, N) gradient coordinates. [a]; C : (n, N, 3) peculiar velocities. [gamma a]
    L : box side. [a]
    count, sum_x2, sum_C1 : (n_bins,); sum_CC : (n_bins, 3, 3) (symmetric), updated in place.
    """
    nb = count.shape[0]
    scale = nb / L
    for k in range(x2.shape[0]):
        for p in range(x2.shape[1]):
            b = int(x2[k, p] * scale)
            if b < 0:
                b = 0
            elif b > nb - 1:
                b = nb - 1
            count[b] += 1.0
            sum_x2[b] += x2[k, p]
            sum_C1[b] += C[k, p, 0]
            for i in range(3):
                for j in range(i, 3):
                    sum_CC[b, i, j] += C[k, p, i] * C[k, p, j]
    for b in range(nb):
        for i in range(3):
            for j in range(i):
                sum_CC[b, i, j] = sum_CC[b, j, i]
