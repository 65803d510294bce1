"""Cell list and Lees-Edwards-aware pair list within a reach (used for the global neighbour-list
build of :mod:`.nlist`).

Pair list: every pair (i < j) whose sheared minimum-image separation ``r`` comes closer than
``reach`` under the shear map ``S(s) = I + s e1 e2^T`` for some strain ``s`` of a window
(:func:`swept_dist2`; a window of zero width is the plain distance), found from a cell list (cells
of side ``w >= cutoff``, a bound on ``|r|``, at least 3 per side) with a half stencil (14 cells).
For the neighbour row across the x2 boundary the x1 cells are taken around the particle's x1
shifted by ``-delta`` (the images of that row are displaced by the Lees-Edwards offset). The
particles are scanned in cell order (x1 slowest, the order of :func:`.nlist.sort_order`): in
place when they are already in that order (the engine sorts them at every global rebuild), else
from a sorted copy; each particle tests five runs of candidates (split in two at the ends of an
x3 column), each at one fixed image shift (see :func:`_scan_rows`). The pairs go straight into
the neighbour rows (:func:`pair_rows`), in the order found.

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


@njit(inline="always", **JIT_FLAGS)
def swept_dist2(r1, r2, r3, s_lo, s_hi):
    """``min over s in [s_lo, s_hi]`` of ``|S(s) r|^2 = (r1 + s r2)^2 + r2^2 + r3^2``: the closest a
    frozen-frame separation ``r`` comes under the affine shear while the strain sweeps the
    window (the swept criterion of :mod:`.nlist`). [a^2]

    ``r1 + s r2`` is linear in ``s``: its square is smallest at an end of the window unless it
    changes sign inside (then 0). With ``s_lo = s_hi = 0`` this is ``r1^2 + r2^2 + r3^2`` to the bit.
    """
    u = r1 + s_lo * r2
    w = r1 + s_hi * r2
    m = u * u if u * u < w * w else w * w
    if u * w <= 0.0:
        m = 0.0
    return m + r2 * r2 + r3 * r3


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
def _cell_starts(x, L, nc, start):
    """Count the particles of every cell (index ``(c1 nc + c2) nc + c3``, x1 slowest, the order
    of :func:`.nlist.sort_order`) into ``start[1:]`` and prefix-sum them, so that cell ``c``
    holds the sorted positions ``start[c] .. start[c+1]``; ``start`` has ``nc^3 + 1`` entries.
    Returns True when ``x`` is already in cell order (then those positions are the indices). [-]
    """
    w = L / nc
    start[:] = 0
    prev = 0
    in_order = True
    for i in range(x.shape[0]):
        c = (_bin(x[i, 0], w, nc) * nc + _bin(x[i, 1], w, nc)) * nc + _bin(x[i, 2], w, nc)
        if c < prev:
            in_order = False
        prev = c
        start[c + 1] += 1
    for c in range(nc * nc * nc):
        start[c + 1] += start[c]
    return in_order


@njit(**JIT_FLAGS)
def _gather_by_cell(x, L, nc, start, xs, sid):
    """Stable counting sort of ``x`` by cell into ``xs`` (positions) and ``sid`` (indices), with
    the cell starts of :func:`_cell_starts`."""
    w = L / nc
    fill = start[:-1].copy()
    for i in range(x.shape[0]):
        c = (_bin(x[i, 0], w, nc) * nc + _bin(x[i, 1], w, nc)) * nc + _bin(x[i, 2], w, nc)
        k = fill[c]
        fill[c] += 1
        xs[k, 0] = x[i, 0]
        xs[k, 1] = x[i, 1]
        xs[k, 2] = x[i, 2]
        sid[k] = i


@njit(**JIT_FLAGS)
def _scan_rows(xs, sid, start, nc, L, delta, reach, s_lo, s_hi, nbr, nn, buf):
    """Enter every pair whose swept distance (:func:`swept_dist2`, strains ``s_lo .. s_hi``) is
    below ``reach`` in both rows of ``nbr``/``nn`` (``nn`` zero on entry), in the order the scan
    finds them; a row longer than the capacity is counted in ``nn`` but not written. The cells
    (``nc`` per side, side ``L/nc``) must hold every such pair within the half stencil: side at
    least ``reach / sigma_min(max(|s_lo|, |s_hi|))`` (:func:`pair_rows`).

    ``xs`` are the positions in cell order (cells of :func:`_cell_starts`), ``sid`` their
    particle indices (the rows). The cells ``cz-1, cz, cz+1`` of a column are one run of ``xs``
    except at the ends of the column, where the run is two parts: the cell across the x3 boundary
    is taken with its image shift ``-L`` or ``+L`` added to the candidate's x3 (the same
    arithmetic as a ghost copy). The image shift of a column (``-L, 0, +L`` in x1 for a wrapped
    column; ``L`` in x2 and ``delta`` in x1 across the Lees-Edwards boundary) is subtracted from
    particle i once. The candidates of particle i are tested without a branch (their positions
    go to ``buf``, the count advances by the test), then its pairs are entered.
    """
    cap = nbr.shape[1]
    reach2 = reach * reach
    w = L / nc
    # half stencil: the 9 cells of the row above (x1 shifted by -delta across the top boundary),
    # the 4 "forward" cells of the own row and the own cell (later particles only); with at least
    # 3 cells per side every unordered pair is visited exactly once
    for cxi in range(nc):
        for cy in range(nc):
            for cz in range(nc):
                own = (cxi * nc + cy) * nc + cz
                for s in range(start[own], start[own + 1]):
                    xi0 = xs[s, 0]
                    xi1 = xs[s, 1]
                    xi2 = xs[s, 2]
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
                    m = 0
                    for run in range(5):
                        if run < 3:
                            cx2 = u0 + run - 1
                            mm = m0
                            if cx2 < 0:
                                cx2 += nc
                                mm -= 1
                            elif cx2 >= nc:
                                cx2 -= nc
                                mm += 1
                            base = (cx2 * nc + cy2) * nc
                            y0 = xi0 - (sh1 + mm * L)
                            y1 = xi1 - sh2
                        elif run == 3:
                            base = own - cz
                            y0 = xi0
                            y1 = xi1
                        else:
                            cx2 = cxi + 1
                            sh = 0.0
                            if cx2 == nc:
                                cx2 = 0
                                sh = L
                            base = (cx2 * nc + cy) * nc
                            y0 = xi0 - sh
                            y1 = xi1
                        for part in range(2):
                            zs = 0.0
                            if part == 0:
                                if run == 3:  # later particles of the own cell, and cell cz+1
                                    lo = s + 1
                                    hi = start[base + min(cz + 2, nc)]
                                elif cz == 0:  # cell nc-1 below the x3 boundary
                                    lo = start[base + nc - 1]
                                    hi = start[base + nc]
                                    zs = -L
                                else:
                                    lo = start[base + cz - 1]
                                    hi = start[base + min(cz + 2, nc)]
                            else:
                                if cz == nc - 1:  # cell 0 above the x3 boundary
                                    lo = start[base]
                                    hi = start[base + 1]
                                    zs = L
                                elif cz == 0 and run != 3:
                                    lo = start[base]
                                    hi = start[base + 2]
                                else:
                                    continue
                            for bb in range(lo, hi):
                                r1 = y0 - xs[bb, 0]
                                r2 = y1 - xs[bb, 1]
                                r3 = xi2 - (xs[bb, 2] + zs)
                                buf[m] = bb
                                m += swept_dist2(r1, r2, r3, s_lo, s_hi) < reach2
                    i = sid[s]
                    for k in range(m):
                        j = sid[buf[k]]
                        a = nn[i]
                        if a < cap:
                            nbr[i, a] = j
                        nn[i] = a + 1
                        b = nn[j]
                        if b < cap:
                            nbr[j, b] = i
                        nn[j] = b + 1


@njit(**JIT_FLAGS)
def pair_rows(x, L, delta, cutoff, nbr, nn, reach, s_lo, s_hi):
    """Rows of the pair list: ``nbr[i, :nn[i]]`` are the ``j`` whose sheared minimum-image
    separation ``r`` to ``i`` comes closer than ``reach`` under the shear map ``S(s)`` for some
    strain in ``[s_lo, s_hi]`` (:func:`swept_dist2`; ``s_lo = s_hi = 0``: the distance), each pair
    entered in both rows in the order of the scan (:func:`_scan_rows`). Returns the longest row;
    when it exceeds the capacity ``nbr.shape[1]`` the rows are cut there (``nn`` still counts
    them all): enlarge ``nbr`` and call again. [-]

    When ``x`` is in cell order (:func:`.nlist.sort_order` with the same cells, as after the
    engine's spatial sort) the scan reads it in place; otherwise a sorted copy is made first.

    x : wrapped positions (N, 3). [a]
    L : box side. [a]
    delta : Lees-Edwards offset at the build time. [a]
    cutoff : smallest side of the cells, at most L/3 and at least ``reach / sigma_min(max(|s_lo|,
        |s_hi|))`` (every listed ``r`` is shorter: ``|S(s) r| >= sigma_min(s) |r|``). [a]
    reach : largest swept distance of a listed pair. [a]
    s_lo, s_hi : the strain window, ``s_lo <= s_hi``. [-]
    nbr : rows, (N, capacity) int32 (written); nn : row lengths, (N,) (written). [-]
    """
    N = x.shape[0]
    nc = n_cells(L, cutoff)
    start = np.empty(nc * nc * nc + 1, dtype=np.int64)
    if _cell_starts(x, L, nc, start):
        xs = x
        sid = np.arange(N)
    else:
        xs = np.empty((N, 3))
        sid = np.empty(N, dtype=np.int64)
        _gather_by_cell(x, L, nc, start, xs, sid)
    nn[:] = 0
    buf = np.empty(N, dtype=np.int64)
    _scan_rows(xs, sid, start, nc, L, delta, reach, s_lo, s_hi, nbr, nn, buf)
    need = 0
    for i in range(N):
        need = max(need, nn[i])
    return need


def brute_force_pairs(x, L, delta, cutoff, s_lo=0.0, s_hi=0.0):
    """Reference O(N^2) pair list (numpy): set of (i, j), i < j, whose separation ``r`` comes
    within ``cutoff`` under ``S(s)``, ``s`` in ``[s_lo, s_hi]``: ``|S(s) r|^2`` at the vertex
    ``s = -r1/r2`` of the parabola, clipped to the window (an independent form of
    :func:`swept_dist2`)."""
    from sheardiff.sim.box import min_image_array

    N = x.shape[0]
    iu, ju = np.triu_indices(N, 1)
    r, _ = min_image_array(x[iu] - x[ju], delta, L)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s_star = np.clip(np.where(r[:, 1] != 0.0, -r[:, 0] / r[:, 1], s_lo), s_lo, s_hi)
    r[:, 0] += s_star * r[:, 1]
    close = np.einsum("ij,ij->i", r, r) < cutoff * cutoff
    return set(zip(iu[close].tolist(), ju[close].tolist()))
