"""Kinetic and collisional stress, pressure and the shear energy balance (paper section III;
docs/theory.md, section 3).

- kinetic stress ``T_ij = <C_i C_j>`` (paper section III), ``T = T_ii / 3``;
- collisional stress (virial) ``P^c_ij = (1/(V t)) sum_coll r_AB,i dp_A,j`` (m = 1), with
  ``r_AB = x_A - x_B`` at contact and ``dp_A`` the momentum change of A; positive for
  repulsive contacts;
- pressure ``p = (n T_ii + P^c_ii) / 3``;
- energy balance of the fluctuation energy ``(3/2) n T`` per volume (trace of the second-moment
  balance of Eq. (2)): shear production ``-gamma (n T_12 + P^c_12)`` equals drag dissipation
  ``3 n T / tau_p`` plus the collisional loss rate per volume (zero for ``e = 1``) in steady
  state.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS

__all__ = ["kinetic_stress", "peculiar_velocity_into", "granular_temperature", "collisional_stress", "pressure",
           "energy_balance_terms", "energy_balance_residual"]


def kinetic_stress(C) -> np.ndarray:
    """``T_ij = <C_i C_j>`` over particles (axis -2): ``(..., N, 3) -> (..., 3, 3)``. [(gamma a)^2]

    C : peculiar velocities ``C = v - gamma x2 e1``. [gamma a]

    Summed in particle order in one compiled pass (:func:`_second_moments`; 1.2 against 11 ns
    per particle for ``numpy.matmul`` of the transposed rows, whose 3 x 3 BLAS products are the
    slow case of a GEMM).
    """
    C = np.asarray(C, dtype=float)
    if C.ndim < 2 or C.shape[-1] != 3:
        raise ValueError(f"C must be (..., N, 3); got {C.shape}")
    if C.shape[-2] == 0:
        return np.full(C.shape[:-2] + (3, 3), np.nan)
    rows = np.ascontiguousarray(C.reshape(-1, C.shape[-2], 3))
    out = np.empty((rows.shape[0], 3, 3))
    _second_moments(rows, out)
    return out.reshape(C.shape[:-2] + (3, 3))


@njit(**JIT_FLAGS)
def _second_moments(C, out):
    """``out[k] = sum_p C[k, p] C[k, p]^T / N`` for (n, N, 3) ``C``, six sums in particle order. [(gamma a)^2]"""
    N = C.shape[1]
    for k in range(C.shape[0]):
        s00 = s01 = s02 = s11 = s12 = s22 = 0.0
        for p in range(N):
            c0 = C[k, p, 0]
            c1 = C[k, p, 1]
            c2 = C[k, p, 2]
            s00 += c0 * c0
            s01 += c0 * c1
            s02 += c0 * c2
            s11 += c1 * c1
            s12 += c1 * c2
            s22 += c2 * c2
        out[k, 0, 0] = s00 / N
        out[k, 0, 1] = out[k, 1, 0] = s01 / N
        out[k, 0, 2] = out[k, 2, 0] = s02 / N
        out[k, 1, 1] = s11 / N
        out[k, 1, 2] = out[k, 2, 1] = s12 / N
        out[k, 2, 2] = s22 / N


@njit(**JIT_FLAGS)
def peculiar_velocity_into(v, x, shear_rate, C, x2):
    """``C = v - gamma x2 e1`` and ``x2`` of one state into ``C`` (N, 3) and ``x2`` (N,), in one
    compiled pass (the same values as the numpy expression).

    v : velocities, (N, 3). [gamma a]; x : positions, (N, 3). [a]; shear_rate : gamma. [1/time]
    """
    for p in range(v.shape[0]):
        y = x[p, 1]
        x2[p] = y
        C[p, 0] = v[p, 0] - shear_rate * y
        C[p, 1] = v[p, 1]
        C[p, 2] = v[p, 2]


def granular_temperature(T_ij) -> np.ndarray:
    """``T = T_ii / 3``. [(gamma a)^2]

    T_ij : kinetic stress ``(..., 3, 3)``. [(gamma a)^2]
    """
    return np.trace(np.asarray(T_ij, dtype=float), axis1=-2, axis2=-1) / 3.0


def collisional_stress(virial, volume: float, duration: float) -> np.ndarray:
    """``P^c_ij = virial_ij / (V t)`` (m = 1). [m (gamma a)^2 / a^3]

    virial : ``sum_coll r_AB,i dp_A,j`` accumulated over the window. [m a^2 gamma]
    volume : box volume ``V = L^3``. [a^3]
    duration : length ``t`` of the window. [1/gamma]
    """
    if not (volume > 0):
        raise ValueError(f"volume must be > 0; got {volume}")
    if not (duration > 0):
        raise ValueError(f"duration must be > 0; got {duration}")
    return np.asarray(virial, dtype=float) / (volume * duration)


def pressure(T_ij, P_c, n: float) -> float:
    """``p = (n T_ii + P^c_ii) / 3``. [m (gamma a)^2 / a^3]

    T_ij : kinetic stress. [(gamma a)^2]
    P_c : collisional stress. [m (gamma a)^2 / a^3]
    n : number density ``N / V``. [1/a^3]
    """
    total = n * np.asarray(T_ij, dtype=float) + np.asarray(P_c, dtype=float)
    return float(np.trace(total) / 3.0)


def energy_balance_terms(T_ij, P_c, n: float, tau_p: float, shear_rate: float, loss_rate: float = 0.0):
    """Production and dissipation of fluctuation energy per unit volume. [m (gamma a)^2 gamma / a^3]

    T_ij : kinetic stress. [(gamma a)^2]
    P_c : collisional stress. [m (gamma a)^2 / a^3]
    n : number density. [1/a^3]
    tau_p : particle relaxation time; ``inf`` = no drag. [1/gamma]
    shear_rate : gamma (``dU_1/dx_2``). [1/time]
    loss_rate : kinetic energy lost in collisions per unit time and volume. [m (gamma a)^2 gamma / a^3]

    Returns
    -------
    production ``-gamma (n T_12 + P^c_12)``, drag ``3 n T / tau_p`` (0 for ``tau_p = inf``),
    loss (``loss_rate``).
    """
    T_ij = np.asarray(T_ij, dtype=float)
    P_c = np.asarray(P_c, dtype=float)
    production = -shear_rate * (n * T_ij[0, 1] + P_c[0, 1]) if shear_rate != 0 else 0.0
    drag = 0.0 if math.isinf(tau_p) else n * float(np.trace(T_ij)) / tau_p
    return float(production), float(drag), float(loss_rate)


def energy_balance_residual(T_ij, P_c, n: float, tau_p: float, shear_rate: float, loss_rate: float = 0.0) -> float:
    """Relative residual of the steady energy balance (trace of the second-moment balance from
    Eq. (2); docs/theory.md, section 3). [-]

    ``(production - drag - loss) / max(|production|, drag + loss)`` with the terms of
    :func:`energy_balance_terms`; 0 when every term vanishes (no shear, no drag, elastic).
    Positive: the suspension gains energy (not yet steady, or heating); negative: it loses.
    Parameters as in :func:`energy_balance_terms`.
    """
    if not (tau_p > 0):
        raise ValueError(f"tau_p must be in (0, inf]; got {tau_p}")
    production, drag, loss = energy_balance_terms(T_ij, P_c, n, tau_p, shear_rate, loss_rate)
    scale = max(abs(production), drag + abs(loss))
    if scale == 0.0:
        return 0.0
    return float((production - drag - loss) / scale)
