"""Cell list and Lees-Edwards-aware pair list within a cutoff (used for the global neighbour-list
build of :mod:`.nlist`).

Pair list: every pair (i < j) with sheared minimum-image distance below ``cutoff``, found from a
cell list (cells of side ``w >= cutoff``, at least 3 per side) with a half stencil (14 cells).
For the neighbour row across the x2 boundary the x1 cells are taken around the particle's x1
shifted by ``-delta`` (the images of that row are displaced by the Lees-Edwards offset). The
cell list is sorted by cell with ghost cells at both ends of every x3 column, so that each
particle tests five contiguous runs of candidates, each at one fixed image shift (see
:func:`_scan_pairs`).

:func:`sigma_min` is the smallest singular value of the affine shear map, the constant of the
neighbour-list criterion (:mod:`.nlist`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS


@njit(inline="always", **JIT_FLAGS)
def sigma_min(s):
    """Smallest singular value of the shear map ``I + s e1 e2^T``. [-]"""
    return 0.5 * (math.sqrt(4.0 + s * s) - abs(s))


@njit(**JIT_FLAGS)
def n_cells(L, cutoff):
    """Cells per side, side ``L/n >= cutoff`` up to a relative roundoff of 1e-9. [-]"""
    return int(math.floor(L / cutoff + 1e-9))


@njit(inline="always", **JIT_FLAGS)
def _bin(xc, w, nc):
    """Cell index of a wrapped coordinate, clamped to ``[0, nc)`` against roundoff. [-]"""
    c = int(math.floor(xc / w))
    if c >= nc:
        c = nc - 1
    elif c < 0:
        c = 0
    return c


@njit(**JIT_FLAGS)
def _scan_pairs(x, L, delta, cutoff, pi, pj):
    """Fill pi/pj with pairs (i < j) closer than cutoff; returns the number found (may exceed
    the capacity, then only the first ``len(pi)`` are stored).

    Particles are sorted by cell (counting sort, stable in i) into one array per coordinate,
    and every x3 column carries ghost copies of its last and first cell (shifted by -L, +L in
    x3) at both ends, so that the cells ``cz-1, cz, cz+1`` of a column are one run of the sorted
    arrays at one image shift: no minimum-image branches and no periodic special cases in the
    inner loop. The image shift of a column (``-L, 0, +L`` in x1 for a wrapped column; ``L`` in
    x2 and ``delta`` in x1 across the Lees-Edwards boundary) is subtracted from particle i once.
    """
    N = x.shape[0]
    nc = n_cells(L, cutoff)
    w = L / nc
    nz = nc + 2  # x3 cells -1 .. nc of a column (ghosts at both ends)
    cell_z = np.empty(N, dtype=np.int64)
    cell_col = np.empty(N, dtype=np.int64)
    start = np.zeros(nc * nc * nz + 1, dtype=np.int64)  # runs of the (column, z) grid
    for i in range(N):
        cz = _bin(x[i, 2], w, nc)
        col = _bin(x[i, 0], w, nc) * nc + _bin(x[i, 1], w, nc)
        cell_z[i] = cz
        cell_col[i] = col
        start[col * nz + (cz + 1) + 1] += 1  # (counts go one entry up, for the prefix sum)
        if cz == 0:  # ghost of cell 0 at the top end of the column
            start[col * nz + (nc + 1) + 1] += 1
        if cz == nc - 1:  # ghost of cell nc - 1 at the bottom end
            start[col * nz + 0 + 1] += 1
    for c in range(nc * nc * nz):
        start[c + 1] += start[c]
    M = start[nc * nc * nz]
    s0 = np.empty(M, dtype=np.float64)
    s1 = np.empty(M, dtype=np.float64)
    s2 = np.empty(M, dtype=np.float64)
    sid = np.empty(M, dtype=np.int64)
    fill = start[:-1].copy()
    for i in range(N):
        cz = cell_z[i]
        col = cell_col[i]
        for g in range(3):  # the cell itself, and its ghost at the other end of the column
            if g == 0:
                z = cz + 1
                sh = 0.0
            elif g == 1 and cz == 0:
                z = nc + 1
                sh = L
            elif g == 2 and cz == nc - 1:
                z = 0
                sh = -L
            else:
                continue
            k = col * nz + z
            s = fill[k]
            fill[k] += 1
            s0[s] = x[i, 0]
            s1[s] = x[i, 1]
            s2[s] = x[i, 2] + sh
            sid[s] = i
    npair = 0
    cap = pi.shape[0]
    cut2 = cutoff * cutoff
    # half stencil: the 9 cells of the row above (x1 shifted by -delta across the top boundary),
    # the 4 "forward" cells of the own row and the own cell (later particles only); with at least
    # 3 cells per side every unordered pair is visited exactly once
    for cxi in range(nc):
        for cy in range(nc):
            for cz in range(nc):
                own = (cxi * nc + cy) * nz + cz + 1
                for s in range(start[own], start[own + 1]):
                    i = sid[s]
                    xi0 = s0[s]
                    xi1 = s1[s]
                    xi2 = s2[s]
                    # row above: three x1 columns around the (shifted) x1 cell, cells cz-1 .. cz+1
                    # (no integer division or modulo here: they cost more than the scan itself)
                    cy2 = cy + 1
                    u0 = cxi
                    m0 = 0  # periods of L in x1 between the column u0 and its image
                    sh1 = 0.0
                    sh2 = 0.0
                    if cy2 == nc:
                        cy2 = 0
                        sh1 = delta
                        sh2 = L
                        u0 = int(math.floor((xi0 - delta) / w))
                        while u0 < 0:
                            u0 += nc
                            m0 -= 1
                        while u0 >= nc:
                            u0 -= nc
                            m0 += 1
                    # five runs of candidates, each at one image shift: the three columns of the
                    # row above, the own column (later particles of cells cz, cz+1), the next x1
                    # column. One loop body (no helper taking the arrays: in this loop the
                    # reference counts of array arguments would cost more than the distances).
                    for run in range(5):
                        if run < 3:
                            cx2 = u0 + run - 1
                            m = m0
                            if cx2 < 0:
                                cx2 += nc
                                m -= 1
                            elif cx2 >= nc:
                                cx2 -= nc
                                m += 1
                            b0 = (cx2 * nc + cy2) * nz + cz
                            lo = start[b0]
                            hi = start[b0 + 3]
                            y0 = xi0 - (sh1 + m * L)
                            y1 = xi1 - sh2
                        elif run == 3:
                            lo = s + 1
                            hi = start[own + 2]
                            y0 = xi0
                            y1 = xi1
                        else:
                            cx2 = cxi + 1
                            sh = 0.0
                            if cx2 == nc:
                                cx2 = 0
                                sh = L
                            b0 = (cx2 * nc + cy) * nz + cz
                            lo = start[b0]
                            hi = start[b0 + 3]
                            y0 = xi0 - sh
                            y1 = xi1
                        for bb in range(lo, hi):
                            r1 = y0 - s0[bb]
                            r2 = y1 - s1[bb]
                            r3 = xi2 - s2[bb]
                            if r1 * r1 + r2 * r2 + r3 * r3 < cut2:
                                if npair < cap:
                                    j = sid[bb]
                                    if i < j:
                                        pi[npair] = i
                                        pj[npair] = j
                                    else:
                                        pi[npair] = j
                                        pj[npair] = i
                                npair += 1
    return npair


@njit(**JIT_FLAGS)
def build_pair_list(x, L, delta, cutoff):
    """All pairs i < j with sheared minimum-image distance ``< cutoff``; returns (pair_i, pair_j).

    Cell list sorted by cell (counting sort) for memory locality; pairs in the order found.

    x : wrapped positions (N, 3). [a]
    L : box side. [a]
    delta : Lees-Edwards offset at the build time. [a]
    cutoff : pair distance, at most L/3. [a]
    """
    N = x.shape[0]
    cap = 8 * N + 16
    pi = np.empty(cap, dtype=np.int64)
    pj = np.empty(cap, dtype=np.int64)
    npair = _scan_pairs(x, L, delta, cutoff, pi, pj)
    if npair > cap:
        pi = np.empty(npair, dtype=np.int64)
        pj = np.empty(npair, dtype=np.int64)
        npair = _scan_pairs(x, L, delta, cutoff, pi, pj)
    return pi[:npair].copy(), pj[:npair].copy()


def brute_force_pairs(x, L, delta, cutoff):
    """Reference O(N^2) pair list (numpy): set of (i, j), i < j, within ``cutoff``."""
    from sheardiff.sim.box import min_image_array

    N = x.shape[0]
    iu, ju = np.triu_indices(N, 1)
    r, _ = min_image_array(x[iu] - x[ju], delta, L)
    close = np.einsum("ij,ij->i", r, r) < cutoff * cutoff
    return set(zip(iu[close].tolist(), ju[close].tolist()))
