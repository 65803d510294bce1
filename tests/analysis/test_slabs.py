import numpy as np

from sheardiff.analysis.slabs import add_slab_sums


def test_slab_sums_equal_numpy_bincount_including_the_box_edges():
    rng = np.random.default_rng(1)
    L, nb, N = 7.0, 5, 3000
    x2 = rng.uniform(0, L, N)
    x2[:3] = [0.0, L, L - 1e-15]  # edges land in the first/last slab
    C = rng.normal(size=(N, 3))
    count, sx, s1, scc = np.zeros(nb), np.zeros(nb), np.zeros(nb), np.zeros((nb, 3, 3))
    add_slab_sums(x2, C, L, count, sx, s1, scc)
    add_slab_sums(x2, C, L, count, sx, s1, scc)  # accumulates
    b = np.clip((x2 * nb / L).astype(int), 0, nb - 1)
    np.testing.assert_array_equal(count, 2 * np.bincount(b, minlength=nb))
    np.testing.assert_allclose(sx, 2 * np.bincount(b, weights=x2, minlength=nb), rtol=1e-12)
    np.testing.assert_allclose(s1, 2 * np.bincount(b, weights=C[:, 0], minlength=nb), rtol=1e-12)
    for i in range(3):
        for j in range(3):
            ref = 2 * np.bincount(b, weights=C[:, i] * C[:, j], minlength=nb)
            np.testing.assert_allclose(scc[:, i, j], ref, rtol=1e-11, atol=1e-12)


def test_batch_slab_sums_equal_the_per_sample_sums_to_the_bit():
    from sheardiff.analysis.slabs import add_slab_sums_batch

    rng = np.random.default_rng(2)
    L, nb, n, N = 9.0, 6, 5, 400
    x2 = rng.uniform(0, L, (n, N))
    C = rng.normal(size=(n, N, 3))
    one = [np.zeros(nb), np.zeros(nb), np.zeros(nb), np.zeros((nb, 3, 3))]
    for k in range(n):
        add_slab_sums(x2[k], C[k], L, *one)
    batch = [np.zeros(nb), np.zeros(nb), np.zeros(nb), np.zeros((nb, 3, 3))]
    add_slab_sums_batch(x2, C, L, *batch)
    for a, b in zip(one, batch):
        np.testing.assert_array_equal(a, b)
    assert one[0].sum() == n * N
