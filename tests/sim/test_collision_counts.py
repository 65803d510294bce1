"""Per-particle collision counters: they add up to twice the collisions and follow the event log."""
import numpy as np

from sheardiff.params import SimParams
from sheardiff.sim import engine


def test_per_particle_collisions_match_the_event_log_across_calls_and_sorting():
    p = SimParams(phi=0.3, St=5.0, L=12.0, T0=1.0, seed=5)
    s = engine.init(p)
    log = {"capacity": 200000}
    s1 = engine.advance(s, p, 30, event_log=log)
    counts = np.bincount(log["pairs"].ravel(), minlength=p.N)
    np.testing.assert_array_equal(s1.collisions, counts)
    s2 = engine.advance(s1, p, 30, event_log=log)  # a second call (global rebuilds, sorting between)
    counts += np.bincount(log["pairs"].ravel(), minlength=p.N)
    np.testing.assert_array_equal(s2.collisions, counts)
    assert s2.collisions.sum() == 2 * s2.n_collisions and s2.n_rebuilds > s1.n_rebuilds
