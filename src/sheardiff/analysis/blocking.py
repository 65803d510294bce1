"""Block averages with statistical errors (Flyvbjerg & Petersen 1989, level as in Lee et al. 2011).

A time series of a stationary observable (the kinetic stress ``T_ij(t)`` sampled along a run,
paper section III) is correlated in time, so ``std/sqrt(n)`` underestimates the error of its mean.
Blocking replaces the series by means of neighbouring pairs, again and again; once the blocks
are longer than the correlation time the naive variance of the mean of the blocked series is
the true one. The level is chosen automatically by the criterion of Lee, Drummond & Needs
(Phys. Rev. B 83, 245113 (2011)): the smallest block length ``B = 2^k`` with
``B^3 > 2 n (sigma_B / sigma_0)^4``, which balances the bias of too short blocks (about
``-2 tau_int / B``) against the noise of too few blocks.

Everything is vectorised over trailing axes: a series of shape ``(n, 3, 3)`` gives a mean and an
error of shape ``(3, 3)``, each component with its own blocking level.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BlockingAnalysis", "block_average", "blocking_levels"]


def blocking_levels(series, min_blocks: int = 4):
    """Variance-of-the-mean estimates at every blocking level (Flyvbjerg & Petersen).

    Parameters
    ----------
    series : array ``(n, ...)``; axis 0 is time (equally spaced samples). [any]
    min_blocks : stop blocking when fewer blocks than this would remain. [-]

    Returns
    -------
    n_blocks : int array ``(K,)``, number of blocks at each level. [-]
    var_mean : array ``(K, ...)``, ``s_k^2 / (n_k - 1)`` (``s_k^2`` the biased variance of the
        blocked series): the estimate of the variance of the mean at level ``k``. [any^2]
    """
    x = np.asarray(series, dtype=float)
    if x.ndim == 0 or x.shape[0] < 2:
        raise ValueError("block averaging needs a series of at least 2 samples along axis 0")
    n_blocks, var_mean = [], []
    while x.shape[0] >= max(min_blocks, 2):
        n = x.shape[0]
        dev = x - x.mean(axis=0)
        n_blocks.append(n)
        var_mean.append(np.mean(dev * dev, axis=0) / (n - 1))
        m = n // 2
        x = 0.5 * (x[0 : 2 * m : 2] + x[1 : 2 * m : 2])
    if not n_blocks:
        raise ValueError(f"block averaging needs at least {min_blocks} samples")
    return np.asarray(n_blocks), np.asarray(var_mean)


@dataclass(frozen=True)
class BlockingAnalysis:
    """Result of :func:`block_average` with the diagnostics.

    Attributes
    ----------
    mean : mean of the series. [any]
    err : standard error of the mean at the chosen level. [any]
    level : chosen blocking level per component (``-1`` where no level met the criterion and
        the coarsest level was used: the error is then a lower bound). [-]
    n_blocks : blocks at each level. [-]
    var_mean : variance-of-the-mean estimate per level. [any^2]
    """

    mean: np.ndarray
    err: np.ndarray
    level: np.ndarray
    n_blocks: np.ndarray
    var_mean: np.ndarray


def block_average(series, return_analysis: bool = False):
    """Mean and standard error of a correlated, stationary time series.

    Parameters
    ----------
    series : array ``(n, ...)``; axis 0 is time, equally spaced. [any]
    return_analysis : also return the :class:`BlockingAnalysis`.

    Returns
    -------
    mean, err : arrays of shape ``series.shape[1:]`` (floats for a 1-d series). [any]
    """
    x = np.asarray(series, dtype=float)
    n_blocks, var_mean = blocking_levels(x)
    K = len(n_blocks)
    shape = (K,) + (1,) * (var_mean.ndim - 1)
    block_length = (2.0 ** np.arange(K)).reshape(shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(var_mean[0] > 0, var_mean / var_mean[0], 1.0)
    passed = block_length**3 > 2.0 * x.shape[0] * ratio**2
    any_pass = passed.any(axis=0)
    level = np.where(any_pass, np.argmax(passed, axis=0), K - 1)
    chosen = np.take_along_axis(var_mean, level[None, ...] if np.ndim(level) else np.array([level]), axis=0)[0]
    err = np.sqrt(np.maximum(chosen, 0.0))
    mean = x.mean(axis=0)
    level = np.where(any_pass, level, -1)
    if np.ndim(mean) == 0:
        mean, err, level = float(mean), float(err), int(level)
    if return_analysis:
        return mean, err, BlockingAnalysis(np.asarray(mean), np.asarray(err), np.asarray(level), n_blocks, var_mean)
    return mean, err
