"""Second theory (anisotropic-Maxwellian Enskog, exact in sigma gamma/sqrt(T)): collision integrals
against Monte Carlo, its two exact limits (quenched Eq. (Q)/(R); paper's ignited closure to first
order), energy identities, steady-state roots."""
import numpy as np
import pytest

from sheardiff.params import ParameterError

from sheardiff.theory import (collision_frequency, collisional_source, collisional_stress, g0, ignited, predict,
                              pure_shear_gradient, quenched, quenched_source, shear_encounter_frequency)
from sheardiff.theory.anisotropic_enskog import (anisotropic_enskog, balance_residual, collision_integrals,
                                                 steady_states, truncated_normal_moments)

from .mc_collision import mc_integrals, mean_err, sample

PHI = 0.2
G0 = float(g0(PHI))
SHEAR = pure_shear_gradient(1.0)
GENERAL = np.array([[0.3, 1.0, 0.0], [0.2, -0.1, 0.4], [0.0, 0.1, -0.2]])


def _richardson(fun, h):
    """Derivative at 0 of ``fun(x)`` from antithetic differences at h and 2h (error O(h^4))."""
    d1 = (fun(h) - fun(-h)) / (2 * h)
    d2 = (fun(2 * h) - fun(-2 * h)) / (4 * h)
    return (4 * d1 - d2) / 3


def test_truncated_normal_moments_match_quadrature():
    x = np.linspace(0, 40, 400001)
    for mu, v in [(0.3, 0.5), (-1.2, 2.0), (2.0, 0.01)]:
        p = np.exp(-(x - mu) ** 2 / (2 * v)) / np.sqrt(2 * np.pi * v)
        ref = [np.trapezoid(x ** n * p, x) for n in range(4)]
        np.testing.assert_allclose(truncated_normal_moments(mu, v), ref, rtol=1e-7)
    np.testing.assert_allclose(truncated_normal_moments(0.7, 0.0), [1, 0.7, 0.49, 0.343], rtol=1e-15)
    np.testing.assert_allclose(truncated_normal_moments(-0.7, 0.0), 0.0, atol=0)


def _integrals_by_array_operations(T_ij, phi, e, L, n=24):
    """The collision integrals written as whole-array operations over the sphere quadrature: the
    reference for the one-loop kernel's directions, normal velocities, ``q`` and sums (the
    truncated normal moments are the one shared formula, checked against quadrature above)."""
    from sheardiff.theory.anisotropic_enskog import SIGMA, sphere_quadrature

    k, wk = sphere_quadrature(n, n)
    eps, pg = (1 + e) / 2, phi * float(g0(phi))
    Tk = k @ T_ij
    kTk = (Tk * k).sum(axis=1)
    u0 = SIGMA * ((k @ L.T) * k).sum(axis=1)
    M0, M1, M2, M3 = truncated_normal_moments(-u0, 2.0 * kTk)
    q = np.where(kTk[:, None] > 0, Tk / np.where(kTk > 0, kTk, 1.0)[:, None], k)
    kq = ((wk * (M3 + u0 * M2))[:, None] * k).T @ q
    S = 6 * pg * (-eps * (kq + kq.T) + 2 * eps * eps * (((wk * M3)[:, None] * k).T @ k))
    P = 6 * pg * SIGMA * eps * (((wk * M2)[:, None] * k).T @ k)
    return 12 * pg * float(np.dot(wk, M1)), S, P


def test_the_one_loop_kernel_is_the_array_formula():
    """Anisotropic, sheared, quenched (T = 0) and indefinite trial stresses (negative k.T.k count as 0)."""
    rng = np.random.default_rng(4)
    cases = [(np.zeros((3, 3)), SHEAR), (np.eye(3), np.zeros((3, 3))), (np.diag([1.0, -0.2, 0.3]), SHEAR)]
    for _ in range(6):
        a = rng.normal(size=(3, 3))
        cases.append((a @ a.T * rng.uniform(0.01, 5), rng.uniform(0.2, 2) * SHEAR + 0.1 * rng.normal(size=(3, 3))))
    for T_ij, L in cases:
        for e in (1.0, 0.6):
            ci = collision_integrals(T_ij, PHI, e, L)
            omega, S, P = _integrals_by_array_operations(T_ij, PHI, e, L)
            scale = abs(omega) + np.abs(S).max() + np.abs(P).max()  # (S vanishes by symmetry at e = 1, L = 0)
            assert ci.frequency == pytest.approx(omega, rel=1e-13)
            np.testing.assert_allclose(ci.source, S, rtol=1e-12, atol=1e-14 * scale)
            np.testing.assert_allclose(ci.stress, P, rtol=1e-12, atol=1e-14 * scale)


def test_zero_temperature_limit_is_the_quenched_source_and_shear_encounter_rate():
    """f -> delta(C): the exact quenched source (Q) and the Smoluchowski rate (R), to quadrature precision."""
    for e, gamma in [(1.0, 1.0), (0.7, 1.3)]:
        ci = collision_integrals(np.zeros((3, 3)), PHI, e, gamma * SHEAR)
        np.testing.assert_allclose(ci.source, quenched_source(PHI, e, gamma), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ci.frequency, shear_encounter_frequency(PHI, gamma), rtol=1e-9)


@pytest.mark.parametrize("e", [1.0, 0.6])
def test_first_order_in_anisotropy_is_the_paper_closure(e):
    """d/dh at h = 0 of the integrals at T delta + h b (no flow) equals the paper's linear b terms."""
    T = 0.8
    b = np.array([[0.2, 0.1, 0.05], [0.1, -0.3, 0.0], [0.05, 0.0, 0.1]])
    I = T * np.eye(3)
    for attr, ref in [("source", collisional_source), ("stress", collisional_stress)]:
        lin = _richardson(lambda h: getattr(collision_integrals(I + h * b, PHI, e), attr), 1e-3)
        np.testing.assert_allclose(lin, ref(I + b, PHI, e) - ref(I, PHI, e), rtol=1e-7, atol=1e-9)
    # zeroth order: Enskog frequency, isotropic pressure and cooling are exact
    ci = collision_integrals(I, PHI, e)
    np.testing.assert_allclose(ci.frequency, collision_frequency(PHI, T), rtol=1e-12)
    np.testing.assert_allclose(ci.source, collisional_source(I, PHI, e), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(ci.stress, collisional_stress(I, PHI, e), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("L", [SHEAR, GENERAL])
@pytest.mark.parametrize("e", [1.0, 0.6])
def test_first_order_in_shear_is_the_paper_closure(L, e):
    """d/ds at s = 0 of the integrals at gradient s L equals the paper's collisional-transfer terms
    (the peculiar source includes the work of the isotropic collisional pressure); the frequency has no
    first-order term."""
    T_ij = 1.1 * np.eye(3)
    P0 = collisional_stress(T_ij, PHI, e)
    ref_S = collisional_source(T_ij, PHI, e, L) - collisional_source(T_ij, PHI, e) - (L @ P0 + P0 @ L.T)
    ref_P = collisional_stress(T_ij, PHI, e, L) - P0
    lin_S = _richardson(lambda s: collision_integrals(T_ij, PHI, e, s * L).source, 1e-3)
    lin_P = _richardson(lambda s: collision_integrals(T_ij, PHI, e, s * L).stress, 1e-3)
    lin_w = _richardson(lambda s: collision_integrals(T_ij, PHI, e, s * L).frequency, 1e-3)
    np.testing.assert_allclose(lin_S, ref_S, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin_P, ref_P, rtol=1e-7, atol=1e-9)
    assert abs(lin_w) < 1e-8


@pytest.fixture(scope="module")
def samples():
    return sample(200_000, seed=20261216)


POINTS = [  # (T_ij, shear rate): sigma gamma / sqrt(T) from ~0.3 to ~20
    (np.array([[1.4, -0.3, 0.0], [-0.3, 0.7, 0.0], [0.0, 0.0, 0.9]]), 0.3),
    (np.array([[0.5, -0.2, 0.0], [-0.2, 0.2, 0.0], [0.0, 0.0, 0.15]]), 1.0),
    (np.array([[0.02, -0.004, 0.0], [-0.004, 0.003, 0.0], [0.0, 0.0, 0.001]]), 1.0),
]


@pytest.mark.parametrize("T_ij,gamma", POINTS)
@pytest.mark.parametrize("e", [1.0, 0.7])
def test_collision_integrals_match_mc_of_anisotropic_gaussian_pairs(samples, T_ij, gamma, e):
    """Brute force: k uniform, G ~ N(0, 2 T_ij) (Cholesky, no weights), g = G + sigma gamma k2 e1,
    collision rule on approaching pairs; rates 6 phi g0 E[w Delta] per particle."""
    k, z = samples
    G = z @ np.linalg.cholesky(2.0 * T_ij).T
    mc = mc_integrals(T_ij, PHI, G0, e, gamma * SHEAR, k, z, G=G)
    ci = collision_integrals(T_ij, PHI, e, gamma * SHEAR)
    for sampled, ref in [(mc["S"], ci.source), (mc["P"], ci.stress), (mc["omega"], ci.frequency)]:
        m, s = mean_err(sampled)
        assert np.all(np.abs(m - ref) <= 4.5 * s + 1e-14), (m, ref, s)


def test_elastic_energy_identity_heating_is_collisional_stress_work():
    """e = 1: collisions conserve energy in the pair frame, so tr S = -2 L_ij P^c_ij / n exactly (all orders)."""
    for T_ij, gamma in POINTS:
        for L in (gamma * SHEAR, GENERAL):
            ci = collision_integrals(T_ij, PHI, 1.0, L)
            np.testing.assert_allclose(np.trace(ci.source), -2.0 * np.sum(L * ci.stress), rtol=1e-10)


def test_quadrature_is_converged_at_sharp_shear_layers():
    T_ij, gamma = POINTS[2]
    a = collision_integrals(T_ij, PHI, 0.8, gamma * SHEAR)
    b = collision_integrals(T_ij, PHI, 0.8, gamma * SHEAR, n_polar=64, n_azimuth=64)
    np.testing.assert_allclose(a.source, b.source, rtol=1e-7, atol=1e-9 * np.abs(b.source).max())
    np.testing.assert_allclose(a.frequency, b.frequency, rtol=1e-7)


@pytest.mark.parametrize("St,phi,e", [(1.0, 0.05, 1.0), (3.5, 0.1, 1.0), (10.0, 0.3, 0.9)])
def test_steady_states_solve_the_balance_and_the_energy_budget(St, phi, e):
    brs = anisotropic_enskog(St, phi, e)
    assert len(brs) >= 1
    for b in brs:
        R = balance_residual(b.T_ij, St, phi, e)
        assert np.max(np.abs(R)) < 1e-8 * (b.T / St + b.T ** 1.5)
        assert np.all(np.linalg.eigvalsh(b.T_ij) > 0)
        ci = collision_integrals(b.T_ij, phi, e, SHEAR)
        np.testing.assert_allclose(b.tau_c, 1.0 / ci.frequency)
        # energy: shear work of kinetic + collisional stress = drag loss + collisional dissipation
        # (the trace of the balance, restated); the independent content is that an elastic gas
        # dissipates nothing in collisions, so its shear work is all drag loss
        diss = -np.trace(ci.source) / 2 - ci.stress[0, 1]
        np.testing.assert_allclose(-(b.T_ij[0, 1] + ci.stress[0, 1]), 3 * b.T / St + diss, rtol=1e-8)
        if e == 1.0:
            assert abs(diss) <= 1e-8 * (3 * b.T / St)


def test_small_inertia_limit_approaches_the_quenched_theory():
    """St phi -> 0: sigma gamma/sqrt(T) -> inf, the state tends to Tsao-Koch with g0 (QB); the
    relative deviation shrinks with St phi."""
    devs = []
    for St, phi in [(0.5, 0.01), (0.2, 0.002)]:
        (b,) = anisotropic_enskog(St, phi)
        q = quenched(St, phi)
        devs.append(np.max(np.abs(b.T_ij - q.T_ij)) / np.abs(q.T_ij).max())
        assert b.extra["sigma_gamma_over_sqrtT"] > 10
    assert devs[1] < devs[0] < 0.1


def test_hot_dense_limit_approaches_the_paper_ignited_theory():
    """Large T (sigma gamma/sqrt(T) small): the two closures differ at O(b^2, (sigma gamma)^2/T) only."""
    devs = []
    for St in (10.0, 40.0):
        (b,) = anisotropic_enskog(St, 0.3)
        (p,) = ignited(St, 0.3)
        devs.append(abs(b.T / p.T - 1))
    assert devs[1] < devs[0] < 0.02


def test_root_structure():
    """Three states (stable, unstable, stable) in the dilute bistable window, one elsewhere."""
    three = anisotropic_enskog(5.0, 0.005)
    assert [b.stable for b in three] == [True, False, True]
    assert three[0].tau_p_over_tau_c > 1 > three[2].tau_p_over_tau_c
    assert len(ignited(5.0, 0.005)) == 3
    for St, phi in [(1.0, 0.05), (3.5, 0.05), (10.0, 0.1)]:
        assert len(anisotropic_enskog(St, phi)) == 1
    # the window is narrower than the paper's: at St = 10, phi = 0.005 the paper has three branches
    assert len(ignited(10.0, 0.005)) == 3 and len(anisotropic_enskog(10.0, 0.005)) == 1


def test_root_scan_is_resolution_independent():
    coarse = steady_states(10.0, 0.001, n_scan=32)
    fine = steady_states(10.0, 0.001, n_scan=128)
    assert len(coarse) == len(fine) == 3
    for (a, sa), (b, sb) in zip(coarse, fine):
        np.testing.assert_allclose(a, b, rtol=1e-8)
        assert sa == sb


def test_predict_theory_option():
    out = predict(3.5, 0.1, theory="anisotropic-enskog")
    assert out["theory"] == "anisotropic-enskog"
    assert len(out["anisotropic_enskog"]) == 1
    b = out["anisotropic_enskog"][0]
    assert b["regime"] == "anisotropic-enskog" and b["T"] > 0
    default = predict(3.5, 0.1)
    assert "anisotropic_enskog" not in default and "ignited" in default and "quenched" in default
    with pytest.raises(ParameterError, match="theory"):
        predict(3.5, 0.1, theory="nonsense")


def test_cli_theory_option_prints_second_theory():
    from click.testing import CliRunner

    from sheardiff.cli import main
    r = CliRunner().invoke(main, ["theory", "--St", "1", "--phi", "0.1", "--theory", "anisotropic-enskog"])
    assert r.exit_code == 0, r.output
    assert "anisotropic-Enskog theory" in r.output and "state 0" in r.output
    (b,) = anisotropic_enskog(1.0, 0.1)
    assert f"{b.T:.6g}" in r.output


def test_vanishing_fluid_noise_is_a_regular_limit():
    """The cited Grad-Enskog theories add a Langevin noise (bath temperature T_b); ours has none.
    T_b -> 0 is regular (states change by O(T_b)), and a strong bath with little inertia thermalises
    the particles, T_ij -> T_b delta_ij."""
    (b0,) = anisotropic_enskog(1.0, 0.1)
    (b1,) = anisotropic_enskog(1.0, 0.1, T_bath=1e-8)
    np.testing.assert_allclose(b1.T_ij, b0.T_ij, rtol=1e-5, atol=1e-7 * b0.T)
    (b2,) = anisotropic_enskog(1.0, 0.1, T_bath=1e-4)
    assert b0.T < b2.T < b0.T + 3e-4
    (hot,) = anisotropic_enskog(0.01, 0.05, T_bath=1.0)
    np.testing.assert_allclose(hot.T_ij, np.eye(3), atol=0.02)


def test_bad_stress_raises_parameter_error():
    from sheardiff.params import ParameterError
    with pytest.raises(ParameterError):
        collision_integrals(np.eye(2), PHI)
    with pytest.raises(ParameterError):
        collision_integrals(np.array([[1.0, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), PHI)
    with pytest.raises(ParameterError):
        anisotropic_enskog(np.inf, 0.1)


def test_linear_shear_ablation_is_the_paper_peculiar_source_at_isotropic_stress():
    """shear="linear": source and stress to first order in the gradient, stress work kept; at b = 0
    this is exactly the paper's (S') including the work of the viscous collisional stress."""
    from sheardiff.theory import peculiar_source as paper_peculiar_source
    from sheardiff.theory.anisotropic_enskog import Closure, peculiar_source
    for T, e in [(0.7, 1.0), (2.0, 0.6)]:
        S = peculiar_source(T * np.eye(3), PHI, e, closure=Closure(shear="linear"))
        np.testing.assert_allclose(S, paper_peculiar_source(T * np.eye(3), PHI, e, SHEAR), rtol=1e-7, atol=1e-9)
    with pytest.raises(ParameterError, match="shear"):
        Closure(shear="quadratic")
