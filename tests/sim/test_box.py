"""Lees-Edwards box: sheared minimum image, velocity shift, wrapping (paper section II)."""
import numpy as np

from sheardiff.sim.box import le_offset, min_image, min_image_array, wrap_all


def _brute_image(xa, xb, va, vb, L, delta, gamma):
    best = None
    for n2 in range(-2, 3):
        for n1 in range(-3, 4):
            for n3 in range(-2, 3):
                img = xb + np.array([n1 * L + n2 * delta, n2 * L, n3 * L])
                r = xa - img
                if best is None or r @ r < best[0] @ best[0]:
                    best = (r, va - (vb + np.array([n2 * gamma * L, 0, 0])))
    return best


def test_min_image_matches_brute_force_over_images():
    rng = np.random.default_rng(3)
    L, gamma = 10.0, 1.0
    for _ in range(300):
        delta = rng.random() * L
        xa, xb = rng.random(3) * L, rng.random(3) * L
        if rng.random() < 0.5:  # straddle the x2 boundary
            xa[1] = L - rng.random() * 1.5
            xb[1] = rng.random() * 1.5
        va, vb = rng.normal(size=3), rng.normal(size=3)
        va[0] += gamma * xa[1]
        vb[0] += gamma * xb[1]
        r_ref, g_ref = _brute_image(xa, xb, va, vb, L, delta, gamma)
        if np.linalg.norm(r_ref) > 0.45 * L:  # ambiguous images, not needed by the engine
            continue
        r1, r2, r3, k2 = min_image(*(xa - xb), delta, L)
        np.testing.assert_allclose([r1, r2, r3], r_ref, atol=1e-12)
        g = va - vb
        g[0] -= k2 * gamma * L
        np.testing.assert_allclose(g, g_ref, atol=1e-12)
        ra, _ = min_image_array((xa - xb)[None], delta, L)
        np.testing.assert_allclose(ra[0], r_ref, atol=1e-12)


def test_straddling_pair_relative_velocity_is_the_shear_difference():
    # two particles at rest in the fluid, across the x2 boundary: g1 = gamma * r2
    L, gamma, delta = 12.0, 1.0, 4.3
    xa = np.array([5.0, L - 0.5, 1.0])
    xb = np.array([5.0 - delta + 0.2, 0.5, 1.0])
    va = np.array([gamma * xa[1], 0, 0])
    vb = np.array([gamma * xb[1], 0, 0])
    r1, r2, r3, k2 = min_image(*(xa - xb), delta, L)
    assert k2 == 1
    np.testing.assert_allclose([r1, r2, r3], [-0.2, -1.0, 0.0], atol=1e-12)
    g1 = va[0] - vb[0] - k2 * gamma * L
    np.testing.assert_allclose(g1, gamma * r2, atol=1e-12)


def test_wrap_keeps_peculiar_velocity_and_pair_geometry():
    rng = np.random.default_rng(5)
    L, gamma = 9.0, 1.0
    delta = le_offset(3.37, L)
    x = rng.random((200, 3)) * L * 3 - L
    v = rng.normal(size=(200, 3))
    v[:, 0] += gamma * x[:, 1]
    C0 = v.copy()
    C0[:, 0] -= gamma * x[:, 1]
    x0 = x.copy()
    v0 = v.copy()
    wrap_all(x, v, delta, L, gamma)
    assert np.all((x >= 0) & (x < L))
    C = v.copy()
    C[:, 0] -= gamma * x[:, 1]
    np.testing.assert_allclose(C, C0, atol=1e-12)
    # pair separations and relative velocities are unchanged by wrapping
    for a, b in [(0, 1), (2, 3), (10, 50), (7, 199)]:
        r_before = min_image(*(x0[a] - x0[b]), delta, L)
        r_after = min_image(*(x[a] - x[b]), delta, L)
        np.testing.assert_allclose(r_before[:3], r_after[:3], atol=1e-11)
        g_before = v0[a, 0] - v0[b, 0] - r_before[3] * gamma * L
        g_after = v[a, 0] - v[b, 0] - r_after[3] * gamma * L
        np.testing.assert_allclose(g_before, g_after, atol=1e-11)


def test_le_offset_is_strain_mod_one_times_L():
    np.testing.assert_allclose(le_offset(2.25, 8.0), 2.0)
    np.testing.assert_allclose(le_offset(0.0, 8.0), 0.0)
