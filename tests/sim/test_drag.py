"""Exact drag propagator (paper section II, law of motion) and the kick-drift-kick splitting built on it."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sheardiff.sim.drag import half_kick, kick_decay, propagate_exact


def _ode(tau_p, gamma):
    def rhs(t, y):
        x, v = y[:3], y[3:]
        u = np.array([gamma * x[1], 0.0, 0.0])
        return np.concatenate([v, (u - v) / tau_p])
    return rhs


@pytest.mark.parametrize("tau_p,gamma", [(0.7, 1.0), (5.0, 1.0), (2.0, 0.0), (0.3, 2.5)])
def test_exact_propagator_matches_ode(tau_p, gamma):
    rng = np.random.default_rng(1)
    x0 = rng.normal(size=3) * 3
    v0 = rng.normal(size=3)
    for t in (0.1, 1.3, 4.0):
        sol = solve_ivp(_ode(tau_p, gamma), (0, t), np.concatenate([x0, v0]), rtol=1e-11, atol=1e-12)
        xt, vt = propagate_exact(x0, v0, t, tau_p, gamma)
        np.testing.assert_allclose(xt, sol.y[:3, -1], rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(vt, sol.y[3:, -1], rtol=1e-8, atol=1e-9)


def test_exact_propagator_no_drag_is_free_flight():
    x0 = np.array([1.0, 2.0, 3.0])
    v0 = np.array([0.5, -1.0, 2.0])
    xt, vt = propagate_exact(x0, v0, 2.0, math.inf, 1.0)
    np.testing.assert_allclose(xt, x0 + 2 * v0)
    np.testing.assert_allclose(vt, v0)


def test_half_kick_relaxes_peculiar_velocity_exactly():
    x = np.array([[0.0, 3.0, 0.0]])
    v = np.array([[5.0, 1.0, -2.0]])
    half_kick(x, v, 1.0, kick_decay(0.4, 2.0))
    E = math.exp(-0.2)
    np.testing.assert_allclose(v[0], [3.0 + 2.0 * E, E, -2.0 * E])


def _kdk(x, v, dt, n, tau_p, gamma):
    x = x[None, :].copy()
    v = v[None, :].copy()
    dec = kick_decay(0.5 * dt, tau_p)
    for _ in range(n):
        half_kick(x, v, gamma, dec)
        x += v * dt
        half_kick(x, v, gamma, dec)
    return x[0], v[0]


@pytest.mark.parametrize("tau_p", [0.5, 3.0])
def test_kick_drift_kick_is_second_order(tau_p):
    x0 = np.array([0.3, 1.7, -0.4])
    v0 = np.array([2.0, -1.5, 0.8])
    T = 2.0
    xe, ve = propagate_exact(x0, v0, T, tau_p, 1.0)
    errs = []
    for n in (20, 40, 80, 160):
        x, v = _kdk(x0, v0, T / n, n, tau_p, 1.0)
        errs.append(np.abs(x - xe).max() + np.abs(v - ve).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.15), orders
