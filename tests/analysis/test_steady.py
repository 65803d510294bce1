"""Steady-state detection (MSER) on synthetic relaxing series."""
import numpy as np
import pytest

from sheardiff.analysis.blocking import block_average
from sheardiff.analysis.steady import detect_steady_state, mser

T = np.linspace(0.0, 100.0, 5001)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_plateau_of_exponential_approach_is_found_after_the_transient(seed):
    tau, sigma = 3.0, 0.02
    y = 1.0 - np.exp(-T / tau) + sigma * np.random.default_rng(seed).standard_normal(T.size)
    i = detect_steady_state(T, y)
    assert i is not None
    # late enough that the remaining transient is below the noise, early enough to keep data
    assert 2 * tau < T[i] < 10 * tau
    mean, err = block_average(y[i:])
    assert abs(mean - 1.0) < 3 * err


@pytest.mark.parametrize("seed", [0, 1])
def test_plateau_after_an_overshoot(seed):
    sigma = 0.02
    y = 1.0 - np.exp(-T / 4.0) * np.cos(T) + sigma * np.random.default_rng(seed).standard_normal(T.size)
    i = detect_steady_state(T, y)
    assert i is not None
    assert np.exp(-T[i] / 4.0) < 3 * sigma  # the overshoot has decayed to the noise level
    assert T[i] < 30.0
    mean, err = block_average(y[i:])
    assert abs(mean - 1.0) < 3 * err


def test_a_ramp_or_an_unfinished_transient_is_not_steady():
    rng = np.random.default_rng(4)
    noise = 0.02 * rng.standard_normal(T.size)
    assert detect_steady_state(T, 0.01 * T + noise) is None
    y = 1.0 - np.exp(-T / 3.0) + noise
    assert detect_steady_state(T[:300], y[:300]) is None  # only 2 tau of data
    assert detect_steady_state(T[:40], y[:40]) is None  # too short to say


def test_a_growth_still_under_way_is_not_steady():
    """Regression (St 10, phi 0.05, cold start): T rising like an ignition, the record ending at
    half the plateau. The MSER keeps the whole record; the trend inflates the raw halves' block
    errors; the test on the detrended halves sees it."""
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 31.25, 26 * 10)
    y = 150.0 / (1.0 + np.exp(-(t - 30.0) / 5.0)) * (1 + 0.03 * rng.standard_normal(t.size))
    assert detect_steady_state(t, y) is None
    tt = np.linspace(0.0, 120.0, 960)
    yy = 150.0 / (1.0 + np.exp(-(tt - 30.0) / 5.0)) * (1 + 0.03 * rng.standard_normal(tt.size))
    i = detect_steady_state(tt, yy)
    assert i is not None and tt[i] > 45.0  # found once the growth is over


def test_stationary_and_constant_series_are_steady_from_the_start():
    rng = np.random.default_rng(5)
    y = 1.0 + 0.1 * rng.standard_normal(T.size)
    i = detect_steady_state(T, y)
    assert i is not None and i < 0.1 * T.size
    assert detect_steady_state(T, np.full(T.size, 3.0)) == 0


def test_mser_statistic_is_the_squared_standard_error_of_the_tail():
    rng = np.random.default_rng(6)
    y = rng.standard_normal(50)
    stat = mser(y, batch=5)
    z = y.reshape(10, 5).mean(axis=1)
    for d in range(9):
        assert stat[d] == pytest.approx(z[d:].var() / (10 - d))
    with pytest.raises(ValueError):
        detect_steady_state(T[:10], np.ones(9))
