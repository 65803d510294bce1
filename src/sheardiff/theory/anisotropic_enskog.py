"""Second kinetic theory: Enskog collisions of an anisotropic Maxwellian, exact in ``sigma gamma/sqrt(T)``
(docs/theory.md, section "Second theory").

One set of equations for both states. The single-particle distribution is the anisotropic
Maxwellian with the kinetic stress as its covariance, ``f(C) = n N(0, T_ij)`` (Jenkins & Richman
1988; Saha & Alam 2017 use this form for the dilute sheared suspension), the pair function at
contact is Enskog's ``g0 f(c_A) f(c_B)``, and the partner at ``x - sigma k`` moves with the mean
velocity ``U(x) - sigma L.k``. In homogeneous simple shear ``U`` is linear, so the actual
relative velocity ``g = G + sigma L.k`` (``G ~ N(0, 2 T_ij)``) is kept *exactly*: the collision
integrals are not expanded in the shear rate. This is the all-orders version of the shear terms
``gamma sigma/sqrt(T)`` that Hayakawa, Takada & Garzo (PRE 96, 042903, 2017) keep to first and
Takada et al. (PRE 102, 022907, 2020) to higher order in their Grad-Enskog theory.

Limits (tests/theory/test_anisotropic_enskog.py):

- ``T_ij -> 0``: ``f -> delta(C)``, the source becomes the quenched source Eq. (Q) (Tsao & Koch
  with ``g0``) and the collision frequency the shear-encounter rate Eq. (R);
- to first order in the anisotropy ``b`` and in ``sigma L``: the paper's ignited closure,
  Eqs. (F), (S'), (P).

The fluid exerts only the Stokes drag ``-(C)/tau_p`` on the velocity relative to the mean shear
flow (no Langevin noise: the background temperature of the cited theories is zero here).

Per-particle integrals (``a = 1``, ``sigma = 2``, ``eps = (1+e)/2``) with the sphere average
``E_k`` and, for each ``k``, the approach speed ``w = -(G.k + u0)``, ``u0 = sigma k.L.k``,
normal with mean ``-u0`` and variance ``v = 2 k.T.k``, ``M_p = E[w^p; w > 0]`` in closed form,
``q = T.k/(k.T.k)`` (so ``E[G | G.k] = q G.k``):

    omega   = 12 phi g0 E_k[M_1]
    S_ij    = 6 phi g0 E_k[ -eps (k_i q_j + k_j q_i)(M_3 + u0 M_2) + 2 eps^2 k_i k_j M_3 ]
    P^c_ij/n = 6 phi g0 sigma eps E_k[ k_i k_j M_2 ]

``S`` is the exact peculiar-frame source (each particle's ``C`` from ``U`` at its own centre).
The steady balance ``0 = -(T_ik L_jk + T_jk L_ik) - (2/tau_p) T_ij + S_ij(T)`` is solved for all
its roots by a scan in ``T22`` (the 11, 33, 12 balances solved at fixed ``T22``, the 22 balance
scanned for sign changes and refined by Brent's method).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS

from .diffusion import D_iso, diffusion_pure_shear, pure_shear_gradient
from .g0 import g0 as _g0
from .ignited import Branch, _check_inputs, _inv

#: Name of this theory in ``predict(..., theory=...)`` and ``sheardiff theory --theory``.
THEORY_NAME = "anisotropic-enskog"

SIGMA = 2.0                       # particle diameter in units of the radius
_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
_INV_SQRT_2 = 1.0 / math.sqrt(2.0)


@dataclass(frozen=True)
class CollisionIntegrals:
    """Per-particle collision integrals of the anisotropic-Maxwellian Enskog closure.

    frequency : collisions per particle per unit time ``omega = 1/tau_c``. [gamma]
    source : peculiar-frame collisional rate of change of ``<C_i C_j>``, (3, 3). [gamma^3 a^2]
    stress : collisional stress per particle ``P^c_ij / n``, (3, 3). [(gamma a)^2]
    """

    frequency: float
    source: np.ndarray
    stress: np.ndarray


@dataclass(frozen=True)
class Closure:
    """Options of the balance the second theory solves.

    T_bath : Langevin noise temperature of the fluid; 0 is our model (the cited Grad-Enskog
        theories have one). [(gamma a)^2]
    shear : ``"exact"`` (all orders in ``sigma gamma/sqrt(T)``, the theory) or ``"linear"`` (the
        collisional source and stress linearised in the gradient as in the paper's closure, the
        stress work on the mean flow kept: an ablation that isolates what the exact shear terms do).
    """

    T_bath: float = 0.0
    shear: str = "exact"

    def __post_init__(self):
        from sheardiff.params import ParameterError
        if self.shear not in ("exact", "linear"):
            raise ParameterError(f"shear must be 'exact' or 'linear'; got {self.shear!r}")
        if not (self.T_bath >= 0 and np.isfinite(self.T_bath)):
            raise ParameterError(f"T_bath must be >= 0 and finite; got {self.T_bath}")


EXACT = Closure()


@lru_cache(maxsize=8)
def sphere_quadrature(n_polar: int = 24, n_azimuth: int = 24):
    """Unit vectors ``k`` and weights (sum 1) of a product rule on the sphere. [-]

    Polar axis along 3 (vorticity), Gauss-Legendre in ``cos(theta) in [0, 1]`` with ``n_polar`` nodes
    (the integrands are even under ``k -> -k``, so one hemisphere with doubled weight suffices) and
    Gauss-Legendre on each azimuthal quarter (``n_azimuth`` nodes each), so that the planes
    ``k_1 = 0`` and ``k_2 = 0``, where the quenched integrand has kinks, are panel edges.

    Parameters
    ----------
    n_polar : nodes in ``cos(theta)``. [-]
    n_azimuth : nodes per azimuthal quarter. [-]
    """
    xm, wm = np.polynomial.legendre.leggauss(n_polar)
    xm = 0.5 * (xm + 1.0)         # upper hemisphere only: every integrand is even under k -> -k
    xa, wa = np.polynomial.legendre.leggauss(n_azimuth)
    psi = np.concatenate([(np.pi / 4) * (xa + 1) + q * np.pi / 2 for q in range(4)])
    wpsi = np.concatenate([(np.pi / 4) * wa] * 4)
    ct, p = np.meshgrid(xm, psi, indexing="ij")
    st = np.sqrt(1.0 - ct * ct)
    k = np.stack([st * np.cos(p), st * np.sin(p), ct], axis=-1).reshape(-1, 3)
    w = (wm[:, None] * wpsi[None, :]).reshape(-1) / (4.0 * np.pi)
    k.setflags(write=False)
    w.setflags(write=False)
    return k, w


def truncated_normal_moments(mean, var):
    """``M_p = E[w^p; w > 0]`` for ``w ~ N(mean, var)``, ``p = 0..3`` (stacked on axis 0). [speed^p]

    ``var = 0`` gives ``Theta(mean) mean^p`` (the quenched limit).

    Parameters
    ----------
    mean : mean of ``w``. [speed]
    var : variance of ``w`` (``>= 0``). [speed^2]
    """
    mu, v = np.broadcast_arrays(np.asarray(mean, float), np.asarray(var, float))
    out = np.empty((4, mu.size))
    _moments_into(np.ascontiguousarray(mu).ravel(), np.ascontiguousarray(v).ravel(), out)
    return out.reshape((4,) + mu.shape)


@njit(**JIT_FLAGS)
def _moments_into(mu, var, out):
    """:func:`_moments` of every ``(mu[n], var[n])`` into ``out[:, n]`` (compiled loop)."""
    for n in range(mu.shape[0]):
        out[0, n], out[1, n], out[2, n], out[3, n] = _moments(mu[n], var[n])


@njit(**JIT_FLAGS)
def _moments(mu, var):
    """``(M_0, M_1, M_2, M_3)`` of :func:`truncated_normal_moments` for one ``(mean, var)``,
    ``Phi`` from ``erfc``; the one place of the formula (the quadrature kernel calls it). [speed^p]"""
    v = max(var, 0.0)
    sd = math.sqrt(v)
    if sd > 0:
        t = mu / sd
        Phi = 0.5 * math.erfc(-t * _INV_SQRT_2)
        sphi = sd * _INV_SQRT_2PI * math.exp(-0.5 * t * t)
    else:
        Phi = 1.0 if mu > 0 else 0.0
        sphi = 0.0
    M1 = mu * Phi + sphi
    M2 = (mu * mu + v) * Phi + mu * sphi
    M3 = (mu ** 3 + 3.0 * mu * v) * Phi + (mu * mu + 2.0 * v) * sphi
    return Phi, M1, M2, M3


def collision_integrals(T_ij, phi, e=1.0, grad_u=None, g0_model: str = "lun-savage",
                        n_polar: int = 24, n_azimuth: int = 24) -> CollisionIntegrals:
    """Frequency, peculiar source and collisional stress for ``f = n N(0, T_ij)`` (module docstring).

    Parameters
    ----------
    T_ij : kinetic stress (3, 3), symmetric, positive semi-definite (0 = quenched); the root solvers
        may probe indefinite trial stresses, whose negative normal variances ``k.T.k`` count as 0. [(gamma a)^2]
    phi : solid volume fraction. [-]
    e : normal restitution coefficient. [-]
    grad_u : mean velocity gradient ``L_ij = dU_i/dx_j`` (3, 3); ``None`` = no flow. [gamma]
    g0_model : pair-distribution model.
    n_polar, n_azimuth : sphere quadrature sizes (:func:`sphere_quadrature`). [-]
    """
    T_ij = np.asarray(T_ij, float)
    L = np.zeros((3, 3)) if grad_u is None else np.asarray(grad_u, float)
    if T_ij.shape != (3, 3) or L.shape != (3, 3):
        from sheardiff.params import ParameterError
        raise ParameterError(f"T_ij and grad_u must be 3 x 3; got {T_ij.shape} and {L.shape}")
    if not np.all(np.abs(T_ij - T_ij.T) <= 1e-8 + 1e-5 * np.abs(T_ij.T)):  # np.allclose's test, without its overhead
        from sheardiff.params import ParameterError
        raise ParameterError("T_ij must be symmetric")
    k, wk = sphere_quadrature(n_polar, n_azimuth)
    eps = (1.0 + e) / 2.0
    pg = float(phi) * float(_g0(phi, g0_model))
    m1, kq, kk3, kk2 = _direction_sums(k, wk, np.ascontiguousarray(T_ij), np.ascontiguousarray(L))
    S = 6.0 * pg * (-eps * (kq + kq.T) + 2.0 * eps * eps * kk3)
    P = 6.0 * pg * SIGMA * eps * kk2
    omega = 12.0 * pg * m1
    return CollisionIntegrals(frequency=omega, source=S, stress=P)


@njit(**JIT_FLAGS)
def _direction_sums(k, wk, T_ij, L):
    """The quadrature sums of :func:`collision_integrals` in one pass over the directions ``k``
    (weights ``wk``): ``sum w M_1``, ``sum w (M_3 + u0 M_2) k_i q_j``, ``sum w M_3 k_i k_j``,
    ``sum w M_2 k_i k_j`` with ``u0 = sigma k.(L k)``, the moments of ``N(-u0, 2 k.T.k)``
    (:func:`_moments`) and ``q = T k / k.T.k`` (``k`` where
    ``k.T.k <= 0``). One loop instead of some 25 array operations over the 2304 directions: the
    second theory's root solvers call it some 18 000 times per (St, phi)."""
    m1 = 0.0
    kq = np.zeros((3, 3))
    kk3 = np.zeros((3, 3))
    kk2 = np.zeros((3, 3))
    Tk = np.empty(3)
    q = np.empty(3)
    for n in range(k.shape[0]):
        k0, k1, k2 = k[n, 0], k[n, 1], k[n, 2]
        for i in range(3):
            Tk[i] = T_ij[0, i] * k0 + T_ij[1, i] * k1 + T_ij[2, i] * k2
        kTk = Tk[0] * k0 + Tk[1] * k1 + Tk[2] * k2
        Lk0 = L[0, 0] * k0 + L[0, 1] * k1 + L[0, 2] * k2
        Lk1 = L[1, 0] * k0 + L[1, 1] * k1 + L[1, 2] * k2
        Lk2 = L[2, 0] * k0 + L[2, 1] * k1 + L[2, 2] * k2
        u0 = SIGMA * (Lk0 * k0 + Lk1 * k1 + Lk2 * k2)
        _, M1, M2, M3 = _moments(-u0, 2.0 * kTk)
        if kTk > 0:
            for i in range(3):
                q[i] = Tk[i] / kTk
        else:
            q[0], q[1], q[2] = k0, k1, k2
        w = wk[n]
        m1 += w * M1
        a = w * (M3 + u0 * M2)
        w3, w2 = w * M3, w * M2
        for i in range(3):
            ki = k[n, i]
            for j in range(3):
                kq[i, j] += a * ki * q[j]
                kk3[i, j] += w3 * ki * k[n, j]
                kk2[i, j] += w2 * ki * k[n, j]
    return m1, kq, kk3, kk2


def peculiar_source(T_ij, phi, e=1.0, g0_model: str = "lun-savage", closure: Closure = EXACT):
    """Collisional source in simple shear (``gamma = 1``) under ``closure.shear``. [gamma^3 a^2]

    ``"exact"``: :func:`collision_integrals` at ``L_12 = 1``. ``"linear"``: with ``S'`` and
    ``P'`` the derivatives along ``L`` at ``L = 0`` (Richardson), ``S0 + S' - (L P' + P' L^T)``: the
    midpoint-frame source and the collisional stress each to first order in the gradient, the
    stress work on the mean flow exact (the paper's structure, docs/theory.md section 3).
    """
    L = pure_shear_gradient(1.0)
    if closure.shear == "exact":
        return collision_integrals(T_ij, phi, e, L, g0_model).source
    h = 1e-2 * np.sqrt(max(np.trace(np.asarray(T_ij, float)) / 3.0, 1e-300))
    ci = {s: collision_integrals(T_ij, phi, e, s * L, g0_model) for s in (-2 * h, -h, 0.0, h, 2 * h)}

    def lin(attr):
        d1 = (getattr(ci[h], attr) - getattr(ci[-h], attr)) / (2 * h)
        d2 = (getattr(ci[2 * h], attr) - getattr(ci[-2 * h], attr)) / (4 * h)
        return (4 * d1 - d2) / 3
    dP = lin("stress")
    return ci[0.0].source + lin("source") - (L @ dP + dP @ L.T)


def balance_residual(T_ij, St, phi, e=1.0, g0_model: str = "lun-savage", closure: Closure = EXACT):
    """Residual of the steady second-moment balance in simple shear (``gamma = 1``). [gamma^3 a^2]

    ``-(T_ik L_jk + T_jk L_ik) - (2/tau_p)(T_ij - T_bath delta_ij) + S_ij(T)`` with ``L_12 = 1``;
    zero at a steady state (``T_bath = closure.T_bath``, 0 for our model).

    Parameters
    ----------
    T_ij : kinetic stress (3, 3). [(gamma a)^2]
    St : Stokes number ``tau_p gamma`` (``inf`` = no drag). [-]
    phi : solid volume fraction. [-]
    e : normal restitution coefficient. [-]
    closure : :class:`Closure` options.
    """
    T_ij = np.asarray(T_ij, float)
    L = pure_shear_gradient(1.0)
    S = peculiar_source(T_ij, phi, e, g0_model, closure)
    return -(T_ij @ L.T + L @ T_ij) - 2.0 * float(_inv(St)) * (T_ij - closure.T_bath * np.eye(3)) + S


def _stress(T22, y):
    """``T_ij`` from ``T22`` and ``y = (T11, T33, T12)``."""
    T11, T33, T12 = y
    return np.array([[T11, T12, 0.0], [T12, T22, 0.0], [0.0, 0.0, T33]])


def _reduced(T22, y, St, phi, e, g0_model, closure=EXACT):
    """11, 33 and 12 balances at fixed ``T22`` (scaled by ``T22``) and the 22 balance (scaled)."""
    R = balance_residual(_stress(T22, y), St, phi, e, g0_model, closure)
    return np.array([R[0, 0], R[2, 2], R[0, 1]]) / T22, float(R[1, 1] / T22)


def _positive(T22, y):
    return bool(np.all(np.linalg.eigvalsh(_stress(T22, y)) > 0))


def _solve_shape(T22, y0, St, phi, e, g0_model, closure=EXACT):
    """Solve the 11, 33, 12 balances at fixed ``T22`` from ``y0``; ``None`` if it fails."""
    if y0 is None or not np.all(np.isfinite(y0)):
        return None
    from scipy.optimize import root

    sol = root(lambda z: _reduced(T22, z * T22, St, phi, e, g0_model, closure)[0], np.asarray(y0) / T22, method="hybr",
               options={"xtol": 1e-12})
    y = sol.x * T22
    if not sol.success or not _positive(T22, y) or np.max(np.abs(sol.fun)) > 1e-9:
        return None
    return y


def _jacobian(T_ij, St, phi, e, g0_model, closure=EXACT, rel=1e-6):
    """Jacobian of the (11, 22, 33, 12) balances w.r.t. ``(T11, T22, T33, T12)`` (central differences)."""
    idx = [(0, 0), (1, 1), (2, 2), (0, 1)]
    J = np.zeros((4, 4))
    h = rel * np.trace(T_ij) / 3.0
    for c, (i, j) in enumerate(idx):
        d = np.zeros((3, 3))
        d[i, j] = d[j, i] = h
        Rp = balance_residual(T_ij + d, St, phi, e, g0_model, closure)
        Rm = balance_residual(T_ij - d, St, phi, e, g0_model, closure)
        J[:, c] = [(Rp[a, b] - Rm[a, b]) / (2 * h) for a, b in idx]
    return J


def steady_states(St: float, phi: float, e: float = 1.0, g0_model: str = "lun-savage",
                  n_scan: int = 48, T22_max: float | None = None, closure: Closure = EXACT):
    """All steady ``T_ij`` of the anisotropic-Maxwellian Enskog balance, highest ``T`` first.

    A scan in ``T22`` (log grid of ``n_scan`` points from half the quenched ``T22`` (1e-5 of it
    for the linear-shear ablation) up to
    ``T22_max``, default ``max(10 St^2, 4 * paper-ignited T)``) solves the 11, 33 and 12
    balances at each ``T22`` by continuation (they fix ``T12`` from the 12 balance and ``T11``
    from its shear production) and locates the sign changes of the 22 balance; each root is
    refined by Brent's method. Returns a list of ``(T_ij, stable)``; ``stable``: every eigenvalue
    of the Jacobian of the moment equations ``dT_ij/dt`` has a negative real part.

    Parameters
    ----------
    St : Stokes number ``tau_p gamma``, finite. [-]
    phi : solid volume fraction. [-]
    e : normal restitution coefficient. [-]
    g0_model : pair-distribution model.
    n_scan : scan points. [-]
    T22_max : upper end of the scan. [(gamma a)^2]
    closure : :class:`Closure` options (fluid noise, exact or linearised shear terms).
    """
    from .ignited import ignited
    from .quenched import quenched_stress
    _check_inputs(St, phi, e)
    if not np.isfinite(St):
        from sheardiff.params import ParameterError
        raise ParameterError("the anisotropic-Enskog theory needs a finite St (drag); got St = inf")
    Tq = quenched_stress(St, phi, e, g0_model)
    yq = np.array([Tq[0, 0], Tq[2, 2], Tq[0, 1]]) / Tq[1, 1]
    if T22_max is None:
        T22_max = max([10.0 * St * St, 10.0 * closure.T_bath] + [4.0 * b.T for b in ignited(St, phi, e, g0_model)])
    # the exact closure never goes below the quenched state; the linear-shear ablation has the paper's
    # cold collisional-viscous root, far lower
    s = np.geomspace((0.5 if closure.shear == "exact" else 1e-5) * Tq[1, 1], T22_max, n_scan)
    ys, fs = [None] * n_scan, np.full(n_scan, np.nan)
    y_prev = None
    for n in range(n_scan):
        guesses = ([y_prev * s[n] / s[n - 1]] if y_prev is not None else []) + [yq * s[n], np.array([1.0, 1.0, 0.0]) * s[n]]
        y = None
        for g in guesses:
            y = _solve_shape(s[n], g, St, phi, e, g0_model, closure)
            if y is not None:
                break
        ys[n] = y
        if y is not None:
            fs[n] = _reduced(s[n], y, St, phi, e, g0_model, closure)[1]
            y_prev = y
    out = []
    for n in range(n_scan - 1):
        if not (np.isfinite(fs[n]) and np.isfinite(fs[n + 1])) or np.sign(fs[n]) == np.sign(fs[n + 1]):
            continue
        state = {"y": ys[n], "s": s[n]}

        def f(T22, n=n):
            y = None
            for y0, s0 in ((state["y"], state["s"]), (ys[n], s[n]), (ys[n + 1], s[n + 1])):
                y = _solve_shape(T22, y0 * T22 / s0, St, phi, e, g0_model, closure)
                if y is not None:
                    break
            if y is None:
                raise RuntimeError("shape solve failed inside a bracket")
            state["y"], state["s"] = y, T22
            return _reduced(T22, y, St, phi, e, g0_model, closure)[1]

        from scipy.optimize import brentq

        try:
            T22 = brentq(f, s[n], s[n + 1], xtol=1e-15 * s[n], rtol=1e-13)
            y = _solve_shape(T22, state["y"] * T22 / state["s"], St, phi, e, g0_model, closure)
        except RuntimeError:
            continue
        if y is None:
            continue
        T_ij = _stress(T22, y)
        ev = np.linalg.eigvals(_jacobian(T_ij, St, phi, e, g0_model, closure))
        out.append((T_ij, bool(np.all(ev.real < 0))))
    out.sort(key=lambda b: -np.trace(b[0]))
    return out


def anisotropic_enskog(St: float, phi: float, e: float = 1.0, g0_model: str = "lun-savage",
                       T_bath: float = 0.0, shear: str = "exact") -> list[Branch]:
    """Every steady state of the second theory for scalar ``(St, phi, e)``, highest ``T`` first (``a = gamma = 1``).

    Each :class:`Branch` has ``regime = "anisotropic-enskog"``, its own ``tau_c = 1/omega`` from the
    collision frequency of the same closure, and ``D`` from Eq. (9) fed with that ``T_ij`` and
    ``tau_c``. ``extra``: ``sigma_gamma_over_sqrtT`` (``2 a gamma/sqrt(T)``), ``P12_collisional``.

    Parameters
    ----------
    St : Stokes number ``tau_p gamma``, finite. [-]
    phi : solid volume fraction. [-]
    e : normal restitution coefficient. [-]
    g0_model : pair-distribution model.
    T_bath : Langevin noise temperature of the fluid; 0 (default) is our model. [(gamma a)^2]
    shear : ``"exact"`` (the theory) or ``"linear"`` (ablation, see :class:`Closure`).
    """
    closure = Closure(T_bath=float(T_bath), shear=shear)
    out = []
    for T_ij, stable in steady_states(St, phi, e, g0_model, closure=closure):
        ci = collision_integrals(T_ij, phi, e, pure_shear_gradient(1.0), g0_model)
        T = float(np.trace(T_ij) / 3.0)
        tc = 1.0 / ci.frequency
        D = diffusion_pure_shear(T_ij, tc, St, phi, e, 1.0, g0_model)
        res = balance_residual(T_ij, St, phi, e, g0_model, closure)
        out.append(Branch(T=T, T_ij=T_ij, tau_c=tc, tau_p_over_tau_c=float(St / tc), D=np.asarray(D, float),
                          D_iso=float(D_iso(T, tc, St, e)),
                          regime=THEORY_NAME if shear == "exact" else f"{THEORY_NAME} (linear shear)", stable=stable,
                          residual=float(np.max(np.abs(res))),
                          extra={"sigma_gamma_over_sqrtT": SIGMA / np.sqrt(T),
                                 "P12_collisional": float(ci.stress[0, 1])}))
    return out
