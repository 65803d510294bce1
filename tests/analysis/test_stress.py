"""Kinetic / collisional stress, pressure and the energy-balance residual (paper section III; docs/theory.md, section 3)."""
import math

import numpy as np
import pytest

from sheardiff.analysis.stress import (collisional_stress, energy_balance_residual, energy_balance_terms,
                                       granular_temperature, kinetic_stress, pressure)


def test_kinetic_stress_is_the_second_moment_of_a_gaussian():
    rng = np.random.default_rng(0)
    A = np.array([[1.0, 0.0, 0.0], [-0.3, 0.7, 0.0], [0.1, 0.2, 0.5]])
    C = rng.standard_normal((200000, 3)) @ A.T
    T = kinetic_stress(C)
    cov = A @ A.T
    # Monte Carlo error of <C_i C_j>: sqrt((cov_ii cov_jj + cov_ij^2) / n)
    err = np.sqrt((np.outer(np.diag(cov), np.diag(cov)) + cov**2) / C.shape[0])
    assert np.all(np.abs(T - cov) < 5 * err)
    assert np.allclose(T, T.T)
    assert granular_temperature(T) == pytest.approx(np.trace(T) / 3)
    # brute force and broadcasting over leading axes
    assert np.allclose(kinetic_stress(C[:7]), sum(np.outer(c, c) for c in C[:7]) / 7)
    assert kinetic_stress(C[:60].reshape(3, 20, 3)).shape == (3, 3, 3)


def test_collisional_stress_of_one_head_on_elastic_collision():
    # A at +x moving -u, B at -x moving +u; k = e1; g.k = -2u; dp_A = -(g.k) k = 2u e1
    u, a = 0.7, 1.0
    r_AB = np.array([2 * a, 0.0, 0.0])
    v_A, v_B = np.array([-u, 0.0, 0.0]), np.array([u, 0.0, 0.0])
    k = r_AB / np.linalg.norm(r_AB)
    gk = np.dot(v_A - v_B, k)
    dp_A = -gk * k
    virial = np.outer(r_AB, dp_A)
    P = collisional_stress(virial, volume=1000.0, duration=2.0)
    assert P[0, 0] == pytest.approx(4 * u * a / 2000.0) and P[0, 0] > 0  # repulsive: positive
    assert np.count_nonzero(P) == 1
    with pytest.raises(ValueError):
        collisional_stress(virial, 1000.0, 0.0)


def test_pressure_is_a_third_of_the_total_stress_trace():
    T = np.diag([1.0, 2.0, 3.0]) + 0.1
    P = np.diag([0.5, 0.5, 0.5])
    assert pressure(T, P, n=0.2) == pytest.approx((0.2 * (6.0 + 0.3) + 1.5) / 3)


def test_energy_balance_residual_vanishes_when_production_equals_dissipation():
    n, tau_p, gamma = 0.05, 2.0, 1.0
    T = np.array([[1.2, -0.3, 0.0], [-0.3, 0.8, 0.0], [0.0, 0.0, 0.9]])
    drag = n * np.trace(T) / tau_p
    loss = 0.01
    # choose P^c_12 so that -gamma (n T12 + P12) = drag + loss
    P12 = -(drag + loss) / gamma - n * T[0, 1]
    P = np.array([[0.1, P12, 0.0], [P12, 0.1, 0.0], [0.0, 0.0, 0.1]])
    assert energy_balance_residual(T, P, n, tau_p, gamma, loss) == pytest.approx(0.0, abs=1e-14)
    prod, d, l = energy_balance_terms(T, P, n, tau_p, gamma, loss)
    assert prod == pytest.approx(d + l) and d == pytest.approx(3 * n * granular_temperature(T) / tau_p)
    # 10 % too much production: residual +0.1/1.1
    P_hot = P.copy()
    P_hot[0, 1] = P_hot[1, 0] = -(1.1 * (drag + loss)) / gamma - n * T[0, 1]
    assert energy_balance_residual(T, P_hot, n, tau_p, gamma, loss) == pytest.approx(0.1 / 1.1)


def test_energy_balance_limits_no_drag_and_no_shear():
    T = np.eye(3)
    P = np.zeros((3, 3))
    n, gamma = 0.1, 2.0
    # no drag, inelastic, sheared: shear work against T12 < 0 and P12 < 0 balanced by the
    # collisional loss alone, then a loss 20 % short of it (residual +0.2)
    T_sh = np.array([[1.3, -0.25, 0.0], [-0.25, 0.9, 0.0], [0.0, 0.0, 0.8]])
    P_sh = np.array([[0.2, -0.04, 0.0], [-0.04, 0.2, 0.0], [0.0, 0.0, 0.2]])
    work = gamma * (n * 0.25 + 0.04)  # -gamma (n T12 + P12), by hand
    assert energy_balance_terms(T_sh, P_sh, n, math.inf, gamma, work) == pytest.approx((work, 0.0, work))
    assert energy_balance_residual(T_sh, P_sh, n, math.inf, gamma, work) == pytest.approx(0.0, abs=1e-14)
    assert energy_balance_residual(T_sh, P_sh, n, math.inf, gamma, 0.8 * work) == pytest.approx(0.2)
    # no shear, elastic, with drag: nothing produced, drag 3 n T / tau_p dissipates, residual -1
    assert energy_balance_terms(T_sh, P_sh, n, 4.0, 0.0, 0.0) == pytest.approx((0.0, n * 3.0 / 4.0, 0.0))
    assert energy_balance_residual(T_sh, P_sh, n, 4.0, 0.0, 0.0) == -1.0
    # no shear but inelastic: pure loss, residual -1
    assert energy_balance_residual(T, P, 0.1, math.inf, 0.0, 0.3) == -1.0
    # no drag, sheared with T12 < 0: heating without sink, residual +1
    T12 = np.array([[1.0, -0.2, 0.0], [-0.2, 1.0, 0.0], [0.0, 0.0, 1.0]])
    assert energy_balance_residual(T12, P, 0.1, math.inf, 1.0, 0.0) == 1.0
    with pytest.raises(ValueError):
        energy_balance_residual(T, P, 0.1, 0.0, 1.0)


def test_peculiar_velocity_into_subtracts_the_shear_flow_exactly():
    from sheardiff.analysis.stress import peculiar_velocity_into
    from sheardiff.state import State

    rng = np.random.default_rng(5)
    x, v = rng.uniform(0, 10, (50, 3)), rng.normal(size=(50, 3))
    st = State(x=x, v=v, disp=np.zeros((50, 3)), time=0.0, step=0, n_collisions=0, virial=np.zeros((3, 3)),
               energy_loss=0.0, max_overlap=0.0, dt=0.1)
    C, x2 = np.empty((50, 3)), np.empty(50)
    peculiar_velocity_into(v, x, 0.7, C, x2)
    np.testing.assert_array_equal(C, st.peculiar_velocity(0.7))
    np.testing.assert_array_equal(x2, x[:, 1])


def test_kinetic_stress_of_a_batch_is_the_stress_of_each_sample():
    rng = np.random.default_rng(6)
    C = rng.normal(size=(4, 3, 30, 3))
    T = kinetic_stress(C)
    assert T.shape == (4, 3, 3, 3)
    for a in range(4):
        for b in range(3):
            np.testing.assert_allclose(T[a, b], C[a, b].T @ C[a, b] / 30, rtol=1e-13)
            np.testing.assert_array_equal(T[a, b], T[a, b].T)
