"""The engine's event-driven step against an O(N^2) brute-force event-driven reference."""
import math

import numpy as np
import pytest

from sheardiff.params import SimParams
from sheardiff.sim import engine
from sheardiff.sim.box import le_offset, min_image_array


def _reference_step(x, v, t_start, dt, L, gamma, tau_p, e):
    """Kick, O(N^2) event-driven drift (every pair, every image), wrap, kick. Returns x, v, events."""
    x = x.copy()
    v = v.copy()
    dec = 1.0 if math.isinf(tau_p) else math.exp(-0.5 * dt / tau_p)
    v[:, 0] = gamma * x[:, 1] + (v[:, 0] - gamma * x[:, 1]) * dec
    v[:, 1:] *= dec
    N = len(x)
    iu, ju = np.triu_indices(N, 1)
    t = 0.0
    events = []
    while True:
        delta = le_offset(gamma * t_start, L) + gamma * L * t
        r, k2 = min_image_array(x[iu] - x[ju], delta, L)
        g = v[iu] - v[ju]
        g[:, 0] -= k2 * gamma * L
        b = np.einsum("ij,ij->i", r, g)
        c = np.einsum("ij,ij->i", r, r) - 4.0
        gg = np.einsum("ij,ij->i", g, g)
        disc = b * b - gg * c
        with np.errstate(invalid="ignore", divide="ignore"):
            tau = np.where((b < 0) & (disc > 0), c / (-b + np.sqrt(np.maximum(disc, 0))), np.inf)
        tau = np.where((b < 0) & (c <= 0), 0.0, tau)
        k = int(np.argmin(tau))
        if t + tau[k] >= dt:
            break
        x += v * tau[k]
        t += tau[k]
        a, bb = iu[k], ju[k]
        rk = r[k] + g[k] * tau[k]
        kk = rk / np.linalg.norm(rk)
        # drag correction around the impulse: exp(-(t_c - dt/2)/tau_p) before, inverse after
        pre = 1.0 if math.isinf(tau_p) else math.exp(-(t - 0.5 * dt) / tau_p)
        for i in (a, bb):
            v[i, 0] = gamma * x[i, 1] + (v[i, 0] - gamma * x[i, 1]) * pre
            v[i, 1:] *= pre
        gk = (v[a] - v[bb] - np.array([k2[k] * gamma * L, 0, 0])) @ kk
        v[a] -= 0.5 * (1 + e) * gk * kk
        v[bb] += 0.5 * (1 + e) * gk * kk
        for i in (a, bb):
            v[i, 0] = gamma * x[i, 1] + (v[i, 0] - gamma * x[i, 1]) / pre
            v[i, 1:] /= pre
        events.append((t_start + t, a, bb))
    x += v * (dt - t)
    delta = le_offset(gamma * (t_start + dt), L)
    up = x[:, 1] >= L
    x[up, 1] -= L
    x[up, 0] -= delta
    v[up, 0] -= gamma * L
    dn = x[:, 1] < 0
    x[dn, 1] += L
    x[dn, 0] += delta
    v[dn, 0] += gamma * L
    x[:, 0] %= L
    x[:, 2] %= L
    v[:, 0] = gamma * x[:, 1] + (v[:, 0] - gamma * x[:, 1]) * dec
    v[:, 1:] *= dec
    return x, v, events


@pytest.mark.parametrize("St,e,seed", [(math.inf, 1.0, 0), (2.0, 0.7, 1), (10.0, 1.0, 2)])
def test_engine_finds_the_brute_force_collisions(St, e, seed):
    p = SimParams(phi=0.25, St=St, e=e, L=9.0, T0=2.0, seed=seed, tc_time=0.0)  # the plain rule (TC off)
    s = engine.init(p)
    s.dt = 0.03  # large steps: several collisions per step, some particles twice
    s = engine.advance(s, p, 3)  # start from a sheared, offset state
    n_events = 0
    for _ in range(40):
        log = {"capacity": 10000}
        s_new = engine.advance(s, p, 1, event_log=log)
        xr, vr, ev = _reference_step(s.x, s.v, s.time, s.dt, p.L, p.shear_rate, p.tau_p, p.e)
        assert len(ev) == len(log["t"]) == s_new.n_collisions - s.n_collisions
        got = sorted((round(t, 9), min(i, j), max(i, j)) for t, (i, j) in zip(log["t"], log["pairs"]))
        ref = sorted((round(t, 9), min(i, j), max(i, j)) for t, i, j in ev)
        assert [g[1:] for g in got] == [r[1:] for r in ref]
        np.testing.assert_allclose([g[0] for g in got], [r[0] for r in ref], atol=1e-10)
        np.testing.assert_allclose(s_new.x, xr, atol=1e-9)
        np.testing.assert_allclose(s_new.v, vr, atol=1e-9)
        n_events += len(ev)
        s = s_new
    assert n_events > 20  # the comparison saw real collisions


def _compare_steps(p, s, n_steps, atol=1e-10):
    """Advance one step at a time and compare each with the brute-force reference step."""
    n_events = 0
    for _ in range(n_steps):
        log = {"capacity": 100000}
        s_new = engine.advance(s, p, 1, event_log=log)
        xr, vr, ev = _reference_step(s.x, s.v, s.time, s.dt, p.L, p.shear_rate, p.tau_p, p.e)
        assert len(ev) == len(log["t"]) == s_new.n_collisions - s.n_collisions
        got = sorted((round(t, 9), min(i, j), max(i, j)) for t, (i, j) in zip(log["t"], log["pairs"]))
        ref = sorted((round(t, 9), min(i, j), max(i, j)) for t, i, j in ev)
        assert [g[1:] for g in got] == [r[1:] for r in ref]
        np.testing.assert_allclose([g[0] for g in got], [r[0] for r in ref], atol=atol)
        np.testing.assert_allclose(s_new.x, xr, atol=1e-9)
        np.testing.assert_allclose(s_new.v, vr, atol=1e-9)
        n_events += len(ev)
        s = s_new
    return s, n_events


@pytest.fixture
def long_horizon(monkeypatch):
    """A strain horizon long enough for shell events in these small boxes (the default one
    rebuilds so often that shells are rare there)."""
    from sheardiff.sim import nlist

    monkeypatch.setattr(nlist, "S_MAX", 0.3)
    monkeypatch.setattr(nlist, "HORIZON_EXCURSION", 0.0)  # the fixed horizon


def test_long_steps_are_cut_at_the_strain_horizon_into_exact_sub_drifts_that_match_brute_force(long_horizon):
    """dt longer than the strain horizon of the frozen frame: the engine cuts the drift (global
    rebuild) without changing the physics, which the brute force does in one go."""
    p = SimParams(phi=0.2, St=3.0, e=0.9, L=9.0, T0=3.0, seed=5, tc_time=0.0)
    s = engine.init(p)
    s.dt = 0.9
    s0 = s
    s, n_events = _compare_steps(p, s, 4)
    assert s.n_subdrifts - s0.n_subdrifts >= 4 and s.n_shell > s0.n_shell and n_events > 20


@pytest.mark.parametrize("St,e,seed,dt", [(math.inf, 1.0, 3, 0.5), (10.0, 0.9, 4, 1.2)])
def test_steps_with_many_collisions_per_particle_match_brute_force(St, e, seed, dt, long_horizon):
    """More than 5 collisions per particle within one step (dt long against the mean free time),
    with shell events and strain-horizon cuts inside the steps: every collision time and pair
    still agrees with the O(N^2) reference to 1e-10."""
    p = SimParams(phi=0.25, St=St, e=e, L=9.0, T0=6.0, seed=seed, tc_time=0.0)
    s = engine.init(p)
    s.dt = dt
    s0 = s
    s, n_events = _compare_steps(p, s, 3)
    assert 2.0 * n_events / (p.N * 3) > 5.0
    assert s.n_shell - s0.n_shell > p.N and s.n_subdrifts > s0.n_subdrifts


def test_thin_shells_and_a_tiny_capacity_still_match_brute_force(monkeypatch):
    """A thin shell (many shell events per collision), a short strain horizon (many global
    rebuilds) and a neighbour capacity of one (every list overflows and is grown): the physics
    is unchanged."""
    from sheardiff.sim import nlist

    monkeypatch.setattr(nlist, "S_MAX", 0.05)
    monkeypatch.setattr(nlist, "HORIZON_EXCURSION", 0.0)  # the fixed horizon
    monkeypatch.setattr(nlist, "INITIAL_CAPACITY", 1)
    p = SimParams(phi=0.25, St=2.0, e=0.8, L=9.0, T0=3.0, seed=7, tc_time=0.0, shell_width=0.05)
    s = engine.init(p)
    s.dt = 0.2
    s0 = s
    s, n_events = _compare_steps(p, s, 4)
    assert n_events > 20
    assert s.n_shell - s0.n_shell > 5 * n_events
    assert s.n_overflows > 0 and s.n_subdrifts > s0.n_subdrifts
