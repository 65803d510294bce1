"""Binary hard-sphere collision rule (docs/theory.md, section 2) and exact contact times."""
import numpy as np
import pytest

from sheardiff.sim.collide import collide, contact_time


def _pair(rng):
    k = rng.normal(size=3)
    k /= np.linalg.norm(k)
    vA = rng.normal(size=3)
    vB = rng.normal(size=3)
    g = vA - vB
    if g @ k > 0:  # make them approach
        vA, vB = vB, vA
        g = -g
    return k, vA, vB, g


@pytest.mark.parametrize("e", [1.0, 0.8, 0.3])
def test_collision_conserves_momentum_and_loses_energy_as_predicted(e):
    rng = np.random.default_rng(4)
    for _ in range(50):
        k, vA, vB, g = _pair(rng)
        a, b = vA.copy(), vB.copy()
        gk, loss = collide(a, b, k, g, e)
        np.testing.assert_allclose(a + b, vA + vB, atol=1e-14)
        ke0 = 0.5 * (vA @ vA + vB @ vB)
        ke1 = 0.5 * (a @ a + b @ b)
        assert gk < 0
        np.testing.assert_allclose(ke0 - ke1, 0.25 * (1 - e * e) * gk * gk, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(loss, ke0 - ke1, rtol=1e-12, atol=1e-14)
        # normal relative velocity reversed and scaled by e, tangential unchanged
        g1 = a - b
        np.testing.assert_allclose(g1 @ k, -e * gk, rtol=1e-12)
        np.testing.assert_allclose(g1 - (g1 @ k) * k, g - gk * k, atol=1e-13)


def test_receding_pair_is_unchanged():
    k = np.array([1.0, 0.0, 0.0])
    vA = np.array([1.0, 0.3, 0.0])
    vB = np.array([-1.0, 0.0, 0.2])
    a, b = vA.copy(), vB.copy()
    gk, loss = collide(a, b, k, vA - vB, 0.9)
    assert gk > 0 and loss == 0.0
    np.testing.assert_array_equal(a, vA)
    np.testing.assert_array_equal(b, vB)


def test_contact_time_is_the_first_root():
    rng = np.random.default_rng(7)
    for _ in range(100):
        r = rng.normal(size=3) * 3
        r *= (2.5 + rng.random() * 3) / np.linalg.norm(r)
        g = -r * rng.random() + rng.normal(size=3) * 0.5
        t = contact_time(*r, *g)
        if np.isfinite(t):
            assert t > 0
            np.testing.assert_allclose(np.linalg.norm(r + g * t), 2.0, rtol=1e-12)
            ts = np.linspace(0, t, 50)[:-1]
            assert np.all(np.linalg.norm(r[None] + g[None] * ts[:, None], axis=1) > 2.0)
        else:
            ts = np.linspace(0, 100, 20001)
            assert np.all(np.linalg.norm(r[None] + g[None] * ts[:, None], axis=1) > 2.0 - 1e-9)


def test_contact_time_overlap_and_approaching_is_immediate():
    assert contact_time(1.9999999999, 0.0, 0.0, -1.0, 0.0, 0.0) == 0.0
    assert np.isinf(contact_time(1.9999999999, 0.0, 0.0, 1.0, 0.0, 0.0))


def test_the_shell_event_bound_never_hides_an_event_inside_the_window():
    """Straight flights: ``_shell_event_time`` skips the root when ``e^2 + 2|e.w| S + w^2 S^2``
    stays inside the shell; then ``|e + w t| < delta`` on all of ``[0, S]`` (dense scan), and
    otherwise it is the exact root of :func:`sheardiff.sim.nlist.shell_root`."""
    from sheardiff.sim.collide import _shell_event_time
    from sheardiff.sim.nlist import excursion_of, shell_root

    rng = np.random.default_rng(3)
    delta, gamma = 0.5, 1.0
    n_skipped = 0
    for _ in range(400):
        x2, v1, v2, v3 = rng.uniform(0, 1), *rng.normal(0, 0.2, 3)
        P = rng.normal(0, 0.2, 3)
        R = P - rng.normal(0, 0.1, 3)
        q = rng.normal(0, 0.05)
        S = rng.uniform(0.01, 1.0)
        t = _shell_event_time(x2, v1, v2, v3, *P, *R, q, gamma, delta, False, S, 0.0)
        e1, e2, e3, w1, w2, w3 = excursion_of(x2, v1, v2, v3, *P, *R, q, gamma)
        if np.isinf(t):
            n_skipped += 1
            ts = np.linspace(0.0, S, 2001)
            r = np.sqrt((e1 + w1 * ts) ** 2 + (e2 + w2 * ts) ** 2 + (e3 + w3 * ts) ** 2)
            assert np.all(r < delta)
        else:
            assert t == shell_root(e1, e2, e3, w1, w2, w3, delta)
    assert 100 < n_skipped < 300, n_skipped  # both branches are exercised


@pytest.mark.parametrize("n", [0, 1, 2, 4, 5, 6, 17, 64, 1000])
def test_calendar_heapify_orders_a_four_ary_heap_whose_keys_are_the_event_times(n):
    """Floyd's build: every slot's time is not later than its four children's, ``key`` holds the
    times in heap order and ``pos`` inverts ``heap``; popping the root repeatedly (a reference
    sift-down in Python) yields the times in sorted order. Ties and ``inf`` included."""
    from sheardiff.sim.collide import calendar_heapify

    rng = np.random.default_rng(n)
    N = n + 7  # particles outside the heap too
    ct = np.round(rng.random(N), 2)  # ties
    ct[rng.random(N) < 0.1] = np.inf
    members = rng.permutation(N)[:n]
    heap = np.arange(N)
    heap[:n] = members
    pos = np.full(N, -1)
    pos[members] = np.arange(n)
    key = np.full(N, np.nan)
    calendar_heapify(ct, heap, key, pos, n)
    assert sorted(heap[:n].tolist()) == sorted(members.tolist())
    np.testing.assert_array_equal(key[:n], ct[heap[:n]])
    np.testing.assert_array_equal(pos[heap[:n]], np.arange(n))
    for k in range(1, n):
        assert key[(k - 1) // 4] <= key[k]
    # pop everything with a plain reference sift-down: the sorted times come out
    h, out = list(key[:n]), []
    while h:
        out.append(h[0])
        last = h.pop()
        if h:
            h[0], k = last, 0
            while True:
                kids = [c for c in range(4 * k + 1, min(4 * k + 5, len(h)))]
                if not kids:
                    break
                c = min(kids, key=lambda c: h[c])
                if h[c] >= h[k]:
                    break
                h[k], h[c], k = h[c], h[k], c
    np.testing.assert_array_equal(out, np.sort(ct[members]))
