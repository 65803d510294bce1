"""sheardiff: shear-induced self-diffusion of inertial particles.

Axes: 1 = flow, 2 = gradient, 3 = vorticity. Units: a = 1, m = 1, time 1/gamma.
"""
from __future__ import annotations

from .params import ParameterError, SimParams

__version__ = "0.6.9"


def simulate(**kwargs):
    """Run one simulation; see :func:`sheardiff.api.simulate`."""
    from .api import simulate as _simulate

    return _simulate(**kwargs)


__all__ = ["simulate", "SimParams", "ParameterError", "__version__"]
