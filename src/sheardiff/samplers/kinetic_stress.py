"""Kinetic stress ``T_ij = <C_i C_j>`` (paper section III) over the averaging window.

Errors by blocking (:mod:`..analysis.blocking`): of every component of ``T_ij(t)``, and of the
granular temperature's own series ``T(t) = tr T_ij(t) / 3``, whose components fluctuate together
(``T_err``; the root of the summed squared component errors over 3 would assume them independent
and come out about ``sqrt 3`` too small). ``T_err_plateau`` says whether the blocking of ``T(t)``
reached its plateau: where it did not, the window holds too few correlation times of ``T`` and
``T_err`` is a lower bound (docs/theory.md, section 6b).
"""
from __future__ import annotations

import numpy as np

from ..analysis.blocking import block_average
from ..analysis.stress import kinetic_stress
from .base import Output, Sampler, batch_of

__all__ = ["KineticStress"]


class KineticStress(Sampler):
    """Time series of ``T_ij`` and its mean with a blocking error (Flyvbjerg-Petersen)."""

    outputs = (
        Output("T", (), "(gamma a)^2", "granular temperature tr(T_ij)/3", summary="T"),
        Output("T_ij_mean", ("i", "j"), "(gamma a)^2", "kinetic stress <C_i C_j>, window mean", summary="T_ij"),
        Output("T_ij_err", ("i", "j"), "(gamma a)^2", "standard error of T_ij (blocking)", summary="T_ij_err"),
        Output("T_err", (), "(gamma a)^2", "standard error of T (blocking of the series tr T_ij(t)/3)", summary="T_err"),
        Output("T_err_plateau", (), "1", "1 if the blocking of T(t) reached its plateau, else 0 (T_err is then a "
               "lower bound: the window holds too few correlation times of T)", summary="T_err_plateau"),
        Output("T_ij", ("time", "i", "j"), "(gamma a)^2", "kinetic stress <C_i C_j> at each sample"),
    )

    def __init__(self):
        self.times: list[float] = []
        self.series: list[np.ndarray] = []

    def sample(self, frame):
        self.times.append(frame.time)
        self.series.append(kinetic_stress(frame.C))

    def sample_batch(self, frames):
        if not frames:
            return
        self.times.extend(f.time for f in frames)
        self.series.extend(kinetic_stress(batch_of(frames, "C")))

    def finish(self, frame, ctx, results):
        series = np.asarray(self.series).reshape(-1, 3, 3)
        if series.shape[0] >= 4:
            mean, err = block_average(series)
            _, T_err, analysis = block_average(np.trace(series, axis1=1, axis2=2) / 3.0, return_analysis=True)
            plateau = int(analysis.level >= 0)
        else:
            mean, err = series.mean(axis=0), np.full((3, 3), np.nan)
            T_err, plateau = float("nan"), 0
        return {"T": float(np.trace(mean) / 3.0), "T_ij_mean": mean, "T_ij_err": err, "T_err": float(T_err),
                "T_err_plateau": plateau, "T_ij": series, "time": np.asarray(self.times, dtype=float)}
