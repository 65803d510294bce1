"""State.subset: the particles of a subset as a state of their own."""
import numpy as np

from sheardiff.sim import engine
from sheardiff.spec import RunSpec


def _advanced_state():
    p = RunSpec.from_inputs(dict(St=5, phi=0.15, L=16.0, T0=8.0)).params
    return engine.advance(engine.init(p), p, 20)


def test_subset_takes_the_particles_in_the_order_given_with_fresh_book_keeping():
    s = _advanced_state()
    idx = np.arange(s.N)[::-3][: s.N // 4]  # every third, backwards
    sub = s.subset(idx)
    assert sub.N == idx.size
    for name in ("x", "v", "disp", "collisions", "last_collision"):
        assert np.array_equal(getattr(sub, name), getattr(s, name)[idx])
    assert (sub.time, sub.step, sub.dt) == (s.time, s.step, s.dt)
    assert sub.n_collisions == 0 and sub.energy_loss == 0.0 and not sub.virial.any()
    assert sub.nlist is None and sub.perm is None
    sub.x[0, 0] += 1.0  # a copy, not a view
    assert s.x[idx[0], 0] != sub.x[0, 0]


def test_subset_renumbers_latest_partners_and_drops_those_outside():
    s = _advanced_state()
    assert np.sum(s.last_partner >= 0) > s.N // 2  # most particles have collided
    idx = np.arange(0, s.N, 2)
    sub = s.subset(idx)
    for r, i in enumerate(idx):
        j = s.last_partner[i]
        if j >= 0 and j % 2 == 0:
            assert idx[sub.last_partner[r]] == j  # the same particle, by its new number
        else:
            assert sub.last_partner[r] == -1
    assert np.any(sub.last_partner >= 0) and np.any((s.last_partner[idx] >= 0) & (sub.last_partner == -1))
