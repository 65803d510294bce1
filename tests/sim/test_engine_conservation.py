"""Whole-system conservation laws of the engine over many collisions.

- Elastic gas without drag or shear: total momentum and total kinetic energy are invariants of
  every binary collision and of free flight, so over >= 1e5 collisions they may change only by
  roundoff.
- Elastic, drag-free, sheared (Lees-Edwards): collisions conserve ``sum v``, a crossing of
  ``x2 = 0`` or ``x2 = L`` shifts ``v1`` by ``-/+ gamma L`` together with ``x2``, which leaves the
  peculiar velocity ``C = v - gamma x2 e1`` unchanged. In free flight ``dC1/dt = -gamma C2``. So
  ``sum C2`` and ``sum C3`` are conserved and ``sum C1(t) = sum C1(0) - gamma t sum C2``
  (conserved when ``sum C2 = 0``).

A uniform velocity is added to the initial gas so that the conserved totals are not zero.
"""
import math

import numpy as np
import pytest

from sheardiff.params import SimParams
from sheardiff.sim import engine


def _run_until(s, p, n_collisions, chunk=500):
    while s.n_collisions < n_collisions:
        s = engine.advance(s, p, chunk)
    return s


def _kinetic_energy(v):
    return 0.5 * float((v**2).sum())


def test_elastic_gas_without_drag_or_shear_conserves_momentum_and_energy_over_1e5_collisions():
    p = SimParams(phi=0.3, tau_p=math.inf, shear_rate=0.0, T0=1.0, e=1.0, L=12.0, seed=11)
    s0 = engine.init(p)
    s0.v += np.array([0.4, -0.3, 0.2])  # a gas moving as a whole: nonzero total momentum
    s = _run_until(s0, p, 100_000)
    assert s.n_collisions >= 100_000 and s.max_overlap < 1e-9
    # the velocities really were scrambled by the collisions
    assert np.abs(s.v - s0.v).max() > 1.0
    scale = np.abs(s0.v).sum()  # sum of |m v_i| components: the size of a momentum error
    np.testing.assert_allclose(s.v.sum(axis=0), s0.v.sum(axis=0), rtol=0, atol=1e-12 * scale)
    ke0, ke1 = _kinetic_energy(s0.v), _kinetic_energy(s.v)
    assert abs(ke1 - ke0) <= 1e-12 * ke0, (ke0, ke1)
    assert s.energy_loss <= 1e-12 * ke0


@pytest.mark.parametrize("drift", [(0.3, 0.0, -0.2), (0.1, 0.25, 0.0)])
def test_sheared_elastic_gas_without_drag_conserves_peculiar_momentum_across_boundaries(drift):
    """Mean peculiar velocity ``drift``; with ``drift_2 != 0`` the whole gas also crosses the
    Lees-Edwards boundaries and ``sum C1`` changes at the known rate ``-gamma sum C2``."""
    p = SimParams(phi=0.2, St=math.inf, shear_rate=1.0, T0=1.0, e=1.0, L=12.0, seed=12)
    s0 = engine.init(p)
    s0.v += np.array(drift)
    s = _run_until(s0, p, 20_000)
    assert s.n_collisions >= 20_000 and s.max_overlap < 1e-9
    C0, C = s0.peculiar_velocity(p.shear_rate), s.peculiar_velocity(p.shear_rate)
    # the gas heats in shear without drag and particles cross x2 = 0, L: C really changed
    assert _kinetic_energy(C) > 1.2 * _kinetic_energy(C0)
    crossed = np.abs(s.disp[:, 1] + s0.x[:, 1] - s.x[:, 1]) > 0.5 * p.L
    assert crossed.sum() > p.N // 10
    P0 = C0.sum(axis=0)
    expected = P0 - np.array([p.shear_rate * (s.time - s0.time) * P0[1], 0.0, 0.0])
    scale = np.abs(C).sum() + np.abs(expected).sum()
    np.testing.assert_allclose(C.sum(axis=0), expected, rtol=0, atol=1e-12 * scale)
