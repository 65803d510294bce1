"""Velocity distribution per component (paper section III: the pdf f and its
Maxwellian f0, Eq. (3)).

:class:`VelocityPDF` histograms the peculiar velocity ``C`` of every particle at every sample
on fixed bins; :attr:`VelocityPDF.pdf` is normalised by all samples, so that
``sum(pdf * width) = 1 - fraction_outside`` (samples outside the bins are counted, not lost).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS

__all__ = ["VelocityPDF"]


@njit(**JIT_FLAGS)
def _histogram_components(C, lo, width, counts, outside):
    """Add each component of ``C`` (N, 3) [gamma a] to ``counts`` (3, n_bins) on uniform bins."""
    n_bins = counts.shape[1]
    for p in range(C.shape[0]):
        for a in range(3):
            b = int(np.floor((C[p, a] - lo) / width))
            if 0 <= b < n_bins:
                counts[a, b] += 1
            else:
                outside[a] += 1


class VelocityPDF:
    """Accumulator of the pdf of ``C_1, C_2, C_3`` on uniform bins.

    Parameters
    ----------
    v_max : bins cover ``[-v_max, v_max]``. [gamma a]
    n_bins : number of bins. [-]

    ``update(C)`` with ``C`` (N, 3) [gamma a]; read ``edges``, ``centers`` [gamma a], ``pdf``
    (3, n_bins) [1/(gamma a)], ``counts``, ``n_samples`` and ``fraction_outside`` (3,).
    """

    def __init__(self, v_max: float, n_bins: int = 101):
        if not (v_max > 0 and np.isfinite(v_max)):
            raise ValueError(f"v_max must be a finite number > 0; got {v_max}")
        if n_bins < 1:
            raise ValueError("n_bins must be >= 1")
        self.v_max = float(v_max)
        self.n_bins = int(n_bins)
        self.edges = np.linspace(-self.v_max, self.v_max, self.n_bins + 1)
        self.width = 2.0 * self.v_max / self.n_bins
        self.counts = np.zeros((3, self.n_bins), dtype=np.int64)
        self.outside = np.zeros(3, dtype=np.int64)

    def update(self, C) -> "VelocityPDF":
        """Add one sample of peculiar velocities ``(N, 3)``."""
        C = np.ascontiguousarray(C, dtype=np.float64)
        if C.ndim != 2 or C.shape[1] != 3:
            raise ValueError(f"expected an (N, 3) array; got {C.shape}")
        _histogram_components(C, -self.v_max, self.width, self.counts, self.outside)
        return self

    @property
    def centers(self) -> np.ndarray:
        """Bin centres. [gamma a]"""
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    @property
    def n_samples(self) -> int:
        """Velocity values histogrammed per component. [-]"""
        return int(self.counts[0].sum() + self.outside[0])

    @property
    def pdf(self) -> np.ndarray:
        """Probability density per component, (3, n_bins). [1/(gamma a)]"""
        n = self.counts.sum(axis=1) + self.outside
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(n[:, None] > 0, self.counts / (n[:, None] * self.width), 0.0)

    @property
    def fraction_outside(self) -> np.ndarray:
        """Fraction of the values beyond ``+-v_max``, per component. [-]"""
        n = self.counts.sum(axis=1) + self.outside
        return np.where(n > 0, self.outside / np.maximum(n, 1), 0.0)
