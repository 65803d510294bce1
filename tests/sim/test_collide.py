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


def _drift_setup(seed=3):
    """A small sheared gas with a fresh pair list and the drift's work storage."""
    from sheardiff.params import SimParams
    from sheardiff.sim import engine
    from sheardiff.sim.box import le_offset
    from sheardiff.sim.cells import effective_skin

    p = SimParams(phi=0.3, St=2.0, e=0.8, L=9.0, T0=4.0, seed=seed, skin=1.0)
    s = engine.init(p)
    N = p.N
    pref, q = s.disp.copy(), np.zeros(N)
    delta = le_offset(0.0, p.L)
    pi, pj, ns, nb = engine._rebuild(s.x, s.disp, pref, q, p.L, delta, effective_skin(p.L, p.skin))
    work = (np.zeros(N), np.zeros(N, dtype=np.int64), np.empty(N, dtype=np.int64), np.empty((N, 10)))
    return p, s, pref, q, (pi, pj, ns, nb), delta, work


def _run_drift(p, x, v, disp, pref, q, lists, delta, work, dt, budget):
    from sheardiff.sim.collide import drift

    N = x.shape[0]
    facc, iacc = np.zeros(2), np.zeros(4, dtype=np.int64)
    ht, hev = np.empty(8), np.empty((8, 4), dtype=np.int64)
    flag, _, _ = drift(x, v, disp, pref, q, np.zeros(N, dtype=np.int64), *lists, dt, delta, p.L,
                       p.shear_rate, p.e, budget, np.zeros((3, 3)), facc, iacc, ht, hev, np.zeros(0),
                       np.zeros((0, 2), dtype=np.int64), 10**6, 1.0 / p.tau_p, 0.5 * dt, 0.0, *work)
    return flag, int(iacc[0])


def test_drift_with_a_stale_list_leaves_every_particle_exactly_as_on_entry():
    """The undo log replaces a full checkpoint: a drift stopped by the pair-list check (here a
    budget too small for the first collision) must restore x, v, P and q bit for bit and leave
    its work storage clean; with a generous budget the same drift succeeds with collisions."""
    from sheardiff.sim.collide import FLAG_STALE_LIST

    p, s, pref, q, lists, delta, work = _drift_setup()
    dt = 0.2
    x, v, disp, q0 = s.x.copy(), s.v.copy(), s.disp.copy(), q.copy()
    flag, _ = _run_drift(p, x, v, disp, pref, q, lists, delta, work, dt, budget=1e-9)
    assert flag == FLAG_STALE_LIST
    np.testing.assert_array_equal(x, s.x)
    np.testing.assert_array_equal(v, s.v)
    np.testing.assert_array_equal(disp, s.disp)
    np.testing.assert_array_equal(q, q0)
    assert not work[0].any() and not work[1].any()  # local times and marks reset
    flag, n_coll = _run_drift(p, x, v, disp, pref, q, lists, delta, work, dt, budget=1e3)
    assert flag == 0 and n_coll > 5
    assert not np.array_equal(v, s.v)
    assert not work[0].any() and not work[1].any()
