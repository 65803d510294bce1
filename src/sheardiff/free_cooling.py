"""A freely cooling granular gas (no shear, no drag, e < 1): the temperature record of the engine
and the Haff-law fit, for comparisons with :mod:`sheardiff.theory.cooling` (docs/theory.md,
"Homogeneous cooling"). ``Simulation`` refuses this case (no steady state); the tests and
``benchmarks/homogeneous_cooling.py`` use this module instead.
"""
from __future__ import annotations

import math

import numpy as np

from sheardiff.params import SimParams
from sheardiff.sim import engine
from sheardiff.theory import cooling

__all__ = ["cooling_record", "haff_rate"]


def cooling_record(phi: float, e: float, N: int = 2000, T_ratio: float = 10.0, seed: int = 0,
                   tc_time: float = 0.0):
    """``(params, t, T, n)`` of a gas cooling from ``T0 = 1`` until ``T0/T >= T_ratio``.

    phi : volume fraction. [-] e : restitution, ``< 1``. [-] N : particles (the box side follows). [-]
    T_ratio : stop once ``T0/T`` reaches it (keep it well before clustering, about 10). [-]
    seed : RNG seed. [-] tc_time : TC-model contact duration (0 = off). [time]

    ``t`` : sample times [1/T0^(1/2) a]; ``T`` : granular temperature about the mean velocity
    [T0]; ``n`` : collisions per particle. Samples come about every half collision time.
    """
    L = (N * 4.0 * math.pi / 3.0 / phi) ** (1.0 / 3.0)
    p = SimParams(phi=phi, tau_p=math.inf, shear_rate=0.0, T0=1.0, e=e, L=L, seed=seed, tc_time=tc_time)
    s = engine.init(p)
    tau_c0 = 1.0 / cooling.enskog_collision_frequency(p.phi_realised, 1.0)
    t, T, n = [], [], []
    while True:
        C = s.v - s.v.mean(axis=0)
        t.append(s.time)
        T.append(float((C**2).sum()) / (3 * len(C)))
        n.append(2.0 * s.n_collisions / p.N)
        if T[-1] < T[0] / T_ratio:
            break
        steps = max(1, int(0.5 * tau_c0 * math.sqrt(T[0] / T[-1]) / s.dt))  # about half a collision time
        s = engine.advance(s, p, steps, copy=False)
    if not s.max_overlap < 1e-9:
        raise RuntimeError(f"overlap {s.max_overlap:.3g} a in the cooling run")
    return p, np.array(t), np.array(T), np.array(n)


def haff_rate(t, T) -> float:
    """Cooling rate ``zeta0`` fitted to Haff's law ``sqrt(T0/T) - 1 = zeta0 t / 2`` (slope through
    the origin). [1/time]"""
    t = np.asarray(t, float)
    y = np.sqrt(T[0] / np.asarray(T, float)) - 1.0
    return 2.0 * float(np.sum(y * t) / np.sum(t * t))
