"""Steady-state detection on a time series (paper section II: statistics are formed
after the system has reached its steady state).

The run loop records the granular temperature ``T(t)`` during the transient and asks
:func:`detect_steady_state` where its plateau starts. The truncation point is the Marginal
Standard Error Rule (MSER, White 1997) on batch means: the start ``d`` that minimises the
squared standard error of the mean of the remaining data, ``var(y[d:]) / (n - d)``. A point
still on the transient inflates the variance more than it helps the count, so the minimum sits
where the remaining drift is below the noise; overshoots are handled the same way.

The series is declared *not yet steady* (``None``) when the MSER point lies in the second half
of the series (the transient may still be going on), when fewer than ``min_batches`` batches
remain, or when the two halves of the remaining plateau differ by more than ``drift_sigma``
combined block-average errors (a slow drift the MSER cannot see). Those errors are taken from the
plateau less its straight-line trend: a growth still under way (a cold start igniting, whose
record can end while ``T`` still rises: the MSER then keeps the whole record) inflates the block
errors of the raw halves enough to pass the test.
"""
from __future__ import annotations

import math

import numpy as np

from .blocking import block_average

__all__ = ["detect_steady_state", "mser", "plateau_candidate"]


def mser(y, batch: int = 5):
    """MSER statistic on batch means. [y^2]

    Parameters
    ----------
    y : 1-d series. [any]
    batch : batch length in samples (MSER-5 by default). [-]

    Returns
    -------
    stat : array ``(n_batches,)``; ``stat[d] = var(z[d:]) / (n_batches - d)`` with ``z`` the
        batch means (the last entry, one batch, is ``inf``). [y^2]
    """
    y = np.asarray(y, dtype=float)
    m = y.shape[0] // batch
    if m < 1:
        return np.full(0, np.inf)
    z = y[: m * batch].reshape(m, batch).mean(axis=1)
    # suffix sums for var of z[d:], vectorised over d
    zr = z[::-1]
    cnt = np.arange(1, m + 1, dtype=float)
    mean = np.cumsum(zr) / cnt
    mean2 = np.cumsum(zr * zr) / cnt
    var = np.maximum(mean2 - mean * mean, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        stat = (var / cnt)[::-1]
    stat[-1] = np.inf
    return stat


def detect_steady_state(t, y, batch: int = 5, min_batches: int = 10, drift_sigma: float = 4.0):
    """Index where the plateau of ``y(t)`` starts, or ``None`` if it is not yet steady.

    Parameters
    ----------
    t : sample times, increasing, same length as ``y``. [1/gamma]
    y : the observable (e.g. granular temperature ``T``). [any]
    batch : MSER batch length. [-]
    min_batches : batches the plateau must hold at least. [-]
    drift_sigma : halves of the plateau may differ by at most this many combined errors. [-]

    Returns
    -------
    index : first sample of the steady part (``t[index]`` is the steady-state time), or
        ``None``. [-]
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or y.ndim != 1:
        raise ValueError("t and y must be 1-d arrays of the same length")
    if y.size > 1 and np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    if not np.all(np.isfinite(y)):
        return None
    m = y.size // batch
    if m < 2 * min_batches:
        return None
    scale = np.max(np.abs(y))
    if scale == 0 or np.ptp(y) <= 1e-12 * scale:
        return 0  # constant: steady from the start
    stat = mser(y, batch)
    d = int(np.argmin(stat[: m // 2 + 1]))
    if d >= m // 2:
        return None
    start = d * batch
    rest = y[start:]
    if rest.size // batch < min_batches:
        return None
    half = rest.size // 2
    m1, m2 = rest[:half].mean(), rest[half:].mean()
    # the halves' errors from the series less its straight-line trend: a trend (a transient
    # still under way) inflates block errors and would hide itself behind them
    tr = t[start:] - t[start]
    resid = rest - np.polyval(np.polyfit(tr, rest, 1), tr)
    e1 = block_average(resid[:half])[1]
    e2 = block_average(resid[half:])[1]
    err = np.hypot(e1, e2)
    if abs(m1 - m2) > drift_sigma * err and abs(m1 - m2) > 1e-12 * scale:
        return None
    return start


def plateau_candidate(y, batch: int = 5, fraction: float = 2.0 / 3.0):
    """Index where the MSER would start the plateau of ``y`` today, searched over the first
    ``fraction`` of the batches (not only the first half, as :func:`detect_steady_state` does
    before it confirms a plateau): the start of an averaging window opened before the
    confirmation. ``None`` when ``y`` holds fewer than two batches. [-]

    The last batches are left out because the MSER statistic has an end effect: over the few
    batches left there, the variance is small by chance. While ``y`` still grows the argmin
    sits at the end of the searched range; on a plateau it stays near the plateau's start as
    the series grows. The fraction 2/3 is the one of 0.5-0.8 that would have opened the windows
    of the paper's 24 points earliest on the plateau (replayed on their transient records).
    """
    stat = mser(y, batch)
    m = stat.size
    if m < 2:
        return None
    hi = max(1, int(math.ceil(fraction * m)))
    return int(np.argmin(stat[:hi])) * batch
