"""Samplers: one observable per module, each declaring its outputs (:mod:`.base`).

:func:`default_samplers` is the set every run uses, in summary order.
"""
from __future__ import annotations

from .agitation import Agitation
from .base import COORDS, Coord, Frame, Frames, Output, Sampler, batch_of
from .collisions import Collisions
from .diffusion import Diffusion
from .kinetic_stress import KineticStress
from .profiles import Profiles
from .velocity_pdf import VelocityPDF

__all__ = ["Output", "Coord", "Frame", "Frames", "batch_of", "Sampler", "COORDS", "KineticStress", "Collisions", "Diffusion",
           "VelocityPDF", "Profiles", "Agitation", "default_samplers"]


def default_samplers(control) -> list:
    """The samplers of a standard run for a :class:`sheardiff.spec.RunControl`."""
    return [KineticStress(), Collisions(), Agitation(),
            Diffusion(block_length=control.block_length, n_groups=control.n_groups, max_tracked=control.max_tracked),
            VelocityPDF(control.velocity_bins), Profiles()]
