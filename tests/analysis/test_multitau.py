"""The combined multi-tau correlator against brute force, and the exact Green-Kubo integral."""
import numpy as np
import pytest

from sheardiff.analysis.green_kubo import green_kubo_from_running, vacf_naive
from sheardiff.analysis.msd import msd_naive
from sheardiff.analysis.multitau import MultiTau


def _trajectory(n=160, N=23, seed=1, dt=0.1):
    rng = np.random.default_rng(seed)
    C = rng.normal(size=(n, N, 3))
    C[:, :, 0] += 0.5 * C[:, :, 1]  # correlated components: the tensors are not diagonal
    P = np.cumsum(C, axis=0) * dt
    return P, C


def _cross_naive(P, C, dt):
    """<[P_a(t0 + m) - P_a(t0)] C_b(t0)> over all origins, m = 0..n-1."""
    n = P.shape[0]
    out = np.zeros((n, 3, 3))
    for m in range(1, n):
        d = P[m:] - P[:-m]
        out[m] = np.einsum("oni,onj->ij", d, C[:-m]) / (d.shape[0] * d.shape[1])
    return dt * np.arange(n), out


@pytest.mark.parametrize("level", [0, 1, 2])
def test_each_level_is_the_all_origins_correlation_of_the_subsampled_trajectory(level):
    P, C = _trajectory()
    dt, B, m = 0.1, 8, 2
    acc = MultiTau(P.shape[1], dt, block_length=B, n_groups=4, level_ratio=m)
    for k in range(P.shape[0]):
        acc.update(P[k], C[k])
    stride = m**level
    Ps, Cs = P[::stride], C[::stride]
    _, msd_ref = msd_naive(Ps, dt * stride)
    _, vacf_ref = vacf_naive(Cs, dt * stride)
    _, cross_ref = _cross_naive(Ps, Cs, dt * stride)
    j_first = 0 if level == 0 else (B - 1) // m + 1
    lags, msd, _, _ = acc.msd()
    glags, vacf, _, _ = acc.vacf()
    _, cross, _, _ = acc.displacement_velocity()
    for j in range(max(j_first, 1), B):
        lag = j * stride * dt
        k = int(np.argmin(np.abs(lags - lag)))
        assert lags[k] == pytest.approx(lag)
        np.testing.assert_allclose(msd[k], msd_ref[j - 1], rtol=1e-12, atol=1e-14)
        g = int(np.argmin(np.abs(glags - lag)))
        np.testing.assert_allclose(vacf[g], vacf_ref[j], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(cross[g], cross_ref[j], rtol=1e-12, atol=1e-14)
    if level == 0:
        np.testing.assert_allclose(vacf[0], vacf_ref[0], rtol=1e-12)
        assert np.all(cross[0] == 0.0)


def test_groups_average_to_the_total():
    P, C = _trajectory(N=37)
    acc = MultiTau(37, 0.1, block_length=8, n_groups=5)
    for k in range(P.shape[0]):
        acc.update(P[k], C[k])
    sizes = np.diff((np.arange(6) * 37) // 5)
    for total, groups in (acc.msd()[1:3], acc.vacf()[1:3], acc.displacement_velocity()[1:3]):
        np.testing.assert_allclose((groups * sizes[None, :, None, None]).sum(axis=1) / 37, total, rtol=1e-12)


def test_running_green_kubo_integral_of_an_ornstein_uhlenbeck_velocity_is_T_tau():
    """C relaxes on tau with variance T: D = int <C(t) C(0)> dt = T tau, exactly; sampled every
    0.5 tau, far too coarse for a quadrature of the VACF, the displacement-velocity correlation
    still gives it (the displacement is integrated finely)."""
    rng = np.random.default_rng(3)
    N, tau, T, h, sub = 2000, 1.0, 2.0, 0.01, 50  # fine integration step h, a sample every 0.5 tau
    C = rng.normal(scale=np.sqrt(T), size=(N, 3))
    P = np.zeros((N, 3))
    a = np.exp(-h / tau)
    acc = MultiTau(N, sub * h, block_length=16, n_groups=8)
    for k in range(4000):
        if k % sub == 0:
            acc.update(P, C)
        Cn = a * C + np.sqrt(T * (1 - a * a)) * rng.normal(size=(N, 3))
        P += 0.5 * (C + Cn) * h
        C = Cn
    lags, running, groups, _ = acc.displacement_velocity()
    fit = green_kubo_from_running(lags, running, 3 * T, groups, max_lag=0.3 * acc.duration)
    assert fit.converged
    np.testing.assert_allclose(np.diag(fit.D), T * tau, rtol=0.08)
    assert np.all(np.abs(fit.D - np.diag(np.diag(fit.D))) < 0.1 * T * tau)
