"""Pair list within a cutoff (Lees-Edwards aware) and the singular value of the shear map."""
import numpy as np
import pytest

from sheardiff.sim.cells import brute_force_pairs, build_pair_list, sigma_min
from sheardiff.sim.seed import random_sequential_addition


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("L", [7.8, 12.0, 15.3])
def test_pair_list_equals_brute_force(seed, L):
    rng = np.random.default_rng(seed)
    N = int(0.3 * L**3 / 4.18879)
    x = random_sequential_addition(N, L, rng)
    cutoff = 2.6
    for delta in (0.0, rng.random() * L, L - 1e-3, 0.5 * L):
        pi, pj = build_pair_list(x, L, delta, cutoff)
        got = set(zip(pi.tolist(), pj.tolist()))
        assert len(got) == len(pi)  # no duplicates
        assert got == brute_force_pairs(x, L, delta, cutoff)


def test_sigma_min_is_the_smallest_singular_value():
    for s in (0.0, 0.1, 0.5, 1.7):
        S = np.array([[1, s, 0], [0, 1, 0], [0, 0, 1.0]])
        np.testing.assert_allclose(sigma_min(s), np.linalg.svd(S, compute_uv=False).min(), rtol=1e-12)


@pytest.mark.parametrize("L", [7.8, 12.0])
def test_pair_list_equals_brute_force_for_particles_on_cell_faces(L):
    """Coordinates exactly on cell faces, at 0 and just below L (binning roundoff, ghost cells,
    images across every face), with Lees-Edwards offsets that put the shifted row anywhere."""
    from sheardiff.sim.cells import n_cells

    rng = np.random.default_rng(11)
    cutoff = 2.5  # below the cell side, so that no pair sits exactly at the cutoff
    w = L / n_cells(L, cutoff)
    faces = np.concatenate([np.arange(0.0, L - 1e-9, w), [L - 1e-13, L - 1e-7, 1e-13, w - 1e-13]])
    x = rng.choice(faces, size=(300, 3))
    x[::3] += rng.random((100, 3)) * 0.1  # some off the faces
    x %= L
    for delta in (0.0, w, L - 1e-13, 0.37 * L, rng.random() * L):
        pi, pj = build_pair_list(x, L, delta, cutoff)
        got = set(zip(pi.tolist(), pj.tolist()))
        assert len(got) == len(pi)
        assert got == brute_force_pairs(x, L, delta, cutoff)
