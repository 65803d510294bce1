"""Exact flights under drag in shear (sim/flight.py) against the propagator, quadrature and brute force."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from sheardiff.sim import flight as F
from sheardiff.sim.collide import contact_time
from sheardiff.sim.drag import propagate_exact


def _path(r, g, ts, gamma, tau_p):
    """Exact positions at the times ``ts``: the closed form of sim/drag.py's docstring (checked
    against an ODE solver in test_drag.py), vectorised over the times."""
    ts = np.asarray(ts, dtype=float)
    E = np.exp(-ts / tau_p)
    s = -tau_p * np.expm1(-ts / tau_p)
    C1, C2, C3 = g[0] - gamma * r[1], g[1], g[2]
    x1 = r[0] + gamma * r[1] * ts + C1 * s + gamma * C2 * tau_p * (ts - 2.0 * s + ts * E)
    return np.stack([x1, r[1] + C2 * s, r[2] + C3 * s], axis=1)


def test_vectorised_reference_path_is_the_propagator():
    r, g = np.array([0.3, -1.2, 2.0]), np.array([0.5, 0.7, -0.2])
    ts = np.array([0.0, 0.1, 1.0, 5.0])
    expect = np.array([propagate_exact(r, g, t, 1.7, 1.3)[0] for t in ts])
    np.testing.assert_allclose(_path(r, g, ts, 1.3, 1.7), expect, rtol=1e-13, atol=1e-13)


def test_flown_matches_the_exact_propagator_at_every_flight_length():
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(3000):
        tau_p = 10 ** rng.uniform(-1, 1.5)
        gamma = rng.choice([0.0, 1.0, 2.5])
        h = 10 ** rng.uniform(-9, 1.2) * tau_p
        x = rng.normal(size=3) * 5
        v = rng.normal(size=3) * 3
        xt, vt = propagate_exact(x, v, h, tau_p, gamma)
        out = np.array(F.flown(*x, *v, h, gamma, tau_p, 1.0 / tau_p))
        scale = 1.0 + np.abs(x).max() + np.abs(v).max() * h
        worst = max(worst, np.abs(out[:3] - xt).max() / scale, np.abs(out[3:] - vt).max() / (1 + np.abs(v).max()))
    assert worst < 1e-12


def test_drag_factors_series_and_closed_form_agree_at_the_switches():
    """At both switches (short to long series, series to closed form) the two forms agree, and the
    series coefficients are those of phi = t - tau_p (1 - E) and psi = tau_p [t (1 + E) - 2 tau_p (1 - E)]."""
    for u_switch in (F.SHORT_SERIES_U, F.SERIES_U):
        for tau_p in (0.3, 1.0, 7.0):
            lo = F.drag_factors(u_switch * tau_p * (1 - 1e-13), tau_p, 1 / tau_p)
            hi = F.drag_factors(u_switch * tau_p * (1 + 1e-13), tau_p, 1 / tau_p)
            np.testing.assert_allclose(lo, hi, rtol=1e-11)
    u = 0.5  # the series summed far from the switch, against the closed form
    E = math.exp(-u)
    assert u * u * sum(c * u**k for k, c in enumerate(F.PHI_SERIES)) == pytest.approx(u - (1 - E), rel=1e-10)
    assert u**3 * sum(c * u**k for k, c in enumerate(F.PSI_SERIES)) == pytest.approx(u * (1 + E) - 2 * (1 - E), rel=1e-9)


def test_fly_integrates_the_peculiar_displacement_and_the_excursion_integral():
    """disp += int C dt and q += int (P2 - pref2) dt, against quadrature of the exact path."""
    rng = np.random.default_rng(2)
    for tau_p, gamma, h in [(0.7, 1.0, 0.3), (5.0, 1.0, 2.0), (1.0, 2.0, 0.01), (2.0, 0.0, 1.0)]:
        x = rng.normal(size=(1, 3)) * 3
        v = rng.normal(size=(1, 3))
        disp = rng.normal(size=(1, 3))
        pref = rng.normal(size=(1, 3))
        q = np.array([0.3])
        x0, v0, d0 = x[0].copy(), v[0].copy(), disp[0].copy()

        def C(t, k):
            xt, vt = propagate_exact(x0, v0, t, tau_p, gamma)
            return vt[k] - (gamma * xt[1] if k == 0 else 0.0)

        expect = d0 + np.array([quad(C, 0, h, args=(k,), epsabs=1e-13, epsrel=1e-12)[0] for k in range(3)])
        P2 = lambda t: d0[1] + quad(C, 0, t, args=(1,), epsabs=1e-13)[0] - pref[0, 1]  # noqa: E731
        q_expect = 0.3 + quad(P2, 0, h, epsabs=1e-12)[0]
        F.fly(x, v, disp, pref, q, 0, h, gamma, tau_p, 1.0 / tau_p)
        xt, vt = propagate_exact(x0, v0, h, tau_p, gamma)
        np.testing.assert_allclose(x[0], xt, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(v[0], vt, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(disp[0], expect, rtol=1e-9, atol=1e-11)
        assert q[0] == pytest.approx(q_expect, rel=1e-8, abs=1e-10)


def test_bend_of_an_exact_flight_is_within_the_polynomial_bound():
    """|x(t) - (x + v t)| <= alpha t^2 + beta t^3 for every t >= 0 (short and long against tau_p)."""
    rng = np.random.default_rng(3)
    for _ in range(400):
        tau_p = 10 ** rng.uniform(-1, 1.3)
        gamma = rng.choice([0.0, 1.0, 3.0])
        x = rng.normal(size=3) * 4
        v = rng.normal(size=3) * 10 ** rng.uniform(-2, 1)
        alpha, beta = F.bend_coefficients(v[0] - gamma * x[1], v[1], v[2], gamma, 1.0 / tau_p)
        ts = tau_p * np.geomspace(1e-4, 20.0, 60)
        bend = np.linalg.norm(_path(x, v, ts, gamma, tau_p) - (x + np.outer(ts, v)), axis=1)
        assert np.all(bend <= (alpha * ts**2 + beta * ts**3) * (1 + 1e-9) + 1e-12)


def _first_contact_brute(r, g, H, gamma, tau_p, n=4000):
    """First |r(t)| = 2 in [0, H] by a dense scan and bisection; also the smallest gap seen."""
    ts = np.linspace(0.0, H, n + 1)
    gap = np.linalg.norm(_path(r, g, ts, gamma, tau_p), axis=1) - 2.0
    inside = np.flatnonzero(gap <= 0)
    if len(inside) == 0:
        return math.inf, gap.min()
    k = inside[0]
    if k == 0:
        return 0.0, 0.0
    lo, hi = ts[k - 1], ts[k]
    for _ in range(70):
        m = 0.5 * (lo + hi)
        if np.linalg.norm(propagate_exact(r, g, m, tau_p, gamma)[0]) > 2.0:
            lo = m
        else:
            hi = m
    return hi, 0.0


def _check_contacts(cases):
    found = 0
    for r, g, H, gamma, tau_p in cases:
        t, _ = F.pair_contact(*r, *g, H, gamma, tau_p, 1.0 / tau_p)
        at = F.contact_search(*r, *g, H, gamma, tau_p, 1.0 / tau_p)[1] if math.isfinite(t) else False
        tb, gap_min = _first_contact_brute(r, g, H, gamma, tau_p)
        if math.isinf(tb) and gap_min < 1e-6:
            continue  # a graze finer than the scan
        assert math.isfinite(t) == math.isfinite(tb), (r, g, H, gamma, tau_p, t, tb)
        if math.isfinite(t):
            assert at
            found += 1
            # at contact within GAP_TOL: the time error is the gap over the approach speed
            assert abs(t - tb) < 1e-7 * (1 + tb), (t, tb)
    return found


def test_contact_search_finds_the_first_contact_of_a_brute_force_scan():
    rng = np.random.default_rng(4)
    cases = []
    for _ in range(600):
        tau_p = 10 ** rng.uniform(-0.5, 1.2)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        r = u * (2 + rng.exponential(0.3))
        g = rng.normal(size=3) * 10 ** rng.uniform(-1.5, 0.8)
        cases.append((r, g, rng.uniform(0.05, 1.0), rng.choice([0.0, 1.0]), tau_p))
    assert _check_contacts(cases) > 50


def test_contact_search_finds_the_return_of_a_pair_that_bounced_in_the_compressional_quadrant():
    """A pair leaving contact slowly where the shear pushes it together comes back: the
    straight line never would (the chattering of quenched suspensions, docs/theory.md)."""
    rng = np.random.default_rng(5)
    cases = []
    for _ in range(200):
        tau_p = 10 ** rng.uniform(-0.3, 0.7)
        th = rng.uniform(0.55, 0.95) * math.pi  # r1 < 0 < r2: u1 = gamma r2 pushes A into B
        u = np.array([math.cos(th), math.sin(th), rng.uniform(-0.2, 0.2)])
        u /= np.linalg.norm(u)
        r = u * (2 + 1e-12)
        g = np.array([r[1], 0.0, 0.0]) + u * rng.uniform(0.02, 0.4)
        g -= (g @ u - rng.uniform(1e-3, 0.05)) * u  # receding slowly along the line of centres
        cases.append((r, g, 3.0, 1.0, tau_p))
    assert _check_contacts(cases) > 100


def test_contact_search_without_drag_is_the_straight_line_root():
    rng = np.random.default_rng(6)
    for _ in range(300):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        r = u * (2 + rng.exponential(0.5))
        g = rng.normal(size=3)
        t_line = contact_time(*r, *g)
        t, _ = F.pair_contact(*r, *g, 1e3, 1.0, math.inf, 0.0)
        if math.isinf(t_line) or t_line > 1e3:
            assert math.isinf(t)
        else:
            assert t == pytest.approx(t_line, rel=1e-12, abs=1e-12)


def test_shell_time_is_never_later_than_the_exact_crossing_and_early_by_the_bend_only():
    rng = np.random.default_rng(7)
    n_checked = 0
    for _ in range(400):
        tau_p = 10 ** rng.uniform(-0.5, 1.2)
        gamma = rng.choice([0.0, 1.0])
        delta = rng.uniform(0.2, 1.5)
        x = rng.normal(size=3) * 3
        v = rng.normal(size=3) * 10 ** rng.uniform(-1.5, 0.8)
        e0 = rng.normal(size=3)
        e0 *= rng.uniform(0, 0.9) * delta / np.linalg.norm(e0)
        C = np.array([v[0] - gamma * x[1], v[1], v[2]])
        S = rng.uniform(0.05, 2.0)
        t = F.shell_time(*e0, *v, *C, delta, S, gamma, 1.0 / tau_p)
        ts = np.linspace(0, S, 3001)
        e = e0 + _path(x, v, ts, gamma, tau_p) - x  # the excursion moves with the particle
        out = np.flatnonzero(np.linalg.norm(e, axis=1) >= delta)
        t_true = ts[out[0]] if len(out) else math.inf
        assert t <= t_true + S / 3000
        alpha, beta = F.bend_coefficients(*C, gamma, 1.0 / tau_p)
        bend = S * S * (alpha + beta * S)
        if math.isfinite(t) and bend <= 0.5 * delta:  # the window was not shortened: t is a crossing
            e_t = e0 + propagate_exact(x, v, t, tau_p, gamma)[0] - x
            assert np.linalg.norm(e_t) >= delta - 2 * bend - 1e-12
            n_checked += 1
    assert n_checked > 50
