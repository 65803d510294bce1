"""Initial configurations: non-overlapping up to phi = 0.45, velocities as specified, reproducible."""
import math

import numpy as np
import pytest

from sheardiff.params import SimParams
from sheardiff.sim import engine
from sheardiff.sim.cells import brute_force_pairs
from sheardiff.sim.seed import lattice_sites


@pytest.mark.parametrize("phi,L", [(0.05, 12.0), (0.25, 12.0), (0.3, 12.0), (0.45, 12.0), (0.45, 9.0)])
def test_seeding_has_no_overlaps(phi, L):
    p = SimParams(phi=phi, St=10.0, L=L, seed=3)
    s = engine.init(p)
    assert s.x.shape == (p.N, 3)
    assert np.all((s.x >= 0) & (s.x < L))
    assert brute_force_pairs(s.x, L, 0.0, 2.0) == set()


def test_lattice_has_spacing_at_least_contact_and_room_for_phi_max():
    for L in (7.81, 9.0, 12.0, 20.0):
        sites, spacing = lattice_sites(L)
        assert spacing >= 2.0
        assert brute_force_pairs(sites, L, 0.0, 2.0) == set()
        assert len(sites) >= SimParams(phi=0.45, St=1.0, L=L).N


def test_initial_velocities_follow_the_fluid_or_a_zero_momentum_maxwellian():
    p0 = SimParams(phi=0.2, St=5.0, L=12.0)
    s0 = engine.init(p0)
    np.testing.assert_allclose(s0.peculiar_velocity(p0.shear_rate), 0.0, atol=1e-14)
    p1 = SimParams(phi=0.2, St=5.0, L=20.0, T0=2.0)
    s1 = engine.init(p1)
    C = s1.peculiar_velocity(p1.shear_rate)
    np.testing.assert_allclose(C.sum(axis=0), 0.0, atol=1e-10)
    T = (C**2).mean()
    assert abs(T - 2.0) < 4 * 2.0 * math.sqrt(2.0 / (3 * p1.N))


def test_run_is_bit_identical_for_a_seed_and_differs_for_another():
    p = SimParams(phi=0.3, St=3.5, L=12.0, T0=0.5, seed=11)
    a = engine.advance(engine.init(p), p, 200)
    b = engine.advance(engine.init(p), p, 200)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.v, b.v)
    np.testing.assert_array_equal(a.disp, b.disp)
    assert a.n_collisions == b.n_collisions and a.n_collisions > 0
    q = SimParams(phi=0.3, St=3.5, L=12.0, T0=0.5, seed=12)
    c = engine.advance(engine.init(q), q, 200)
    assert not np.array_equal(a.x, c.x)


def test_advance_does_not_modify_its_input_and_composes():
    p = SimParams(phi=0.2, St=3.5, L=12.0, T0=0.5, seed=2, dt_rule="paper")  # 100 short steps: no chaos yet
    s = engine.init(p)
    x0 = s.x.copy()
    a = engine.advance(s, p, 100)
    np.testing.assert_array_equal(s.x, x0)
    b = engine.advance(engine.advance(s, p, 40), p, 60)
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    assert a.step == b.step == 100


def test_the_melted_seeding_does_not_follow_the_run_level_shell_width_rule(monkeypatch):
    """Above phi 0.25 the positions are melted by the engine's exact dynamics at its own shell
    width: changing the settings' rule (which fills a run's ``shell_width``) leaves the initial
    state unchanged to the bit, and so the trajectories of sheared runs."""
    import sheardiff.settings as settings

    p = SimParams(phi=0.3, St=10.0, L=12.0, seed=5)
    before = engine.init(p).x.copy()
    monkeypatch.setattr(settings, "shell_width", lambda **kw: 1.3)
    assert SimParams(phi=0.3, tau_p=math.inf, shear_rate=0.0, T0=1.0, L=12.0).shell_width == 1.3
    np.testing.assert_array_equal(engine.init(p).x, before)
