"""Lees-Edwards triperiodic box ``[0, L)^3`` (paper section II, the boundary treatment at x2 = 0, L).

The fluid is the linear shear ``u(x) = gamma x2 e1``. The image of the box displaced by
``+L`` along x2 is displaced by the Lees-Edwards offset ``delta(t) = gamma L t mod L`` along x1
and moves with the extra velocity ``gamma L`` along x1.

- Crossing ``x2 >= L``: ``x2 -= L, x1 -= delta, v1 -= gamma L``; crossing ``x2 < 0``: the reverse.
  The peculiar velocity ``C = v - gamma x2 e1`` is invariant under a crossing.
- Minimum image of a separation ``r = x_A - x_B``: ``k2 = round(r2/L)``, ``r2 -= k2 L``,
  ``r1 -= k2 delta``, ``r1 -= round(r1/L) L``, ``r3 -= round(r3/L) L``; the relative velocity of
  the same image pair is ``g1 -= k2 gamma L``.

Positions and velocities need not be wrapped for :func:`min_image` to be right: an unwrapped
continuation of a trajectory (x and v shifted together) gives the same separation.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS


@njit(**JIT_FLAGS)
def le_offset(strain, L):
    """Lees-Edwards offset ``delta = gamma L t mod L`` from the strain ``gamma t``. [a]

    strain : accumulated strain ``gamma t``. [-]
    L : box side. [a]
    """
    return L * (strain - math.floor(strain))


@njit(inline="always", **JIT_FLAGS)
def min_image(r1, r2, r3, delta, L):
    """Sheared minimum image of a separation; returns ``(r1, r2, r3, k2)``. [a]

    ``k2`` is the image index along x2, needed for the velocity shift ``g1 -= k2 gamma L``.

    r1, r2, r3 : raw separation ``x_A - x_B``. [a]
    delta : Lees-Edwards offset at the time the positions refer to. [a]
    L : box side. [a]
    """
    k2 = 0.0
    h = 0.5 * L
    if r2 > h or r2 < -h:
        k2 = math.floor(r2 / L + 0.5)
        r2 -= k2 * L
        r1 -= k2 * delta
    if r1 > h or r1 < -h:
        r1 -= math.floor(r1 / L + 0.5) * L
    if r3 > h or r3 < -h:
        r3 -= math.floor(r3 / L + 0.5) * L
    return r1, r2, r3, k2


@njit(inline="always", **JIT_FLAGS)
def wrap_point(x1, x2, x3, v1, delta, L, gamma):
    """Wrap one point into ``[0, L)^3`` (Lees-Edwards in x2, periodic in x1, x3); returns the new
    ``(x1, x2, x3, v1)`` (a crossing of x2 shifts x1 by the offset and v1 by ``gamma L``). [a, gamma a]

    Scalars in and out: a helper of the engine's per-particle loops that took the arrays would pay
    reference counts on them at every call (measured: ~30 ns per particle, ten times the wrap).

    x1, x2, x3 : position. [a]
    v1 : lab-frame velocity along x1. [gamma a]
    delta : Lees-Edwards offset at the current time. [a]
    L : box side. [a]
    gamma : shear rate. [1/time]
    """
    while x2 >= L:
        x2 -= L
        x1 -= delta
        v1 -= gamma * L
    while x2 < 0.0:
        if x2 + L >= L:  # within an ulp below 0: put it on the face x2 = 0 of its own image
            x2 = 0.0
            break
        x2 += L
        x1 += delta
        v1 += gamma * L
    if x1 < 0.0 or x1 >= L:  # (the division is the cost of a wrap: skip it inside)
        x1 -= math.floor(x1 / L) * L
        if x1 >= L:  # roundoff of a value just below 0
            x1 -= L
    if x3 < 0.0 or x3 >= L:
        x3 -= math.floor(x3 / L) * L
        if x3 >= L:
            x3 -= L
    return x1, x2, x3, v1


@njit(**JIT_FLAGS)
def wrap_particle(x, v, i, delta, L, gamma):
    """Wrap particle ``i`` into ``[0, L)^3`` in place (:func:`wrap_point`).

    x, v : positions [a] and lab-frame velocities [gamma a], shape (N, 3), modified in place.
    delta : Lees-Edwards offset at the current time. [a]
    L : box side. [a]
    gamma : shear rate. [1/time]
    """
    x[i, 0], x[i, 1], x[i, 2], v[i, 0] = wrap_point(x[i, 0], x[i, 1], x[i, 2], v[i, 0], delta, L, gamma)


@njit(**JIT_FLAGS)
def wrap_all(x, v, delta, L, gamma):
    """Wrap every particle into ``[0, L)^3`` in place (see :func:`wrap_point`)."""
    for i in range(x.shape[0]):
        x[i, 0], x[i, 1], x[i, 2], v[i, 0] = wrap_point(x[i, 0], x[i, 1], x[i, 2], v[i, 0], delta, L, gamma)


def min_image_array(r, delta, L):
    """Vectorised numpy version of :func:`min_image` for an (M, 3) array; returns (r, k2). [a]"""
    r = np.array(r, dtype=np.float64, copy=True)
    k2 = np.floor(r[:, 1] / L + 0.5)
    r[:, 1] -= k2 * L
    r[:, 0] -= k2 * delta
    r[:, 0] -= np.floor(r[:, 0] / L + 0.5) * L
    r[:, 2] -= np.floor(r[:, 2] / L + 0.5) * L
    return r, k2
