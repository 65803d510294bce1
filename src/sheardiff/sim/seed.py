"""Initial configurations (paper section II: particles seeded at random positions): non-overlapping
positions up to phi = 0.45, velocities.

- ``phi <= RSA_PHI_MAX``: random sequential addition (uniform trial positions, rejected when
  closer than ``2a (1 + 1e-9)`` to a placed sphere; cell grid of side >= 2a).
- above: a random subset of the densest orthorhombic SC/BCC/FCC lattice with spacing >= 2a
  that fits the box; the engine melts it (``sheardiff.sim.engine.melt``: exact hard-sphere
  event dynamics, no drag, no shear, Maxwellian T = 1 drawn by :func:`maxwellian` from the same
  generator) for ``MELT_COLLISIONS`` collisions per particle. This module imports no other part
  of the package but the numba flags.

All randomness comes from the numpy ``Generator`` passed in (PCG64 seeded from the run seed).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS

#: Highest volume fraction seeded by random sequential addition. [-]
RSA_PHI_MAX = 0.25
#: Collisions per particle used to melt the lattice. [-]
MELT_COLLISIONS = 30.0
#: Minimum centre distance at placement, slightly above contact. [a]
PLACE_DIST = 2.0 * (1.0 + 1e-9)


@njit(**JIT_FLAGS)
def _rsa_fill(trial, L, N, x, n_placed, head, nxt, nc):
    """Accept trials sequentially; returns the new number placed (state kept in x/head/nxt)."""
    w = L / nc
    d2 = PLACE_DIST * PLACE_DIST
    for t in range(trial.shape[0]):
        if n_placed >= N:
            break
        p0 = trial[t, 0]
        p1 = trial[t, 1]
        p2 = trial[t, 2]
        cx = int(p0 / w) % nc
        cy = int(p1 / w) % nc
        cz = int(p2 / w) % nc
        ok = True
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                for dz in range(-1, 2):
                    c = (((cx + dx) % nc) * nc + (cy + dy) % nc) * nc + (cz + dz) % nc
                    j = head[c]
                    while j >= 0:
                        r0 = p0 - x[j, 0]
                        r1 = p1 - x[j, 1]
                        r2 = p2 - x[j, 2]
                        r0 -= math.floor(r0 / L + 0.5) * L
                        r1 -= math.floor(r1 / L + 0.5) * L
                        r2 -= math.floor(r2 / L + 0.5) * L
                        if r0 * r0 + r1 * r1 + r2 * r2 < d2:
                            ok = False
                            break
                        j = nxt[j]
                    if not ok:
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            x[n_placed, 0] = p0
            x[n_placed, 1] = p1
            x[n_placed, 2] = p2
            c = (cx * nc + cy) * nc + cz
            nxt[n_placed] = head[c]
            head[c] = n_placed
            n_placed += 1
    return n_placed


def random_sequential_addition(N, L, rng, max_trials=None):
    """``N`` non-overlapping spheres of radius a placed uniformly at random in ``[0, L)^3``. [a]

    N : number of spheres. [-]
    L : box side (periodic; no shear at placement). [a]
    rng : numpy Generator.
    """
    nc = max(3, int(L // PLACE_DIST))
    x = np.zeros((N, 3))
    head = -np.ones(nc**3, dtype=np.int64)
    nxt = np.empty(N, dtype=np.int64)
    n = 0
    tried = 0
    max_trials = max_trials or 2000 * N + 10000
    while n < N:
        if tried > max_trials:
            raise RuntimeError(f"random sequential addition jammed at {n} of {N} spheres")
        batch = max(64, 2 * (N - n))
        trial = rng.random((batch, 3)) * L
        n = _rsa_fill(trial, float(L), N, x, n, head, nxt, nc)
        tried += batch
    return x


_BASIS = {
    "sc": np.array([[0.0, 0.0, 0.0]]),
    "bcc": np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]),
    "fcc": np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]]),
}


def _nearest(kind, a1, a2, a3):
    """Nearest-neighbour distance of an orthorhombic SC/BCC/FCC lattice with cell (a1, a2, a3). [a]"""
    d = min(a1, a2, a3)
    if kind == "bcc":
        d = min(d, 0.5 * math.sqrt(a1 * a1 + a2 * a2 + a3 * a3))
    elif kind == "fcc":
        d = min(d, 0.5 * math.hypot(a1, a2), 0.5 * math.hypot(a1, a3), 0.5 * math.hypot(a2, a3))
    return d


def lattice_sites(L):
    """Densest orthorhombic simple-cubic, BCC or FCC lattice commensurate with the periodic box
    whose nearest-neighbour spacing is at least ``2a``; returns (sites (M, 3), spacing). [a]

    Cells per axis ``m1, m2, m3`` are searched independently (cell sides ``L/m_i``).
    """
    mmax = int(L / 1.4) + 1
    best = (0, None)
    for kind, basis in _BASIS.items():
        for m1 in range(1, mmax + 1):
            for m2 in range(1, mmax + 1):
                for m3 in range(1, mmax + 1):
                    n = len(basis) * m1 * m2 * m3
                    if n > best[0] and _nearest(kind, L / m1, L / m2, L / m3) >= PLACE_DIST:
                        best = (n, (kind, m1, m2, m3))
    kind, m1, m2, m3 = best[1]
    cell = np.array([L / m1, L / m2, L / m3])
    g = np.stack(np.meshgrid(np.arange(m1), np.arange(m2), np.arange(m3), indexing="ij"), -1).reshape(-1, 3)
    sites = ((g[:, None, :] + _BASIS[kind][None, :, :] + 0.25).reshape(-1, 3)) * cell
    return sites, _nearest(kind, *cell)


def maxwellian(N, T, rng):
    """Maxwellian peculiar velocities at temperature T with zero total momentum, (N, 3). [sqrt(T)]"""
    C = rng.standard_normal((N, 3)) * math.sqrt(T)
    C -= C.mean(axis=0)
    return C


def needs_melting(phi):
    """Whether :func:`initial_positions` returns a lattice subset that the caller must melt. [-]"""
    return phi > RSA_PHI_MAX


def initial_positions(N, L, phi, rng):
    """Non-overlapping wrapped positions of ``N`` spheres in ``[0, L)^3`` (module docstring). [a]

    Above ``RSA_PHI_MAX`` (:func:`needs_melting`) these are lattice sites, still to be melted
    by the engine (``sheardiff.sim.engine.melt``).
    """
    if phi <= RSA_PHI_MAX:
        return random_sequential_addition(N, L, rng)
    sites, spacing = lattice_sites(L)
    if len(sites) < N:
        raise RuntimeError(f"no lattice with spacing >= 2a holds {N} spheres in L = {L}")
    pick = rng.choice(len(sites), size=N, replace=False)
    return sites[np.sort(pick)]


def initial_velocities(x, shear_rate, T0, rng):
    """Lab-frame velocities: fluid velocity ``gamma x2 e1`` plus a zero-momentum Maxwellian at T0. [gamma a]"""
    N = x.shape[0]
    v = np.zeros((N, 3))
    if T0 > 0:
        v += maxwellian(N, T0, rng)
    v[:, 0] += shear_rate * x[:, 1]
    return v
