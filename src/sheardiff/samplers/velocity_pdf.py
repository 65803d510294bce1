"""Probability density of each peculiar-velocity component (paper section III)."""
from __future__ import annotations

import math

import numpy as np

from ..analysis.stress import kinetic_stress
from ..analysis.velocity import VelocityPDF as _Histogram
from .base import Output, Sampler, batch_of

__all__ = ["VelocityPDF"]


class VelocityPDF(Sampler):
    """Histogram over ``[-v_max, v_max]``, ``v_max = 8 sqrt(max_i T_ii)`` at the window's start."""

    outputs = (
        Output("velocity_pdf", ("component", "velocity_bin"), "1/(gamma a)",
               "probability density of the peculiar velocity component"),
    )

    def __init__(self, n_bins: int = 101):
        self.n_bins = int(n_bins)

    def start(self, frame, ctx):
        T0_ij = kinetic_stress(frame.C)
        v_max = 8.0 * math.sqrt(max(float(np.max(np.diag(T0_ij))), 0.0))
        if not v_max > 0:
            v_max = 8.0 * max(math.sqrt(ctx.params.T0), ctx.params.shear_rate, 1e-6)
        self.hist = _Histogram(v_max, self.n_bins)
        self.sample(frame)

    def sample(self, frame):
        self.hist.update(frame.C)

    def sample_batch(self, frames):
        if frames:
            self.hist.update(batch_of(frames, "C").reshape(-1, 3))

    def finish(self, frame, ctx, results):
        return {"velocity_pdf": self.hist.pdf, "velocity_bin": self.hist.centers, "component": [1, 2, 3]}
