"""Observables: pure functions and accumulators with no engine knowledge (paper sections III-IV).

Accumulators follow one pattern: construct, ``update(sample)`` at equal intervals, read the
results as properties (``MultiTauMSD.msd``, ``MultiTauVACF.vacf``, ``VelocityPDF.pdf``).
"""
from .blocking import block_average, blocking_levels
from .green_kubo import GreenKuboFit, MultiTauVACF, green_kubo_diffusion, vacf_naive
from .msd import DiffusionFit, MultiTauMSD, diffusion_from_msd, local_loglog_slope, msd_naive
from .steady import detect_steady_state, mser
from .stress import (collisional_stress, energy_balance_residual, energy_balance_terms,
                     granular_temperature, kinetic_stress, pressure)
from .velocity import VelocityPDF

__all__ = [
    "block_average", "blocking_levels", "detect_steady_state", "mser",
    "kinetic_stress", "granular_temperature", "collisional_stress", "pressure",
    "energy_balance_terms", "energy_balance_residual",
    "MultiTauMSD", "msd_naive", "diffusion_from_msd", "DiffusionFit", "local_loglog_slope",
    "MultiTauVACF", "vacf_naive", "green_kubo_diffusion", "GreenKuboFit", "VelocityPDF",
]
