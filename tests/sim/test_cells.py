"""Pair list within a cutoff or a swept reach (Lees-Edwards aware) and the singular value of the shear map."""
import numpy as np
import pytest

from sheardiff.sim.cells import (
    brute_force_pairs,
    n_cells,
    pair_rows,
    sigma_min,
    swept_dist2,
)
from sheardiff.sim.nlist import sort_order
from sheardiff.sim.seed import random_sequential_addition


def build_pair_list(x, L, delta, cutoff, reach=None, s_lo=0.0, s_hi=0.0):
    """(pair_i, pair_j), i < j, read from the rows of :func:`pair_rows` (enlarged until they fit);
    ``reach`` defaults to ``cutoff`` (with ``s_lo = s_hi = 0``: the pairs within the cutoff)."""
    reach = cutoff if reach is None else reach
    N = x.shape[0]
    nn = np.zeros(N, dtype=np.int64)
    nbr = np.empty((N, 16), dtype=np.int32)
    need = pair_rows(x, L, delta, cutoff, nbr, nn, reach, s_lo, s_hi)
    if need > nbr.shape[1]:
        nbr = np.empty((N, need), dtype=np.int32)
        pair_rows(x, L, delta, cutoff, nbr, nn, reach, s_lo, s_hi)
    i = np.repeat(np.arange(N), nn)
    j = np.concatenate([nbr[k, :nn[k]] for k in range(N)]).astype(np.int64)
    keep = i < j
    return i[keep], j[keep]


def _in_cell_order(x, L, cutoff):
    return np.ascontiguousarray(x[sort_order(x, L, n_cells(L, cutoff))])


@pytest.mark.parametrize("in_cell_order", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("L", [7.8, 12.0, 15.3])
def test_pair_list_equals_brute_force(seed, L, in_cell_order):
    """Particles in any order (scanned from a sorted copy) and in cell order (scanned in place)."""
    rng = np.random.default_rng(seed)
    N = int(0.3 * L**3 / 4.18879)
    x = random_sequential_addition(N, L, rng)
    cutoff = 2.6
    if in_cell_order:
        x = _in_cell_order(x, L, cutoff)
    for delta in (0.0, rng.random() * L, L - 1e-3, 0.5 * L):
        pi, pj = build_pair_list(x, L, delta, cutoff)
        got = set(zip(pi.tolist(), pj.tolist()))
        assert len(got) == len(pi)  # no duplicates
        assert got == brute_force_pairs(x, L, delta, cutoff)


@pytest.mark.parametrize("in_cell_order", [False, True])
@pytest.mark.parametrize("s_lo, s_hi", [(0.0, 0.125), (0.05, 0.3), (0.2, 0.2), (0.0, 0.6)])
def test_swept_pair_list_equals_brute_force(s_lo, s_hi, in_cell_order):
    """The pairs whose separation comes within the reach under the shear map at some strain of the
    window: the cell scan (cells from the bound reach / sigma_min(s_hi)) against the O(N^2)
    vertex form, at Lees-Edwards offsets anywhere; a subset of the pairs within the bound."""
    rng = np.random.default_rng(int(100 * (s_lo + s_hi)))
    L, reach = 15.3, 2.45
    cutoff = reach / sigma_min(s_hi) * (1.0 + 1e-9)
    N = int(0.3 * L**3 / 4.18879)
    x = random_sequential_addition(N, L, rng)
    if in_cell_order:
        x = _in_cell_order(x, L, cutoff)
    for delta in (0.0, rng.random() * L, 0.5 * L):
        pi, pj = build_pair_list(x, L, delta, cutoff, reach, s_lo, s_hi)
        got = set(zip(pi.tolist(), pj.tolist()))
        assert len(got) == len(pi)
        assert got == brute_force_pairs(x, L, delta, reach, s_lo, s_hi)
        bound = brute_force_pairs(x, L, delta, cutoff)
        assert got <= bound and (s_hi == 0.0 or len(got) < len(bound))


def test_swept_distance_is_the_least_sheared_distance_over_the_window():
    """``swept_dist2`` against a dense grid of strains (never above the grid's least value, and
    above it by at most the grid's resolution), and the plain distance to the bit for a window at
    strain 0."""
    rng = np.random.default_rng(7)
    s_grid_n = 4001
    for _ in range(400):
        r = rng.normal(size=3) * 3.0
        s_lo = rng.random() * 0.5
        s_hi = s_lo + rng.random() * rng.choice([0.0, 0.3, 1.0])
        got = swept_dist2(r[0], r[1], r[2], s_lo, s_hi)
        s = np.linspace(s_lo, s_hi, s_grid_n)
        grid = (r[0] + s * r[1]) ** 2 + r[1] ** 2 + r[2] ** 2
        assert got <= grid.min() * (1 + 1e-14) + 1e-14
        step = (s_hi - s_lo) / (s_grid_n - 1)
        assert grid.min() - got <= (abs(r[1]) * step) ** 2 + 1e-12
        assert swept_dist2(r[0], r[1], r[2], 0.0, 0.0) == r[0] * r[0] + r[1] * r[1] + r[2] * r[2]


def test_sigma_min_is_the_smallest_singular_value():
    for s in (0.0, 0.1, 0.5, 1.7):
        S = np.array([[1, s, 0], [0, 1, 0], [0, 0, 1.0]])
        np.testing.assert_allclose(sigma_min(s), np.linalg.svd(S, compute_uv=False).min(), rtol=1e-12)


@pytest.mark.parametrize("in_cell_order", [False, True])
@pytest.mark.parametrize("L", [7.8, 12.0])
def test_pair_list_equals_brute_force_for_particles_on_cell_faces(L, in_cell_order):
    """Coordinates exactly on cell faces, at 0 and just below L (binning roundoff, ghost cells,
    images across every face), with Lees-Edwards offsets that put the shifted row anywhere."""
    rng = np.random.default_rng(11)
    cutoff = 2.5  # below the cell side, so that no pair sits exactly at the cutoff
    w = L / n_cells(L, cutoff)
    faces = np.concatenate([np.arange(0.0, L - 1e-9, w), [L - 1e-13, L - 1e-7, 1e-13, w - 1e-13]])
    x = rng.choice(faces, size=(300, 3))
    x[::3] += rng.random((100, 3)) * 0.1  # some off the faces
    x %= L
    if in_cell_order:
        x = _in_cell_order(x, L, cutoff)
    for delta in (0.0, w, L - 1e-13, 0.37 * L, rng.random() * L):
        pi, pj = build_pair_list(x, L, delta, cutoff)
        got = set(zip(pi.tolist(), pj.tolist()))
        assert len(got) == len(pi)
        assert got == brute_force_pairs(x, L, delta, cutoff)


@pytest.mark.parametrize("in_cell_order", [False, True])
def test_pair_rows_report_a_row_beyond_the_capacity_and_fill_it_when_enlarged(in_cell_order):
    """A capacity too small: the longest row is returned, the rows are cut at the capacity (their
    first entries as in the full rows) and ``nn`` counts every neighbour; enlarged, every row is
    the brute-force neighbour set (symmetric)."""
    rng = np.random.default_rng(5)
    L, cutoff = 12.0, 3.5
    x = rng.random((500, 3)) * L
    if in_cell_order:
        x = _in_cell_order(x, L, cutoff)
    delta = 0.4 * L
    N = len(x)
    nn = np.zeros(N, dtype=np.int64)
    small = np.full((N, 3), -7, dtype=np.int32)
    need = pair_rows(x, L, delta, cutoff, small, nn, cutoff, 0.0, 0.0)
    assert need == nn.max() > 3
    counts = nn.copy()
    full = np.zeros((N, need), dtype=np.int32)
    assert pair_rows(x, L, delta, cutoff, full, nn, cutoff, 0.0, 0.0) == need
    np.testing.assert_array_equal(nn, counts)
    for i in range(N):
        k = min(nn[i], 3)
        np.testing.assert_array_equal(small[i, :k], full[i, :k])
        assert np.all(small[i, k:] == -7)  # nothing written beyond the row
    pairs = {(i, int(j)) for i in range(N) for j in full[i, : nn[i]]}
    assert all((j, i) in pairs for i, j in pairs)
    assert {(i, j) for i, j in pairs if i < j} == brute_force_pairs(x, L, delta, cutoff)
