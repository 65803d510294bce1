"""Steady-state detection (MSER) on synthetic relaxing series."""
import numpy as np
import pytest

from sheardiff.analysis.blocking import block_average
from sheardiff.analysis.steady import detect_steady_state, mser, plateau_candidate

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


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_plateau_candidate_sees_a_plateau_before_it_can_be_confirmed(seed):
    """A ramp to t = 40, then a noisy plateau, recorded up to t = 60: too short for the detection
    (the plateau start lies in the second half of the record), but the candidate (over the first
    two thirds of the batches) falls within a few batches after the ramp's end."""
    t = np.linspace(0.0, 60.0, 601)
    y = np.minimum(t / 40.0, 1.0) + 0.02 * np.random.default_rng(seed).standard_normal(t.size)
    assert detect_steady_state(t, y) is None
    i = plateau_candidate(y)
    assert i is not None and 38.0 <= t[i] <= 46.0


def test_the_plateau_candidate_of_a_growth_sits_at_the_end_of_its_range():
    """On a series still growing, the candidate is the last batch of the searched two thirds:
    a window opened there is reopened later (the run loop's rule), never kept on the growth."""
    t = np.linspace(0.0, 60.0, 600)
    y = 1.0 - np.exp(-t / 100.0)
    i = plateau_candidate(y)
    m = y.size // 5
    assert i == (int(np.ceil(2.0 * m / 3.0)) - 1) * 5
    assert t[i] > 0.5 * t[-1]  # a growth never gives an early plateau start


def test_a_series_shorter_than_two_batches_has_no_candidate():
    assert plateau_candidate(np.ones(9)) is None
    assert plateau_candidate(np.arange(10.0)) is not None
