"""Exact flights under Stokes drag in the linear shear, and the event times they imply.

Law of motion between collisions (paper section II): ``dv/dt = (u(x) - v)/tau_p``, ``u = gamma x2
e1``. With the peculiar velocity ``C = v - gamma x2 e1`` at ``t = 0``, ``E = exp(-t/tau_p)`` and

    phi(t) = t - tau_p (1 - E)                        ( <= t^2 / (2 tau_p) ),
    psi(t) = tau_p [t (1 + E) - 2 tau_p (1 - E)]      ( <= t^3 / (6 tau_p) ),

the exact solution (:func:`.drag.propagate_exact`) is the straight line plus a bounded bend:

    x(t) = x + v t - phi(t) C + gamma C2 psi(t) e1,
    v(t) = ((C1 - gamma C2 t) E + gamma x2(t), C2 E, C3 E).

The equations are linear and ``u`` is linear in ``x``, so the separation ``r`` of two particles
and their relative velocity ``g`` (Lees-Edwards shift included) obey the same law with ``c = g -
gamma r2 e1``; the bend of a pair or of a particle's neighbour-list excursion is bounded by

    |x(t) - (x + v t)| <= alpha t^2 + beta t^3,   alpha = |C| / (2 tau_p),  beta = gamma |C2| / (6 tau_p),

(both bounds on ``phi`` and ``psi`` hold for every ``t >= 0``: docs/theory.md, "Exact flights").

Contact (:func:`pair_contact`). The first ``t`` in ``[0, H]`` with ``|r(t)| = 2a`` is found by safe
advancement: from the current exact state, a window ``W`` with bend bound ``B = alpha W^2 + beta
W^3`` is chosen and the straight line is tested against the inflated sphere ``2a + B``; its first
contact (or ``W`` when there is none) can never pass the true first contact, and the exact flight
moves the pair there. The bend of a window that ends at the straight-line contact is second order in
the gap, so the gap converges quadratically; the pair is declared at contact when the gap is below
:data:`GAP_TOL` and it approaches (the rest of the gap is then closed on the straight line, whose
bend there is below roundoff). Sequences that do not converge in :data:`MAX_ADVANCES` (grazing
pairs) return the time reached, a lower bound, flagged as not at contact; the drift, which sees only
the time, re-checks an event by the pair's distance (:data:`.collide.RECHECK_GAP`).

Shell event (:func:`shell_time`): the first time the straight excursion reaches ``delta - B`` is
never later than the true ``|e(t)| = delta``; an early re-listing is harmless (the list only needs
``|e| <= delta``), so no refinement is needed.

With ``tau_inv = 0`` (no drag) every function here is the straight line of :mod:`.collide`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS
from sheardiff.sim.nlist import shell_root

#: Contact distance ``2a``. [a]
CONTACT = 2.0
#: A pair within this gap of contact and approaching is at contact. [a]
GAP_TOL = 1e-10
#: Safe advances allowed to one contact search. [-]
MAX_ADVANCES = 64
#: Below ``u = t / tau_p`` of this size ``phi`` and ``psi`` come from their series (no cancellation). [-]
SERIES_U = 0.125
#: Below this ``u`` a shorter series suffices (the flights inside a step at St >= 5). [-]
SHORT_SERIES_U = 0.02
#: Series coefficients: ``phi / tau_p = u^2 sum_k PHI_SERIES[k] u^k`` (``(-1)^n / n!``, n = 2..12) and
#: ``psi / tau_p^2 = u^3 sum_k PSI_SERIES[k] u^k`` (``(-1)^(n-1) (n - 2) / n!``, n = 3..12); the
#: truncation is below 1e-14 relative at ``SERIES_U``, and at ``SHORT_SERIES_U`` with the terms to
#: ``u^8`` (``SHORT_TERMS``). [-]
PHI_SERIES = np.array([(-1.0) ** n / math.factorial(n) for n in range(2, 13)])
PSI_SERIES = np.array([(-1.0) ** (n - 1) * (n - 2) / math.factorial(n) for n in range(3, 13)])
SHORT_TERMS = (7, 6)


@njit(inline="always", **JIT_FLAGS)
def _horner(coef, n, u):
    """``sum_{k < n} coef[k] u^k`` by Horner's rule."""
    p = coef[n - 1]
    for k in range(n - 2, -1, -1):
        p = coef[k] + u * p
    return p


@njit(inline="always", **JIT_FLAGS)
def drag_factors(h, tau_p, tau_inv):
    """``(s, E, phi, psi)`` of a flight of ``h >= 0`` (module docstring): ``s = tau_p (1 - E) = h -
    phi``, free of cancellation at small ``h / tau_p`` (series below :data:`SERIES_U`). [time, -, time, time^2]
    """
    if tau_inv == 0.0:
        return h, 1.0, 0.0, 0.0
    u = h * tau_inv
    if u < SERIES_U:
        n_phi, n_psi = (SHORT_TERMS[0], SHORT_TERMS[1]) if u < SHORT_SERIES_U else (PHI_SERIES.size, PSI_SERIES.size)
        phi = tau_p * u * u * _horner(PHI_SERIES, n_phi, u)
        psi = tau_p * tau_p * u * u * u * _horner(PSI_SERIES, n_psi, u)
        s = h - phi
        return s, 1.0 - s * tau_inv, phi, psi
    one_m_E = -math.expm1(-u)
    E = 1.0 - one_m_E
    s = tau_p * one_m_E
    phi = h - s
    psi = tau_p * (h * (1.0 + E) - 2.0 * s)
    return s, E, phi, psi


@njit(inline="always", **JIT_FLAGS)
def flown(x1, x2, x3, v1, v2, v3, h, gamma, tau_p, tau_inv):
    """Position and velocity after an exact flight of ``h >= 0`` from ``(x, v)`` (module docstring). [a, a/time]

    Also the relative motion of a pair (``x = r``, ``v = g``).
    """
    s, E, phi, psi = drag_factors(h, tau_p, tau_inv)
    C1 = v1 - gamma * x2
    y2 = x2 + v2 * s
    return (x1 + v1 * h - phi * C1 + gamma * v2 * psi, y2, x3 + v3 * s,
            (C1 - gamma * v2 * h) * E + gamma * y2, v2 * E, v3 * E)


@njit(inline="always", **JIT_FLAGS)
def fly_point(x1, x2, x3, v1, v2, v3, P1, P2, P3, R2, q, h, gamma, tau_p, tau_inv):
    """Exact flight of one particle by ``h >= 0``: position ``x`` [a], velocity ``v`` [a/time], the
    peculiar displacement ``P = int C dt`` [a] and the excursion integral ``q += int (P2 - R2) dt``
    [a time] (``R2 = pref2``, :mod:`.nlist`); returns the new ``(x, v, P, q)`` (scalars in and out,
    see :func:`.box.wrap_point`).

    ``int C2 dt = C2 s``; ``int C1 dt = C1 s - gamma C2 tau_p (s - h E)``; ``int (P2 - pref2) dt =
    (P2 - pref2) h + C2 tau_p phi`` (``s = tau_p (1 - E)``).
    """
    s, E, phi, psi = drag_factors(h, tau_p, tau_inv)
    C1 = v1 - gamma * x2
    C2 = v2
    C3 = v3
    q += (P2 - R2) * h + C2 * tau_p * phi
    P1 += C1 * s - gamma * C2 * tau_p * (s - h * E)
    P2 += C2 * s
    P3 += C3 * s
    x1 += v1 * h - phi * C1 + gamma * C2 * psi
    x2 += C2 * s
    x3 += C3 * s
    return x1, x2, x3, (C1 - gamma * C2 * h) * E + gamma * x2, C2 * E, C3 * E, P1, P2, P3, q


@njit(**JIT_FLAGS)
def fly(x, v, disp, pref, q, i, h, gamma, tau_p, tau_inv):
    """:func:`fly_point` on row ``i`` of the arrays, in place (``x``, ``v``, ``disp``, ``q``)."""
    (x[i, 0], x[i, 1], x[i, 2], v[i, 0], v[i, 1], v[i, 2], disp[i, 0], disp[i, 1], disp[i, 2],
     q[i]) = fly_point(x[i, 0], x[i, 1], x[i, 2], v[i, 0], v[i, 1], v[i, 2], disp[i, 0], disp[i, 1], disp[i, 2],
                       pref[i, 1], q[i], h, gamma, tau_p, tau_inv)


@njit(inline="always", **JIT_FLAGS)
def bend_coefficients(c1, c2, c3, gamma, tau_inv):
    """``(alpha, beta)`` of the bend bound ``alpha t^2 + beta t^3`` for the peculiar velocity ``c``
    (``|c|`` bounded by its 1-norm, no square root). [a/time^2, a/time^3]"""
    a2 = abs(c2)
    alpha = 0.5 * tau_inv * (abs(c1) + a2 + abs(c3))
    beta = (gamma * tau_inv / 6.0) * a2
    return alpha, beta


@njit(inline="always", **JIT_FLAGS)
def line_time(c, b, gg):
    """First ``t >= 0`` with ``|r + g t|^2 = R^2`` from outside (``c = r^2 - R^2 > 0``, ``b = r.g``,
    ``gg = g^2``); ``inf`` if the line does not reach the sphere. Stable root ``c / (-b +
    sqrt(b^2 - g^2 c))``. [time]"""
    if b >= 0.0:
        return np.inf
    disc = b * b - gg * c
    if disc <= 0.0:
        return np.inf
    return c / (-b + math.sqrt(disc))


@njit(inline="always", **JIT_FLAGS)
def _bend_window(alpha, beta, b):
    """The longest ``t`` with ``alpha t^2 <= b`` and ``beta t^3 <= b``: below it the bend bound is at
    most ``2 b``. [time]"""
    t1 = math.sqrt(b / alpha) if alpha > 0.0 else np.inf
    t2 = (b / beta) ** (1.0 / 3.0) if beta > 0.0 else np.inf
    return t1 if t1 < t2 else t2


@njit(inline="always", **JIT_FLAGS)
def _bend_reach(alpha, beta, d, gn):
    """Smallest ``t`` at which the bend bound could cover ``d + gn t`` (``d, gn >= 0``): the larger
    of the positive roots of ``alpha t^2 + beta t^3 = d`` (bounded below by the root of the larger
    term) and ``alpha t + beta t^2 = gn``; ``inf`` without bend. [time]"""
    if alpha <= 0.0 and beta <= 0.0:
        return np.inf
    t_gn = 0.0
    if gn > 0.0:
        t_gn = 2.0 * gn / (alpha + math.sqrt(alpha * alpha + 4.0 * beta * gn))
    t_d = _bend_window(alpha, beta, 0.5 * d) if d > 0.0 else 0.0  # alpha t^2 + beta t^3 = d lies above it
    return t_gn if t_gn > t_d else t_d


@njit(**JIT_FLAGS)
def contact_search(r1, r2, r3, g1, g2, g3, H, gamma, tau_p, tau_inv):
    """First contact ``|r(t)| = 2a`` of a pair in exact flight within ``[0, H]`` by safe advancement
    (module docstring). Returns ``(t, at_contact)``: ``(inf, False)`` if none; ``at_contact = False``
    with a finite ``t`` when :data:`MAX_ADVANCES` ran out (``t`` is then a lower bound). [time, -]
    """
    t = 0.0
    for _ in range(MAX_ADVANCES):
        rr = r1 * r1 + r2 * r2 + r3 * r3
        b = r1 * g1 + r2 * g2 + r3 * g3
        d = math.sqrt(rr) - CONTACT
        gg = g1 * g1 + g2 * g2 + g3 * g3
        alpha, beta = bend_coefficients(g1 - gamma * r2, g2, g3, gamma, tau_inv)
        if d <= GAP_TOL and b < 0.0:
            # at contact: the last bit on the straight line when its bend is below roundoff
            line = line_time(rr - CONTACT * CONTACT, b, gg) if d > 0.0 else 0.0
            if line < H - t and line * line * (alpha + beta * line) < 1e-6 * GAP_TOL:
                t += line
            return t, True
        S = H - t
        if S <= 0.0:
            return np.inf, False
        if b >= 0.0:
            # receding (or tangent): |r + g t| >= |r| + g_n t (g_n = r.g/|r|), so a contact needs the
            # bend to cover d + g_n t: no contact before the larger of the times at which
            # alpha t^2 + beta t^3 reaches d and alpha t + beta t^2 reaches g_n
            step = _bend_reach(alpha, beta, d if d > 0.0 else 0.0, b / math.sqrt(rr))
            if step >= S:
                return np.inf, False
            if not step > 0.0:
                return np.inf, False  # tangent at contact: no contact resolvable here
        else:
            W = S
            line = line_time(rr - CONTACT * CONTACT, b, gg)
            if line < W:
                W = line
            bend = W * W * (alpha + beta * W)
            if bend > 0.5 * d:  # window too long for the gap: one whose bend is below d/2
                W = 0.7 * _bend_window(alpha, beta, 0.5 * d)
                bend = W * W * (alpha + beta * W)
            R = CONTACT + bend
            s = line_time(rr - R * R, b, gg)
            if s < W:
                step = s
            elif W >= S:
                return np.inf, False
            else:
                step = W
        r1, r2, r3, g1, g2, g3 = flown(r1, r2, r3, g1, g2, g3, step, gamma, tau_p, tau_inv)
        t += step
    return t, False


@njit(inline="always", **JIT_FLAGS)
def guess_errors(C1, C2, C3, h, gamma, tau_inv):
    """``(position_error, velocity_error)`` of the straight guess ``(x + v h, v)`` for an exact flight
    of ``h`` from peculiar velocity ``C``: the bend bound, and ``|v(h) - v|_1 <= 2 alpha h + 3 beta h^2``
    (``|C_k| (1 - E) <= |C_k| u``; ``tau_p (1 - E) - h E <= h u / 2``). [a, a/time]"""
    alpha, beta = bend_coefficients(C1, C2, C3, gamma, tau_inv)
    return h * h * (alpha + beta * h), h * (2.0 * alpha + 3.0 * beta * h)


@njit(inline="always", **JIT_FLAGS)
def contact_lower_bound(r1, r2, r3, g1, g2, g3, W, pos_err, vel_err, gamma, tau_inv):
    """A time ``<=`` the first contact within ``[0, W]`` of a pair whose exact state differs from
    the guess ``(r, g)`` by at most ``pos_err`` and ``vel_err`` (1-norm); ``inf`` if no contact
    within ``W`` is possible. [time]

    The guess's straight line against the sphere inflated by everything it misses over ``W``:
    ``pos_err + vel_err W + alpha' W^2 + beta' W^3`` (``alpha', beta'`` of the guess's peculiar
    velocity widened by the errors).
    """
    alpha, beta = bend_coefficients(abs(g1 - gamma * r2) + vel_err + gamma * pos_err, abs(g2) + vel_err,
                                    abs(g3) + vel_err, gamma, tau_inv)
    R = CONTACT + pos_err + W * (vel_err + W * (alpha + beta * W))
    rr = r1 * r1 + r2 * r2 + r3 * r3
    c = rr - R * R
    b = r1 * g1 + r2 * g2 + r3 * g3
    if c <= 0.0:
        if b <= 0.0:
            return 0.0
        # receding: |r + g t| >= |r| + g_n t, so a contact needs pos_err + alpha' t^2 + beta' t^3 to
        # cover the gap and (g_n - vel_err) t
        rn = math.sqrt(rr)
        d = rn - CONTACT - pos_err
        gn = b / rn - vel_err
        if d < 0.0 or gn <= 0.0:
            return 0.0
        t = _bend_reach(alpha, beta, d, gn)
        return t if t < W else np.inf
    if b >= 0.0 or c + 2.0 * b * W > 0.0:
        return np.inf
    t = line_time(c, b, g1 * g1 + g2 * g2 + g3 * g3)
    return t if t < W else np.inf


@njit(inline="always", **JIT_FLAGS)
def pair_contact(r1, r2, r3, g1, g2, g3, H, gamma, tau_p, tau_inv):
    """``(t, overlap)`` of a pair in exact flight: its first contact within ``H`` (``inf`` if none;
    :func:`contact_search`, whose time may be a lower bound short of contact after
    :data:`MAX_ADVANCES`: the drift then re-checks) and its overlap ``2a - |r|`` now (0 when apart).
    [time, a]

    Cheap necessary test first (:func:`contact_lower_bound` with an exact state): a contact within
    ``H`` needs the straight line to reach the sphere inflated by the window's bend bound, or for a
    receding pair the bend to catch up with its separation.
    """
    rr = r1 * r1 + r2 * r2 + r3 * r3
    ov = CONTACT - math.sqrt(rr) if rr < CONTACT * CONTACT else 0.0
    if contact_lower_bound(r1, r2, r3, g1, g2, g3, H, 0.0, 0.0, gamma, tau_inv) == np.inf:
        return np.inf, ov
    return contact_search(r1, r2, r3, g1, g2, g3, H, gamma, tau_p, tau_inv)[0], ov


@njit(inline="always", **JIT_FLAGS)
def shell_time(e1, e2, e3, w1, w2, w3, C1, C2, C3, delta_shell, S, gamma, tau_inv):
    """A time ``<= min(S, first |e(t)| = delta_shell)`` for an excursion ``e`` with straight rate ``w``
    and peculiar velocity ``C`` in exact flight, ``inf`` if the shell is not reached within ``S``. [time]

    The straight excursion against the shell shrunk by the bend bound of the window (module
    docstring); a window whose bend would exceed half the shell is shortened and its end returned
    when the shrunk shell is not reached in it.
    """
    alpha, beta = bend_coefficients(C1, C2, C3, gamma, tau_inv)
    W = S
    bend = W * W * (alpha + beta * W)
    if bend > 0.5 * delta_shell:
        W = 0.7 * _bend_window(alpha, beta, 0.5 * delta_shell)
        bend = W * W * (alpha + beta * W)
    t = shell_root(e1, e2, e3, w1, w2, w3, delta_shell - bend)
    if t < W:
        return t
    if W >= S:
        return np.inf
    return W
