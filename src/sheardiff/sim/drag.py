"""Stokes drag on a particle in the linear shear ``u = gamma x2 e1`` (paper section II, law of motion).

Equations of motion ``dv/dt = (u(x) - v)/tau_p``, ``dx/dt = v``. Between collisions they have
the exact solution (``E = exp(-t/tau_p)``, right-hand values at ``t = 0``, ``C = v - gamma x2 e1``):

    C2(t) = C2 E,  C3(t) = C3 E,  C1(t) = (C1 - gamma C2 t) E,
    x2(t) = x2 + C2 tau_p (1 - E),  x3(t) = x3 + C3 tau_p (1 - E),
    x1(t) = x1 + gamma x2 t + C1 tau_p (1 - E) + gamma C2 tau_p [t - 2 tau_p (1 - E) + t E].

The engine does not use this propagator directly: it splits a step into a half *kick* (drag
as exact relaxation of C at fixed x, :func:`half_kick`), a straight-line drift with exact
collisions, and another half kick (Strang splitting, second order in dt). The propagator is
the reference the splitting is tested against.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS


def propagate_exact(x, v, t, tau_p, gamma):
    """Exact collision-free motion under drag in shear after time ``t`` (paper section II).

    x : positions, shape (..., 3). [a]
    v : lab-frame velocities, shape (..., 3). [gamma a]
    t : elapsed time. [1/gamma]
    tau_p : relaxation time, ``inf`` = no drag (then free flight). [1/gamma]
    gamma : shear rate. [1/time]

    Returns ``(x(t), v(t))`` in the unbounded (unwrapped) plane.
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    C1 = v[..., 0] - gamma * x[..., 1]
    C2 = v[..., 1]
    C3 = v[..., 2]
    if math.isinf(tau_p):
        xt = x + v * t
        return xt, v.copy()
    E = math.exp(-t / tau_p)
    one_m_E = -math.expm1(-t / tau_p)
    xt = np.empty_like(x)
    xt[..., 1] = x[..., 1] + C2 * tau_p * one_m_E
    xt[..., 2] = x[..., 2] + C3 * tau_p * one_m_E
    xt[..., 0] = (x[..., 0] + gamma * x[..., 1] * t + C1 * tau_p * one_m_E
                  + gamma * C2 * tau_p * (t - 2.0 * tau_p * one_m_E + t * E))
    vt = np.empty_like(v)
    vt[..., 1] = C2 * E
    vt[..., 2] = C3 * E
    vt[..., 0] = (C1 - gamma * C2 * t) * E + gamma * xt[..., 1]
    return xt, vt


@njit(inline="always", **JIT_FLAGS)
def kicked(v1, v2, v3, x2, gamma, decay):
    """Velocity after a drag kick at fixed position (:func:`half_kick` of one particle, scalars in
    and out): ``C <- C * decay`` about the fluid velocity ``gamma x2 e1``. [gamma a]"""
    u1 = gamma * x2
    return u1 + (v1 - u1) * decay, v2 * decay, v3 * decay


@njit(**JIT_FLAGS)
def half_kick(x, v, gamma, decay):
    """Drag kick at fixed positions: ``C <- C * decay`` with ``decay = exp(-dt/(2 tau_p))``.

    Exact solution of ``dv/dt = (u(x) - v)/tau_p`` with x frozen. In place.

    x : positions (N, 3). [a]
    v : lab-frame velocities (N, 3), modified. [gamma a]
    gamma : shear rate. [1/time]
    decay : ``exp(-h/tau_p)`` for the kick duration h (1 when tau_p = inf). [-]
    """
    if decay == 1.0:
        return
    for i in range(x.shape[0]):
        v[i, 0], v[i, 1], v[i, 2] = kicked(v[i, 0], v[i, 1], v[i, 2], x[i, 1], gamma, decay)


def kick_decay(h, tau_p):
    """Factor ``exp(-h/tau_p)`` for a drag kick of duration ``h``; 1 for ``tau_p = inf``. [-]"""
    if math.isinf(tau_p):
        return 1.0
    return math.exp(-h / tau_p)
