"""Encounters (sim/collide.is_encounter): a pair held together by the shear chatters, and how often
depends on the integrator and dt; the number of encounters does not (docs/theory.md, "Exact flights")."""
import numpy as np
import pytest

from sheardiff.params import SimParams
from sheardiff.sim import engine
from sheardiff.sim.collide import is_encounter


def test_repeats_of_a_pair_whose_latest_collisions_were_with_each_other_are_not_encounters():
    last = {0: -1, 1: -1, 2: -1}
    flags = []
    for a, b in [(0, 1), (0, 1), (1, 0), (0, 2), (0, 1), (1, 2), (1, 2), (0, 1)]:
        flags.append(is_encounter(last[a], last[b], a, b))
        last[a], last[b] = b, a
    assert flags == [True, False, False, True, True, True, False, True]


def _counts(integrator, dt, phi, warm, window, L=48.0):
    p = SimParams(St=1.0, phi=phi, L=L, seed=0)
    s = engine.init(p)
    s = engine.advance(s, p, int(round(warm / p.dt)))
    q = SimParams(St=1.0, phi=phi, L=L, seed=0, integrator=integrator, dt=dt)
    s0 = engine.restep(s, dt)
    s1 = engine.advance(s0, q, int(round(window / s0.dt)))
    return s1.n_collisions - s.n_collisions, s1.n_encounters - s.n_encounters


@pytest.mark.parametrize("phi,chatter", [(0.05, True), (0.15, False)])
def test_encounters_do_not_depend_on_the_integrator_or_the_time_step(phi, chatter):
    """St = 1 (quenched): at phi = 0.05 pairs in the compressional quadrant collide many times
    per encounter, and the exact flights resolve more of it than the split steps; the number of
    encounters agrees within its statistics."""
    window = 150.0 if phi < 0.1 else 30.0
    runs = {(i, dt): _counts(i, dt, phi, 20.0, window) for i, dt in
            [("exact", 0.1), ("split", 0.025), ("split", 0.1)]}
    enc = np.array([e for _, e in runs.values()], float)
    assert enc.min() > 3000
    assert enc.max() / enc.min() - 1 < 0.05, runs
    ratio = {k: c / e for k, (c, e) in runs.items()}
    if chatter:
        assert min(ratio.values()) > 1.2, ratio
        assert ratio[("split", 0.025)] > ratio[("split", 0.1)], ratio  # finer steps resolve more repeats
    else:
        assert max(ratio.values()) < 1.1, ratio
