"""Time scales of the problem (paper sections I-II, Fig. 6; docs/theory.md, sections 4-5).

- ``tau_p = St / gamma`` (particle relaxation time)
- ignited collision time ``tau_c = a sqrt(pi) / (12 phi g0 sqrt(T))`` (Enskog, per particle)
- quenched (shear) collision time ``tau_c = pi / (16 phi gamma)`` (paper's estimate)
"""
from __future__ import annotations

import numpy as np

from .g0 import g0 as _g0


def tau_p(St, shear_rate: float = 1.0):
    """Particle relaxation time ``tau_p = St / gamma``. [1/gamma]"""
    return np.asarray(St, dtype=float) / shear_rate


def tau_c_ignited(phi, T, g0_model: str = "lun-savage"):
    """Enskog per-particle collision time ``a sqrt(pi) / (12 phi g0 sqrt(T))``. [1/gamma]"""
    phi = np.asarray(phi, dtype=float)
    return np.sqrt(np.pi) / (12.0 * phi * _g0(phi, g0_model) * np.sqrt(np.asarray(T, dtype=float)))


def tau_c_quenched(phi, shear_rate: float = 1.0):
    """Paper's shear-encounter collision time ``pi / (16 phi gamma)``. [1/gamma]"""
    return np.pi / (16.0 * np.asarray(phi, dtype=float) * shear_rate)


def tau_c_quenched_derived(phi, shear_rate: float = 1.0, with_g0: bool = True, g0_model: str = "lun-savage"):
    """First-principles shear-encounter collision time ``pi / (8 phi g0 gamma)``. [1/gamma]

    Smoluchowski count per particle: partners inside the collision sphere ``r = 2a`` approach
    with ``gamma (2a) |k_1 k_2|`` on the half of the sphere where ``k_1 k_2 < 0``, so the rate is
    ``n g0 (2a)^3 gamma int_{k1k2<0} |k1 k2| dk = (4/3) n (2a)^3 g0 gamma = (8/pi) phi g0 gamma``.
    The paper's ``pi/(16 phi gamma)`` is half this time at ``g0 = 1`` (it counts both halves of the
    sphere, receding pairs included). ``with_g0=False`` gives the dilute ``pi/(8 phi gamma)``.

    Parameters
    ----------
    phi : solid volume fraction. [-]
    shear_rate : gamma. [1/time]
    with_g0 : multiply the pair density at contact by ``g0``.
    g0_model : pair-distribution model.
    """
    phi = np.asarray(phi, dtype=float)
    g = _g0(phi, g0_model) if with_g0 else 1.0
    return np.pi / (8.0 * phi * g * shear_rate)
