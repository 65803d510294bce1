"""Locality of the hard-sphere dynamics, as the engine computes it.

Within one step a particle is moved only by the particles it meets, so a sub-box cut out of the
state (a slab with a halo, the rest of the box left out) must give its particles far from the
cut the same step as the whole box does: to the bit, since the same kernel does the same
arithmetic on them. The particles at the cut lack their outer neighbours and come out wrong:
the check that the sub-box really is missing something. (The premise of an exact parallel step
by slabs, ``benchmarks/domains.py``.) To the bit holds where both runs list every particle afresh
at the step's start, as here (the strain horizon is shorter than a step); where the whole box's
list outlives a step, its shell events fly a few particles from other points and the two agree
to the last place only (St 1, phi 0.05: benchmarks/README.md).
"""
import numpy as np
import pytest

from sheardiff.sim import engine
from sheardiff.spec import RunSpec

L = 96.0
HALO = 16.0  # [a]; errors from the cut reached at most 7-9 a in one step at this point (benchmarks/README.md)


@pytest.fixture(scope="module")
def sheared_state():
    p = RunSpec.from_inputs(dict(St=10, phi=0.15, L=L, T0=40.0)).params  # near its steady T
    return p, engine.advance(engine.init(p), p, 3)


def test_particles_far_from_the_cut_step_as_in_the_whole_box(sheared_state):
    p, s = sheared_state
    whole = engine.advance(s, p, 1)
    out = np.abs(s.x[:, 2] - L / 2) - L / 4  # distance outside the slab [L/4, 3L/4) along the vorticity axis [a]
    idx = np.nonzero(out < HALO)[0]
    cut = engine.advance(s.subset(idx), p, 1)
    assert 2 * (whole.n_collisions - s.n_collisions) / s.N > 1.0  # a step with more than a collision per particle
    assert whole.n_rebuilds > s.n_rebuilds  # (the premise of "to the bit": the whole box lists afresh too)
    slab = out[idx] < 0.0
    assert slab.sum() > 0.4 * s.N
    assert np.array_equal(cut.x[slab], whole.x[idx][slab])
    assert np.array_equal(cut.v[slab], whole.v[idx][slab])
    assert np.array_equal(cut.disp[slab], whole.disp[idx][slab])
    # the outermost layer of the halo met particles that the sub-box does not hold
    edge = out[idx] > HALO - 2.0
    wrong = np.any(cut.v[edge] != whole.v[idx][edge], axis=1)
    assert wrong.sum() > 10
