"""The engine with exact flights under drag (``integrator="exact"``, sim/flight.py): the trajectory
does not depend on dt, the kick-drift-kick splitting converges to it at second order, and it never
overlaps."""
import numpy as np
import pytest

from sheardiff.params import SimParams
from sheardiff.sim import engine
from sheardiff.sim.box import le_offset
from sheardiff.sim.cells import brute_force_pairs


def _collisions(integrator, dt, St, phi, T0, t_end=1.0, L=24.0, seed=0):
    p = SimParams(St=St, phi=phi, T0=T0, start="given", integrator=integrator, dt=dt, L=L, seed=seed)
    s = engine.init(p)
    log = {"capacity": 200_000}
    s = engine.advance(s, p, int(round(t_end / dt)), event_log=log)
    return log["t"], np.sort(log["pairs"], axis=1), s


CASES = [(1.0, 0.05, 0.05), (5.0, 0.3, 10.0), (10.0, 0.15, 40.0)]


@pytest.mark.parametrize("St,phi,T0", CASES)
def test_exact_flights_give_the_same_collisions_at_any_time_step(St, phi, T0):
    t_ref, pairs_ref, s_ref = _collisions("exact", 0.1, St, phi, T0)
    t, pairs, s = _collisions("exact", 0.0125, St, phi, T0)
    assert len(t) == len(t_ref) > 10
    assert np.array_equal(pairs, pairs_ref)
    np.testing.assert_allclose(t, t_ref, rtol=0, atol=1e-8)
    np.testing.assert_allclose(s.v, s_ref.v, rtol=0, atol=1e-7)


@pytest.mark.parametrize("St,phi,T0", CASES[1:])
def test_split_steps_converge_to_the_exact_flights_at_second_order(St, phi, T0):
    t_ref, pairs_ref, _ = _collisions("exact", 0.1, St, phi, T0, t_end=0.5)
    errs = []
    for dt in (0.01, 0.005, 0.0025):
        t, pairs, _ = _collisions("split", dt, St, phi, T0, t_end=0.5)
        n = min(len(t), len(t_ref), 300)
        assert np.array_equal(pairs[:n], pairs_ref[:n])
        errs.append(np.abs(t[:n] - t_ref[:n]).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 1.6) & (orders < 2.5)), (errs, orders)


@pytest.mark.parametrize("phi,St", [(0.3, 10.0), (0.45, 1.0)])
def test_no_overlap_with_exact_flights(phi, St):
    p = SimParams(phi=phi, St=St, L=12.0, T0=1.0, seed=1, integrator="exact")
    s = engine.init(p)
    s = engine.advance(s, p, int(round(15.0 / s.dt)))
    assert s.n_collisions > 10 * p.N
    assert s.max_overlap < 1e-9
    assert brute_force_pairs(s.x, p.L, le_offset(s.time * p.shear_rate, p.L), 2.0 - 1e-9) == set()


def test_exact_flights_without_drag_are_the_straight_lines_bit_for_bit():
    kw = dict(phi=0.2, tau_p=float("inf"), shear_rate=0.0, T0=1.0, L=12.0, seed=3, dt=0.1)
    a = engine.advance(engine.init(SimParams(**kw)), SimParams(**kw), 30)
    b = engine.advance(engine.init(SimParams(**kw, integrator="exact")), SimParams(**kw, integrator="exact"), 30)
    assert a.n_collisions == b.n_collisions > 0
    assert np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v)
