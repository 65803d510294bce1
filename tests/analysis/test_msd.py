"""Multi-tau MSD against the brute-force MSD, and D by Eq. (10) on Ornstein-Uhlenbeck data."""
import math

import numpy as np
import pytest

from sheardiff.analysis.msd import MultiTauMSD, diffusion_from_msd, local_loglog_slope, msd_naive


def _level_lags(acc, k):
    """Lags (in samples) that level k of the accumulator owns."""
    c = acc.correlator
    return [j * c.level_ratio**k for j in range(c.first_lag_index(k), c.block_length)]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("B,m", [(4, 2), (5, 5), (8, 2)])
def test_multitau_msd_equals_brute_force_on_every_level(seed, B, m):
    rng = np.random.default_rng(seed)
    N, n, dt = 6, 600, 0.25
    X = np.cumsum(rng.standard_normal((n, N, 3)), axis=0) + rng.standard_normal((N, 3))
    X[:, :, 0] += 0.3 * X[:, :, 1]  # correlated components: off-diagonal MSD
    acc = MultiTauMSD(N, dt, block_length=B, n_groups=3, level_ratio=m)
    for x in X:
        acc.update(x)
    lags = np.rint(acc.lags / dt).astype(int)
    checked = 0
    for k in range(acc.correlator.n_levels):
        stride = m**k
        _, naive = msd_naive(X[::stride], dt * stride)
        for L in _level_lags(acc, k):
            if L // stride <= naive.shape[0] and L in lags:
                got = acc.msd[lags.tolist().index(L)]
                assert np.allclose(got, naive[L // stride - 1], rtol=1e-12, atol=0)
                checked += 1
    assert checked >= 8
    # level 0 uses every time origin: identical to the all-origins brute force
    _, naive0 = msd_naive(X, dt)
    for L in range(1, B):
        assert np.allclose(acc.msd[lags.tolist().index(L)], naive0[L - 1], rtol=1e-12)
    # the groups partition the particles
    sizes = np.diff((np.arange(4) * N) // 3)  # contiguous blocks
    assert np.allclose((acc.msd_groups * sizes[None, :, None, None]).sum(axis=1) / N, acc.msd)


def test_multitau_memory_is_logarithmic_and_lags_reach_the_run_length():
    N, n = 3, 5000
    acc = MultiTauMSD(N, 1.0, block_length=16, level_ratio=2)
    X = np.zeros((N, 3))
    for s in range(n):
        X[:, 0] = s
        acc.update(X)
    assert acc.correlator.n_levels == int(math.log2(n - 1)) + 1
    assert acc.correlator.buffer_shapes == [(16, 3, N)] * acc.correlator.n_levels  # no velocity buffers
    assert acc.lags[0] == 1.0 and acc.lags[-1] <= n - 1 and acc.lags[-1] > (n - 1) / 2
    assert np.all(np.diff(acc.lags) > 0)
    assert np.max(acc.lags[1:] / acc.lags[:-1]) <= 2.0 + 1e-12  # dense: <= m between levels
    # ballistic motion x1 = t: msd_11 = lag^2 exactly
    assert np.allclose(acc.msd[:, 0, 0], acc.lags**2)
    with pytest.raises(ValueError):
        acc.update(np.zeros((N + 1, 3)))


def test_local_loglog_slope_of_power_laws():
    t = np.geomspace(0.1, 100, 40)
    assert np.allclose(local_loglog_slope(t, 3 * t**2), 2.0)
    assert np.allclose(local_loglog_slope(t, np.stack([t, t**1.5], axis=1)), [[1.0, 1.5]])


def test_diffusion_from_the_exact_ou_msd():
    """OU velocity, correlation time tau: MSD = 2 D [t - tau (1 - exp(-t/tau))], D = sigma^2 tau."""
    tau = 0.5
    D_true = np.array([[1.0, 0.3, 0.0], [0.3, 0.5, -0.1], [0.0, -0.1, 0.8]]) * tau
    t = np.geomspace(0.01, 500, 150)
    msd = 2 * D_true[None] * (t - tau * (1 - np.exp(-t / tau)))[:, None, None]
    fit = diffusion_from_msd(t, msd)
    assert fit.diffusive
    assert np.allclose(fit.D, D_true, rtol=1e-4, atol=1e-6)
    # the window opens where the slope is within 0.1 of 1: t/tau about 10
    assert 5 * tau < fit.t_start < 20 * tau and fit.t_end == pytest.approx(500)


def test_ballistic_msd_has_no_diffusive_window():
    t = np.geomspace(0.01, 10, 60)
    msd = np.zeros((t.size, 3, 3))
    msd[:, [0, 1, 2], [0, 1, 2]] = (t**2)[:, None]
    fit = diffusion_from_msd(t, msd)
    assert not fit.diffusive
    assert np.allclose(fit.slopes, 2.0)


def test_msd_diffusion_of_simulated_ou_process(ou_run):
    msd, _, D_true = ou_run
    fit = msd.diffusion()
    assert fit.diffusive
    assert np.all(np.isfinite(fit.D_err)) and np.all(np.diag(fit.D_err) < 0.1 * np.diag(D_true))
    assert np.all(np.abs(fit.D - D_true) < 4 * fit.D_err + 1e-3)
    assert fit.t_start > 5 * 1.0  # several correlation times after the ballistic regime
