"""Multi-tau correlator of a particle trajectory: MSD, velocity autocorrelation and the
displacement-velocity correlation, in one pass over memory.

Fed at equal intervals with the peculiar displacement ``P = int C dt`` (``State.disp``) and the
peculiar velocity ``C`` of ``M`` tracked particles, it accumulates, over all time origins ``t0``
and particles, for the lags ``t`` of a multi-tau ("order-n", Dubbeldam et al., Mol. Simul. 35,
1084 (2009)) ladder:

- ``<dP_a dP_b>`` with ``dP = P(t0 + t) - P(t0)``: the MSD tensor of Eq. (10);
- ``<C_a(t0) C_b(t0 + t)>``: the velocity autocorrelation (not symmetric in shear);
- ``<dP_a(t) C_b(t0)>``: the displacement-velocity correlation. For a stationary process it is
  exactly the running Green-Kubo integral ``int_0^t <C_a(s) C_b(0)> ds`` (``dP`` *is* the time
  integral of ``C``), with no quadrature error however coarse the sampling: its plateau is the
  full, non-symmetric self-diffusion tensor ``D_ab = int_0^inf <C_a(t) C_b(0)> dt``
  (docs/theory.md, "Self-diffusion tensor").

Level ``k`` keeps the last ``B`` samples taken every ``m^k`` sample intervals and gives the lags
``j m^k``, ``j_min(k) <= j <= B - 1`` (``j_min(0) = 0``, then the lags the finer level lacks);
every sample of level ``k`` is a time origin, so level ``k`` is *exactly* the all-origins
correlation of the trajectory subsampled every ``m^k`` samples (checked against brute force in
the tests). Memory ``O(M B log_m n)``, work ``O(M B)`` per sample. Particle ``p`` belongs to
error group ``floor(p G / M)`` (contiguous blocks; particle indices carry no spatial order).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import REDUCTION_FLAGS

__all__ = ["MultiTau", "MultiTauView"]


@njit(**REDUCTION_FLAGS)
def _accumulate_level(ring_p, ring_c, head, j_first, n_lags, n_groups, spp, spc, scc):
    """Add the products of the newest sample, already in slot ``head`` of one level's ring, with
    the ring's samples of lags ``j_first <= j <= n_lags`` (slot ``(head - j) mod B``).

    ring_p, ring_c : (B, 3, M) samples, component-major (size 0 in axis 2 = absent). [a], [gamma a]
    spp : (B, G, 3, 3) sums of dP_a dP_b (upper triangle). [a^2]
    spc : (B, G, 3, 3) sums of dP_a C_b(t0). [gamma a^2]
    scc : (B, G, 3, 3) sums of C_a(t0) C_b(t). [(gamma a)^2]
    Lag ``j = 0`` pairs the sample with itself (``dP = 0``: only ``scc`` is added there).

    Per lag and group, three loops over the group's particles, one per correlation (9, 6 and 9
    sums held in registers), on contiguous rows (the component-major layout), that LLVM
    vectorises: the additions are reordered (:data:`sheardiff._jit.REDUCTION_FLAGS`), which moves
    a sum by a few units in its last place. One loop with all 24 sums spills them out of the 16
    vector registers (2.2-2.5x slower at M = 1320-7921, the same sums to the bit;
    benchmarks/README, 0.6.5). The particle bounds are unsigned: numba then indexes without the
    negative-index wrap-around, which would keep the loop scalar.
    """
    has_p = ring_p.shape[2] > 0
    has_c = ring_c.shape[2] > 0
    B = ring_p.shape[0] if has_p else ring_c.shape[0]
    M = ring_p.shape[2] if has_p else ring_c.shape[2]
    for j in range(j_first, n_lags + 1):
        slot = (head - j) % B
        for g in range(n_groups):
            p0 = np.uint64((g * M) // n_groups)
            p1 = np.uint64(((g + 1) * M) // n_groups)
            if has_c:
                a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = a8 = 0.0
                for p in range(p0, p1):
                    c0 = ring_c[head, 0, p]
                    c1 = ring_c[head, 1, p]
                    c2 = ring_c[head, 2, p]
                    o0 = ring_c[slot, 0, p]
                    o1 = ring_c[slot, 1, p]
                    o2 = ring_c[slot, 2, p]
                    a0 += o0 * c0
                    a1 += o0 * c1
                    a2 += o0 * c2
                    a3 += o1 * c0
                    a4 += o1 * c1
                    a5 += o1 * c2
                    a6 += o2 * c0
                    a7 += o2 * c1
                    a8 += o2 * c2
                scc[j, g, 0, 0] += a0
                scc[j, g, 0, 1] += a1
                scc[j, g, 0, 2] += a2
                scc[j, g, 1, 0] += a3
                scc[j, g, 1, 1] += a4
                scc[j, g, 1, 2] += a5
                scc[j, g, 2, 0] += a6
                scc[j, g, 2, 1] += a7
                scc[j, g, 2, 2] += a8
            if not has_p or j == 0:
                continue
            m0 = m1 = m2 = m3 = m4 = m5 = 0.0
            for p in range(p0, p1):
                d0 = ring_p[head, 0, p] - ring_p[slot, 0, p]
                d1 = ring_p[head, 1, p] - ring_p[slot, 1, p]
                d2 = ring_p[head, 2, p] - ring_p[slot, 2, p]
                m0 += d0 * d0
                m1 += d0 * d1
                m2 += d0 * d2
                m3 += d1 * d1
                m4 += d1 * d2
                m5 += d2 * d2
            spp[j, g, 0, 0] += m0
            spp[j, g, 0, 1] += m1
            spp[j, g, 0, 2] += m2
            spp[j, g, 1, 1] += m3
            spp[j, g, 1, 2] += m4
            spp[j, g, 2, 2] += m5
            if not has_c:
                continue
            x0 = x1 = x2 = x3 = x4 = x5 = x6 = x7 = x8 = 0.0
            for p in range(p0, p1):
                d0 = ring_p[head, 0, p] - ring_p[slot, 0, p]
                d1 = ring_p[head, 1, p] - ring_p[slot, 1, p]
                d2 = ring_p[head, 2, p] - ring_p[slot, 2, p]
                o0 = ring_c[slot, 0, p]
                o1 = ring_c[slot, 1, p]
                o2 = ring_c[slot, 2, p]
                x0 += d0 * o0
                x1 += d0 * o1
                x2 += d0 * o2
                x3 += d1 * o0
                x4 += d1 * o1
                x5 += d1 * o2
                x6 += d2 * o0
                x7 += d2 * o1
                x8 += d2 * o2
            spc[j, g, 0, 0] += x0
            spc[j, g, 0, 1] += x1
            spc[j, g, 0, 2] += x2
            spc[j, g, 1, 0] += x3
            spc[j, g, 1, 1] += x4
            spc[j, g, 1, 2] += x5
            spc[j, g, 2, 0] += x6
            spc[j, g, 2, 1] += x7
            spc[j, g, 2, 2] += x8


class MultiTau:
    """Multi-tau accumulator of ``<dP dP>``, ``<C C>`` and ``<dP C>`` (module docstring).

    Parameters
    ----------
    n_particles : number of tracked particles ``M``. [-]
    sample_interval : time between two calls of :meth:`update`. [1/gamma]
    block_length : ``B``, samples kept per level. [-]
    n_groups : particle groups kept apart for error bars. [-]
    level_ratio : ``m``, sampling stride ratio between levels. [-]
    displacement, velocity : which of ``P`` and ``C`` are fed (both: all three correlations).
    """

    def __init__(self, n_particles: int, sample_interval: float, block_length: int = 16, n_groups: int = 8,
                 level_ratio: int = 2, displacement: bool = True, velocity: bool = True):
        if n_particles < 1:
            raise ValueError("n_particles must be >= 1")
        if not (sample_interval > 0 and math.isfinite(sample_interval)):
            raise ValueError(f"sample_interval must be a finite number > 0; got {sample_interval}")
        if not (2 <= level_ratio <= block_length):
            raise ValueError("need 2 <= level_ratio <= block_length")
        if not (displacement or velocity):
            raise ValueError("feed at least one of displacement and velocity")
        self.n_particles = int(n_particles)
        self.sample_interval = float(sample_interval)
        self.block_length = int(block_length)
        self.level_ratio = int(level_ratio)
        self.n_groups = int(max(1, min(n_groups, n_particles)))
        self.displacement = bool(displacement)
        self.velocity = bool(velocity)
        self._group_size = np.diff((np.arange(self.n_groups + 1) * self.n_particles) // self.n_groups).astype(float)
        self._levels: list[dict] = []
        self.n_samples = 0
        self._empty = np.zeros((3, 0))

    # ------------------------------------------------------------------ feeding
    def first_lag_index(self, k: int) -> int:
        """First ``j`` of the lags ``j m^k`` that level ``k`` owns (0 at level 0). [-]"""
        return 0 if k == 0 else (self.block_length - 1) // self.level_ratio + 1

    _j_first = first_lag_index

    @property
    def n_levels(self) -> int:
        """Levels in use (``log_m`` of the samples fed, plus one). [-]"""
        return len(self._levels)

    @property
    def buffer_shapes(self) -> list[tuple]:
        """Shapes of the ring buffers of every level: ``(B, 3, M)`` for each quantity fed. [-]"""
        return [lev[q].shape for lev in self._levels for q in ("P", "C") if lev[q].shape[2] > 0]

    def _add_level(self):
        """A new level, seeded with the first sample (every level's first time origin is t = 0)."""
        B, M, G = self.block_length, self.n_particles, self.n_groups
        lev = {"P": np.empty((B, 3, M if self.displacement else 0)),
               "C": np.empty((B, 3, M if self.velocity else 0)),
               "head": 1, "stored": 1,
               "pp": np.zeros((B, G, 3, 3)), "pc": np.zeros((B, G, 3, 3)), "cc": np.zeros((B, G, 3, 3)),
               "count": np.zeros(B, dtype=np.int64)}
        lev["P"][0] = self._first[0]
        lev["C"][0] = self._first[1]
        self._levels.append(lev)

    def _as_sample(self, values, fed: bool, name: str):
        """The sample as a contiguous (3, M) array (component-major, the rings' layout)."""
        if not fed:
            if values is not None:
                raise ValueError(f"this accumulator was built without {name}")
            return self._empty
        x = np.asarray(values, dtype=np.float64)
        if x.shape != (self.n_particles, 3):
            raise ValueError(f"expected {name} of shape ({self.n_particles}, 3); got {x.shape}")
        return np.ascontiguousarray(x.T)

    def update(self, disp=None, velocity=None) -> "MultiTau":
        """Feed the next sample (``(M, 3)`` arrays), one ``sample_interval`` after the previous one."""
        P = self._as_sample(disp, self.displacement, "disp")
        C = self._as_sample(velocity, self.velocity, "velocity")
        s = self.n_samples
        B, m = self.block_length, self.level_ratio
        if s == 0:
            self._first = (P.copy(), C.copy())
            self._add_level()
            lev = self._levels[0]
            _accumulate_level(lev["P"], lev["C"], 0, 0, 0, self.n_groups, lev["pp"], lev["pc"], lev["cc"])
            lev["count"][0] += 1
            self.n_samples = 1
            return self
        k, stride = 0, 1
        while s % stride == 0 and stride <= s:
            if k == len(self._levels):
                self._add_level()
            lev = self._levels[k]
            n_lags = min(lev["stored"], B - 1)
            j_first = self._j_first(k)
            # the sample takes the slot of the oldest (lag B, never used); lag j is then slot head - j
            head = lev["head"]
            if self.displacement:
                lev["P"][head] = P
            if self.velocity:
                lev["C"][head] = C
            if n_lags >= j_first:
                _accumulate_level(lev["P"], lev["C"], head, j_first, n_lags, self.n_groups,
                                  lev["pp"], lev["pc"], lev["cc"])
                lev["count"][j_first: n_lags + 1] += 1
            lev["head"] = (head + 1) % B
            lev["stored"] += 1
            k += 1
            stride *= m
        self.n_samples = s + 1
        return self

    # ------------------------------------------------------------------ results
    @property
    def duration(self) -> float:
        """Time spanned by the samples fed so far. [1/gamma]"""
        return max(self.n_samples - 1, 0) * self.sample_interval

    def _collect(self, name: str, symmetric: bool):
        lags, sums, counts = [], [], []
        for k, lev in enumerate(self._levels):
            for j in range(self._j_first(k), self.block_length):
                if lev["count"][j] > 0:
                    lags.append(j * self.level_ratio**k)
                    sums.append(lev[name][j])
                    counts.append(lev["count"][j])
        G = self.n_groups
        if not lags:
            return np.zeros(0), np.zeros((0, 3, 3)), np.zeros((0, G, 3, 3)), np.zeros(0, dtype=np.int64)
        sums = np.asarray(sums)
        if symmetric:
            for a in range(3):
                for b in range(a):
                    sums[:, :, a, b] = sums[:, :, b, a]
        counts = np.asarray(counts, dtype=np.int64)
        total = sums.sum(axis=1) / (counts * self.n_particles)[:, None, None]
        groups = sums / (counts[:, None, None, None] * self._group_size[None, :, None, None])
        return np.asarray(lags, dtype=float) * self.sample_interval, total, groups, counts

    def msd(self):
        """``(lags, <dP_a dP_b>, per-group, n_origins)``; lags from one interval on. [1/gamma], [a^2]"""
        t, v, g, n = self._collect("pp", True)
        return t[1:], v[1:], g[1:], n[1:]

    def vacf(self):
        """``(lags, <C_a(0) C_b(t)>, per-group, n_origins)``; lags from 0. [1/gamma], [(gamma a)^2]"""
        return self._collect("cc", False)

    def displacement_velocity(self):
        """``(lags, <dP_a(t) C_b(0)>, per-group, n_origins)``: the running Green-Kubo integral,
        lags from 0 (where it is 0). [1/gamma], [gamma a^2]"""
        return self._collect("pc", False)


class MultiTauView:
    """Base of the single-quantity accumulators (``analysis.msd.MultiTauMSD``,
    ``analysis.green_kubo.MultiTauVACF``): a :class:`MultiTau` fed with one quantity.

    Parameters as :class:`MultiTau`; subclasses set ``quantity`` (``"disp"`` or ``"velocity"``).
    """

    quantity = "disp"

    def __init__(self, n_particles: int, sample_interval: float, block_length: int = 16,
                 n_groups: int = 8, level_ratio: int = 2):
        #: the underlying :class:`MultiTau` (levels, buffers)
        self.correlator = MultiTau(n_particles, sample_interval, block_length=block_length, n_groups=n_groups,
                                   level_ratio=level_ratio, displacement=self.quantity == "disp",
                                   velocity=self.quantity == "velocity")

    def update(self, values):
        """Feed the next sample ``(N, 3)``, one ``sample_interval`` after the previous one."""
        self.correlator.update(**{self.quantity: values})
        return self

    @property
    def duration(self) -> float:
        """Time spanned by the samples fed so far. [1/gamma]"""
        return self.correlator.duration
