"""Profiles across the gradient direction: n(x2), u1(x2), T_ij(x2), and whether the run stayed
homogeneous (uniform density, mean velocity the imposed shear u1 = gamma x2).

The box ``[0, L)`` along x2 is cut into ``n_bins`` equal slabs. Per slab and over the averaging
window: the number density ``n(x2)`` [1/a^3], the mean lab-frame velocity ``u1(x2) = gamma <x2>
+ <C1>`` [gamma a] (``gamma x2`` in a homogeneous state), the slip ``<C1>(x2) = u1 - gamma <x2>``
[gamma a] (0 in a homogeneous state) and the kinetic stress ``T_ij(x2) = <C_i C_j>`` [(gamma
a)^2] of the particles in the slab, ``C = v - gamma x2 e1`` the peculiar velocity.

Errors: the samples are gathered into ``n_batches`` consecutive batches (merged pairwise and
doubled in length whenever they are full, so the memory is fixed); the batch estimates are
blocked (:func:`sheardiff.analysis.blocking.blocking_levels`, at least 8 blocks) and the level of
the largest variance of the mean pooled over the slabs is used for all of them (one standard
error; a per-element level choice is too noisy with a few dozen batches).

Homogeneity: ``homogeneity_z`` is the largest ``|n(x2) - N/L^3| / err`` and ``|<C1>(x2)| / err``
over the slabs, ``err`` the pooled error (what a slab of a homogeneous state scatters by); the run is ``homogeneous`` (1) when it is at most ``z_max`` (default 4), else 0
(a shear band, a density layer, a clustered state); NaN when the window is too short for errors.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ..analysis.blocking import blocking_levels
from ..analysis.slabs import add_slab_sums_batch
from ..params import ParameterError
from .base import Output, Sampler, batch_of

__all__ = ["Profiles"]


class Profiles(Sampler):
    """Slab profiles along x2 with batch errors and a homogeneity flag (module docstring).

    n_bins : slabs across ``[0, L)`` in x2, >= 2. [-]
    n_batches : batches of consecutive samples for the errors, even, >= 8. [-]
    z_max : largest deviation, in standard errors, of a homogeneous run. [-]
    """

    outputs = (
        Output("homogeneous", (), "1",
               "1 if n(x2) and u1(x2) - gamma x2 stay within z_max standard errors of uniform shear, else 0",
               summary="homogeneous"),
        Output("homogeneity_z", (), "1", "largest |deviation|/error of n(x2) and <C1>(x2) from uniform shear",
               summary="homogeneity_z"),
        Output("density_profile", ("x2_bin",), "1/a^3", "number density n(x2) across the gradient direction"),
        Output("density_profile_err", ("x2_bin",), "1/a^3", "standard error of n(x2) (batch blocking)"),
        Output("u1_profile", ("x2_bin",), "gamma a",
               "mean flow velocity u1(x2) = gamma <x2> + <C1> of a slab (gamma x2 when homogeneous)"),
        Output("u1_profile_err", ("x2_bin",), "gamma a", "standard error of u1(x2) (batch blocking)"),
        Output("slip_profile", ("x2_bin",), "gamma a",
               "mean peculiar velocity <C1>(x2) = u1(x2) - gamma <x2> of a slab (0 when homogeneous)"),
        Output("slip_profile_err", ("x2_bin",), "gamma a", "standard error of <C1>(x2) (batch blocking)"),
        Output("T_ij_profile", ("x2_bin", "i", "j"), "(gamma a)^2", "kinetic stress <C_i C_j> of a slab"),
        Output("T_ij_profile_err", ("x2_bin", "i", "j"), "(gamma a)^2",
               "standard error of the slab kinetic stress (batch blocking)"),
    )

    def __init__(self, n_bins: int = 12, n_batches: int = 64, z_max: float = 4.0):
        if isinstance(n_bins, bool) or not isinstance(n_bins, (int, np.integer)) or n_bins < 2:
            raise ParameterError(f"n_bins must be an integer >= 2; got {n_bins!r}")
        if isinstance(n_batches, bool) or not isinstance(n_batches, (int, np.integer)) or n_batches < 8 \
                or n_batches % 2:
            raise ParameterError(f"n_batches must be an even integer >= 8; got {n_batches!r}")
        if not (isinstance(z_max, (int, float)) and z_max > 0 and math.isfinite(z_max)):
            raise ParameterError(f"z_max must be a finite number > 0; got {z_max!r}")
        self.n_bins, self.n_batches, self.z_max = int(n_bins), int(n_batches), float(z_max)

    def start(self, frame, ctx):
        nb, B = self.n_bins, self.n_batches
        self.L = float(ctx.params.L)
        self.gamma = float(ctx.params.shear_rate)
        self.n_mean = float(ctx.params.N) / self.L**3
        self.count = np.zeros((B, nb))  # particles in the slab, summed over the batch's samples
        self.sum_x2 = np.zeros((B, nb))
        self.sum_C1 = np.zeros((B, nb))
        self.sum_CC = np.zeros((B, nb, 3, 3))
        self.samples = np.zeros(B)
        self.batch_length = 1
        self.current = 0
        self.sample(frame)

    def sample(self, frame):
        self.sample_batch([frame])

    def sample_batch(self, frames):
        """Consecutive samples; those that fall into the same batch are binned in one pass."""
        if not frames:
            return
        x2, C = batch_of(frames, "x2"), batch_of(frames, "C")
        i = 0
        while i < len(frames):
            k = self.current
            n = min(len(frames) - i, max(1, int(self.batch_length - self.samples[k])))
            add_slab_sums_batch(x2[i:i + n], C[i:i + n], self.L,
                                self.count[k], self.sum_x2[k], self.sum_C1[k], self.sum_CC[k])
            self.samples[k] += n
            i += n
            if self.samples[k] >= self.batch_length:
                self.current += 1
                if self.current == self.n_batches:
                    self._merge()

    def _merge(self):
        """Pairs of batches into one, twice as long; the second half is free again."""
        h = self.n_batches // 2
        for a in (self.count, self.sum_x2, self.sum_C1, self.sum_CC, self.samples):
            a[:h] = a[0::2] + a[1::2]
            a[h:] = 0.0
        self.batch_length *= 2
        self.current = h

    @staticmethod
    def _errors(series):
        """Blocking errors of batch estimates ``(n, n_bins, ...)``: the level is the one of the
        largest variance of the mean pooled over the slabs (at least 8 blocks), the same level
        for every slab; returns the per-slab errors and the pooled one (the error of a slab of a
        homogeneous state, used by the homogeneity test)."""
        n_blocks, var_mean = blocking_levels(series, min_blocks=8)
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slabs (empty in every batch)
            pooled = np.nanmean(var_mean, axis=1)  # (levels, ...)
            level = np.nanargmax(np.where(np.isnan(pooled), -np.inf, pooled), axis=0) if pooled.size else 0
        chosen = np.take_along_axis(var_mean, np.expand_dims(np.asarray(level), (0, 1)), axis=0)[0]
        pooled_chosen = np.take_along_axis(pooled, np.expand_dims(np.asarray(level), 0), axis=0)[0]
        return np.sqrt(np.maximum(chosen, 0.0)), np.sqrt(np.maximum(pooled_chosen, 0.0))

    def finish(self, frame, ctx, results):
        nb = self.n_bins
        centres = (np.arange(nb) + 0.5) * self.L / nb
        volume = self.L**3 / nb
        count, flow = self.count.sum(axis=0), self.gamma * self.sum_x2 + self.sum_C1
        with np.errstate(invalid="ignore", divide="ignore"):
            density = count / (self.samples.sum() * volume)
            slip = self.sum_C1.sum(axis=0) / count
            u1 = flow.sum(axis=0) / count
            T = self.sum_CC.sum(axis=0) / count[:, None, None]
        k = self.current  # completed batches, all of the same length
        if k >= 8:
            # ratio estimators Q = A / count: the error of Q is that of the mean of the batch
            # residuals (A_b - Q count_b) / <count_b> (defined also for a batch with an empty slab)
            c = self.count[:k]
            with np.errstate(invalid="ignore", divide="ignore"):
                norm = c.mean(axis=0)
                series = (c / (self.samples[:k, None] * volume),
                          (flow[:k] - u1 * c) / norm,
                          (self.sum_C1[:k] - slip * c) / norm,
                          (self.sum_CC[:k] - T * c[..., None, None]) / norm[:, None, None])
            (d_err, d_pool), (u_err, _), (s_err, s_pool), (T_err, _) = (self._errors(x) for x in series)
        else:
            d_err, u_err, s_err, T_err = (np.full_like(m, np.nan) for m in (density, u1, slip, T))
            d_pool = s_pool = math.nan
        with np.errstate(invalid="ignore", divide="ignore"):
            z = np.concatenate([np.abs(density - self.n_mean) / d_pool, np.abs(slip) / s_pool])
        z = z[~np.isnan(z)]  # (a deviation over a zero error is inf: inhomogeneous)
        z_max = float(z.max()) if z.size else math.nan
        homogeneous = float(z_max <= self.z_max) if z.size else math.nan
        return {"homogeneous": homogeneous, "homogeneity_z": z_max,
                "density_profile": density, "density_profile_err": d_err,
                "u1_profile": u1, "u1_profile_err": u_err, "slip_profile": slip, "slip_profile_err": s_err,
                "T_ij_profile": T, "T_ij_profile_err": T_err, "x2_bin": centres}
