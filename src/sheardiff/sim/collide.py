"""Binary collisions of smooth hard spheres and the event-driven drift inside one time step.

Collision rule (docs/theory.md, section 2): with ``k`` the unit vector from B to A at contact
and ``g = v_A - v_B`` (Lees-Edwards velocity shift included for image pairs),

    v_A' = v_A - (1+e)/2 (g.k) k,   v_B' = v_B + (1+e)/2 (g.k) k,   only when g.k < 0.

Momentum is conserved; the kinetic energy lost is ``(1 - e^2)/4 (g.k)^2`` (m = 1).

Drift: during the straight-line part of a kick-drift-kick step every particle flies freely;
contact times of the pairs in the pair list are exact roots of ``|r + g t|^2 = (2a)^2``,
processed in time order from a binary heap (several per particle if they happen). Each particle
keeps its own local time; after a collision only the list neighbours of the two partners are
re-predicted, and stale events are recognised by per-particle collision counters.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS
from sheardiff.sim.box import min_image

#: Contact distance ``2a``. [a]
CONTACT = 2.0
#: Largest tolerated overlap ``2a - |r|``. [a]
OVERLAP_TOL = 1e-9

# kernel flags (bit mask)
FLAG_STALE_LIST = 1
FLAG_OVERLAP = 2
FLAG_RUNAWAY = 4
FLAG_DT_TOO_LARGE = 8


@njit(inline="always", **JIT_FLAGS)
def contact_time(r1, r2, r3, g1, g2, g3):
    """Time until ``|r + g t| = 2a`` for an approaching pair, ``inf`` if they never touch. [time]

    Stable root ``t = c / (-b + sqrt(b^2 - g^2 c))`` with ``b = r.g``, ``c = r^2 - 4``; a pair already
    at or inside contact (roundoff) and approaching gets ``t = 0``.

    r : separation A - B (minimum image). [a]
    g : relative velocity v_A - v_B of the same image pair. [a/time]
    """
    b = r1 * g1 + r2 * g2 + r3 * g3
    if b >= 0.0:
        return np.inf
    c = r1 * r1 + r2 * r2 + r3 * r3 - CONTACT * CONTACT
    if c <= 0.0:
        return 0.0
    gg = g1 * g1 + g2 * g2 + g3 * g3
    disc = b * b - gg * c
    if disc <= 0.0:
        return np.inf
    return c / (-b + math.sqrt(disc))


@njit(inline="always", **JIT_FLAGS)
def collide(vA, vB, k, g, e):
    """Apply the smooth hard-sphere rule to two velocity 3-vectors in place.

    vA, vB : velocities of A and B (arrays of length 3), modified. [a/time]
    k : unit vector from B to A at contact. [-]
    g : relative velocity ``v_A - v_B`` incl. the Lees-Edwards shift. [a/time]
    e : normal restitution coefficient. [-]

    Returns ``(g.k, energy_loss)``; nothing changes when ``g.k >= 0`` (receding).
    """
    gk = g[0] * k[0] + g[1] * k[1] + g[2] * k[2]
    if gk >= 0.0:
        return gk, 0.0
    J = 0.5 * (1.0 + e) * gk
    for d in range(3):
        vA[d] -= J * k[d]
        vB[d] += J * k[d]
    return gk, 0.25 * (1.0 - e * e) * gk * gk


# ---------------------------------------------------------------- binary heap of events
@njit(inline="always", **JIT_FLAGS)
def heap_push(ht, hev, n, t, a, b, ca, cb):
    """Push event (t, a, b, ca, cb) onto a heap with free capacity; returns the new size."""
    i = n
    n += 1
    while i > 0:
        p = (i - 1) >> 1
        if ht[p] <= t:
            break
        ht[i] = ht[p]
        hev[i, 0] = hev[p, 0]
        hev[i, 1] = hev[p, 1]
        hev[i, 2] = hev[p, 2]
        hev[i, 3] = hev[p, 3]
        i = p
    ht[i] = t
    hev[i, 0] = a
    hev[i, 1] = b
    hev[i, 2] = ca
    hev[i, 3] = cb
    return n


@njit(**JIT_FLAGS)
def heap_grow(ht, hev, n):
    """Copy the heap into storage of twice the capacity; returns (ht, hev)."""
    cap = 2 * ht.shape[0] + 64
    ht2 = np.empty(cap, dtype=np.float64)
    hev2 = np.empty((cap, 4), dtype=np.int64)
    ht2[:n] = ht[:n]
    hev2[:n] = hev[:n]
    return ht2, hev2


@njit(inline="always", **JIT_FLAGS)
def heap_reserve(ht, hev, n, need):
    """Storage with room for ``need`` events (grown outside the hot loops); returns (ht, hev)."""
    while ht.shape[0] < need:
        ht, hev = heap_grow(ht, hev, n)
    return ht, hev


@njit(inline="always", **JIT_FLAGS)
def heap_pop(ht, hev, n):
    """Remove the earliest event; returns (t, a, b, ca, cb, n)."""
    t = ht[0]
    a = hev[0, 0]
    b = hev[0, 1]
    ca = hev[0, 2]
    cb = hev[0, 3]
    n -= 1
    if n > 0:
        tl = ht[n]
        l0 = hev[n, 0]
        l1 = hev[n, 1]
        l2 = hev[n, 2]
        l3 = hev[n, 3]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= n:
                break
            if c + 1 < n and ht[c + 1] < ht[c]:
                c += 1
            if ht[c] >= tl:
                break
            ht[i] = ht[c]
            hev[i, 0] = hev[c, 0]
            hev[i, 1] = hev[c, 1]
            hev[i, 2] = hev[c, 2]
            hev[i, 3] = hev[c, 3]
            i = c
        ht[i] = tl
        hev[i, 0] = l0
        hev[i, 1] = l1
        hev[i, 2] = l2
        hev[i, 3] = l3
    return t, a, b, ca, cb, n


# ---------------------------------------------------------------- drift with events
@njit(inline="always", **JIT_FLAGS)
def _advance_to(x, v, disp, pref, q, tl, i, t, gamma):
    """Fly particle ``i`` straight from its local time to ``t``; accumulate ``P = int C dt`` exactly.

    ``int C1 dt = v1 dtau - gamma x2_mid dtau`` over a straight segment; ``q`` accumulates
    ``int (P2 - P2_ref) dt`` (exact trapezoid, P2 is linear) for the pair-list criterion.
    """
    h = t - tl[i]
    if h > 0.0:
        x2mid = x[i, 1] + 0.5 * v[i, 1] * h
        dp2_before = disp[i, 1] - pref[i, 1]
        disp[i, 0] += (v[i, 0] - gamma * x2mid) * h
        disp[i, 1] += v[i, 1] * h
        disp[i, 2] += v[i, 2] * h
        q[i] += 0.5 * (dp2_before + disp[i, 1] - pref[i, 1]) * h
        x[i, 0] += v[i, 0] * h
        x[i, 1] += v[i, 1] * h
        x[i, 2] += v[i, 2] * h
        tl[i] = t


@njit(inline="always", **JIT_FLAGS)
def _fly(x, v, disp, pref, q, i, h, gamma):
    """:func:`_advance_to` by ``h >= 0`` without the local-time book-keeping (``h = 0`` adds exact
    zeros)."""
    x2mid = x[i, 1] + 0.5 * v[i, 1] * h
    dp2_before = disp[i, 1] - pref[i, 1]
    disp[i, 0] += (v[i, 0] - gamma * x2mid) * h
    disp[i, 1] += v[i, 1] * h
    disp[i, 2] += v[i, 2] * h
    q[i] += 0.5 * (dp2_before + disp[i, 1] - pref[i, 1]) * h
    x[i, 0] += v[i, 0] * h
    x[i, 1] += v[i, 1] * h
    x[i, 2] += v[i, 2] * h


@njit(inline="always", **JIT_FLAGS)
def drift_budget_ok(disp, pref, q, i, gamma, budget):
    """Pair-list criterion for particle ``i``: ``|d_i| <= budget`` with ``d = P - P_ref + gamma q e1``."""
    d1 = disp[i, 0] - pref[i, 0] + gamma * q[i]
    d2 = disp[i, 1] - pref[i, 1]
    d3 = disp[i, 2] - pref[i, 2]
    return d1 * d1 + d2 * d2 + d3 * d3 <= budget * budget


@njit(inline="always", **JIT_FLAGS)
def _predict_start(x, v, a, b, delta0, L, gamma, dt, ovmax):
    """:func:`_predict` at the start of a drift (every local time 0, the same arithmetic);
    returns ``(t, ovmax)`` with the largest overlap seen so far, kept in a register."""
    r1, r2, r3, k2 = min_image(x[a, 0] - x[b, 0], x[a, 1] - x[b, 1], x[a, 2] - x[b, 2], delta0, L)
    g1 = v[a, 0] - v[b, 0] - k2 * gamma * L
    g2 = v[a, 1] - v[b, 1]
    g3 = v[a, 2] - v[b, 2]
    c = r1 * r1 + r2 * r2 + r3 * r3 - CONTACT * CONTACT
    if c < 0.0:
        ov = CONTACT - math.sqrt(c + CONTACT * CONTACT)
        if ov > ovmax:
            ovmax = ov
    bb = r1 * g1 + r2 * g2 + r3 * g3
    if bb >= 0.0 or c + 2.0 * bb * dt > 0.0:
        return np.inf, ovmax
    return contact_time(r1, r2, r3, g1, g2, g3), ovmax


@njit(inline="always", **JIT_FLAGS)
def _save(x, v, disp, q, i, mark, undo_idx, undo_val, n_saved):
    """Record particle ``i``'s state at the start of the drift, once; returns the new count."""
    if mark[i] != 0:
        return n_saved
    mark[i] = 1
    undo_idx[n_saved] = i
    for d in range(3):
        undo_val[n_saved, d] = x[i, d]
        undo_val[n_saved, 3 + d] = v[i, d]
        undo_val[n_saved, 6 + d] = disp[i, d]
    undo_val[n_saved, 9] = q[i]
    return n_saved + 1


@njit(**JIT_FLAGS)
def _restore(x, v, disp, q, tl, mark, undo_idx, undo_val, n_saved):
    """Put every particle touched in this drift back to its state at the start of the drift."""
    for s in range(n_saved):
        i = undo_idx[s]
        for d in range(3):
            x[i, d] = undo_val[s, d]
            v[i, d] = undo_val[s, 3 + d]
            disp[i, d] = undo_val[s, 6 + d]
        q[i] = undo_val[s, 9]
        tl[i] = 0.0
        mark[i] = 0


@njit(inline="always", **JIT_FLAGS)
def _end_excursion2(x, v, disp, pref, q, tl, i, t, gamma):
    """``|d_i|^2`` of :func:`drift_budget_ok` as if particle ``i`` were flown to ``t`` by
    :func:`_advance_to` (the same arithmetic; for ``h = 0`` the updates add exact zeros, so no
    branch is needed), nothing written. [a^2]"""
    h = t - tl[i]
    x2mid = x[i, 1] + 0.5 * v[i, 1] * h
    dp2_before = disp[i, 1] - pref[i, 1]
    D0 = disp[i, 0] + (v[i, 0] - gamma * x2mid) * h
    D1 = disp[i, 1] + v[i, 1] * h
    D2 = disp[i, 2] + v[i, 2] * h
    Q = q[i] + 0.5 * (dp2_before + D1 - pref[i, 1]) * h
    d1 = D0 - pref[i, 0] + gamma * Q
    d2 = D1 - pref[i, 1]
    d3 = D2 - pref[i, 2]
    return d1 * d1 + d2 * d2 + d3 * d3


@njit(inline="always", **JIT_FLAGS)
def _predict(x, v, tl, a, b, delta0, L, gamma, dt, facc):
    """Within-step contact time of list pair (a, b); ``inf`` if none before ``dt``; records overlaps.

    Cheap necessary test first: contact within the remaining time ``h`` needs ``c + 2 b h <= 0``
    (``b = r.g < 0``, ``c = r^2 - 4``), since ``|r + g t|^2 - 4 = c + 2 b t + g^2 t^2``.
    """
    t0 = tl[a] if tl[a] > tl[b] else tl[b]
    ha = t0 - tl[a]
    hb = t0 - tl[b]
    r1 = (x[a, 0] + v[a, 0] * ha) - (x[b, 0] + v[b, 0] * hb)
    r2 = (x[a, 1] + v[a, 1] * ha) - (x[b, 1] + v[b, 1] * hb)
    r3 = (x[a, 2] + v[a, 2] * ha) - (x[b, 2] + v[b, 2] * hb)
    r1, r2, r3, k2 = min_image(r1, r2, r3, delta0 + gamma * L * t0, L)
    g1 = v[a, 0] - v[b, 0] - k2 * gamma * L
    g2 = v[a, 1] - v[b, 1]
    g3 = v[a, 2] - v[b, 2]
    c = r1 * r1 + r2 * r2 + r3 * r3 - CONTACT * CONTACT
    if c < 0.0:
        ov = CONTACT - math.sqrt(c + CONTACT * CONTACT)
        if ov > facc[1]:
            facc[1] = ov
    bb = r1 * g1 + r2 * g2 + r3 * g3
    if bb >= 0.0 or c + 2.0 * bb * (dt - t0) > 0.0:
        return np.inf
    return t0 + contact_time(r1, r2, r3, g1, g2, g3)


@njit(**JIT_FLAGS)
def drift(x, v, disp, pref, q, count, pair_i, pair_j, nbr_start, nbr, dt, delta0, L, gamma, e,
          budget, virial, facc, iacc, ht, hev, log_t, log_ij, max_events, tau_inv, t_mid, t_abs0,
          tl, mark, undo_idx, undo_val):
    """Straight-line drift of duration ``dt`` with every list-pair collision processed exactly.

    x, v, disp : positions [a], velocities [a/time], peculiar displacements [a] (N, 3), in place.
    pref, q : pair-list reference displacement and ``int (P2-P2_ref) dt`` (rebuild criterion).
    count : per-particle collision counters (stale-event test), in place.
    pair_i, pair_j, nbr_start, nbr : pair list and its CSR adjacency.
    dt : drift duration. [time]; delta0 : Lees-Edwards offset at the start. [a]
    L : box side [a]; gamma : shear rate [1/time]; e : restitution [-].
    budget : largest ``|d_i|`` for which the pair list is provably complete. [a]
    virial (3,3), facc = [energy_loss, max_overlap], iacc = [n_collisions, ..., n_logged]: accumulators.
    ht, hev : heap storage (reused); log_t, log_ij : optional collision log (size 0 = off).
    max_events : runaway guard on collisions in this drift. [-]
    tau_inv : ``1/tau_p`` (0 = no drag). [1/time]
    t_mid : time from the start of this drift to the middle of the kick-drift-kick step. [time]
    t_abs0 : absolute time of the start of this drift (for the collision log only). [time]
    tl, mark, undo_idx, undo_val : work storage, (N,), (N,), (N,), (N, 10): local times and
        touched marks (all 0 on entry and on return), the undo log of touched particles.

    Drag at a collision (second order with impulses): the half kicks give every particle the
    drag of half a step before and after its drift, but a pair colliding at time ``t_c`` of the
    step should carry the drag of ``t_c`` before and ``dt - t_c`` after the impulse. The pair's
    velocities are therefore relaxed by ``exp(-(t_c - dt/2)/tau_p)`` just before the impulse and
    by ``exp(-(dt/2 - t_c)/tau_p)`` just after (at fixed positions, like the kicks), which makes
    the velocity entering the collision rule exact to O(dt^2) instead of O(dt). Whether a pair
    collides is decided on its straight-line velocities (it is at contact and approaching); if
    the corrected rule would not leave the pair receding along those lines (grazing contacts),
    the plain rule on the drift velocities is used, so overlaps are impossible.

    Cost (per drift): one pass over the pair list at the start (:func:`_predict_start`: only
    pairs in contact before ``dt`` enter the heap), a few predictions per collision, and one pass
    over the particles at the end. Only the particles that collide change before that final
    flight of everyone to ``dt``; their state at the start is kept in the undo log (no full
    checkpoint). The pair-list check at ``dt`` is made for them before anything is written; the
    others fly the straight line whose ends the caller's ``predicted_excursion`` bounded (``d_i``
    is linear in time in free flight). On ``FLAG_STALE_LIST`` the particles are therefore
    exactly as on entry (the caller restores its accumulators and redoes the drift).

    Positions are left unwrapped (consistent continuation); returns ``(flag, ht, hev)``.
    """
    N = x.shape[0]
    flag = 0
    n = 0
    n_saved = 0
    ovmax = facc[1]
    ht, hev = heap_reserve(ht, hev, 0, pair_i.shape[0] + 64)
    for p in range(pair_i.shape[0]):
        a = pair_i[p]
        b = pair_j[p]
        t, ovmax = _predict_start(x, v, a, b, delta0, L, gamma, dt, ovmax)
        if t < dt:
            n = heap_push(ht, hev, n, t, a, b, count[a], count[b])
    facc[1] = ovmax
    kvec = np.empty(3, dtype=np.float64)
    gvec = np.empty(3, dtype=np.float64)
    vA = np.empty(3, dtype=np.float64)
    vB = np.empty(3, dtype=np.float64)
    n_events = 0
    while n > 0:
        t, a, b, ca, cb, n = heap_pop(ht, hev, n)
        if ca != count[a] or cb != count[b]:
            continue
        n_saved = _save(x, v, disp, q, a, mark, undo_idx, undo_val, n_saved)
        n_saved = _save(x, v, disp, q, b, mark, undo_idx, undo_val, n_saved)
        _advance_to(x, v, disp, pref, q, tl, a, t, gamma)
        _advance_to(x, v, disp, pref, q, tl, b, t, gamma)
        if not drift_budget_ok(disp, pref, q, a, gamma, budget) or not drift_budget_ok(disp, pref, q, b, gamma, budget):
            _restore(x, v, disp, q, tl, mark, undo_idx, undo_val, n_saved)
            flag |= FLAG_STALE_LIST
            return flag, ht, hev
        r1, r2, r3, k2 = min_image(x[a, 0] - x[b, 0], x[a, 1] - x[b, 1], x[a, 2] - x[b, 2],
                                   delta0 + gamma * L * t, L)
        dist = math.sqrt(r1 * r1 + r2 * r2 + r3 * r3)
        kvec[0] = r1 / dist
        kvec[1] = r2 / dist
        kvec[2] = r3 / dist
        shift = k2 * gamma * L
        # the pair approaches along its straight-line (drift) velocities: it must collide
        gk_drift = ((v[a, 0] - v[b, 0] - shift) * kvec[0] + (v[a, 1] - v[b, 1]) * kvec[1]
                    + (v[a, 2] - v[b, 2]) * kvec[2])
        if gk_drift >= 0.0:
            continue
        corrected = False
        if tau_inv > 0.0:
            # drag correction around the impulse (see docstring)
            pre = math.exp(-(t - t_mid) * tau_inv)
            post = 1.0 / pre
            ua = gamma * x[a, 1]
            ub = gamma * x[b, 1]
            vA[0] = ua + (v[a, 0] - ua) * pre
            vB[0] = ub + (v[b, 0] - ub) * pre
            for d in range(1, 3):
                vA[d] = v[a, d] * pre
                vB[d] = v[b, d] * pre
            gvec[0] = vA[0] - vB[0] - shift
            gvec[1] = vA[1] - vB[1]
            gvec[2] = vA[2] - vB[2]
            gk, loss = collide(vA, vB, kvec, gvec, e)
            if gk < 0.0:
                vA[0] = ua + (vA[0] - ua) * post
                vB[0] = ub + (vB[0] - ub) * post
                for d in range(1, 3):
                    vA[d] = vA[d] * post
                    vB[d] = vB[d] * post
                # accept only if the pair leaves contact on its new straight lines; otherwise
                # (grazing, rare) fall back to the plain rule on the drift velocities
                recede = ((vA[0] - vB[0] - shift) * kvec[0] + (vA[1] - vB[1]) * kvec[1]
                          + (vA[2] - vB[2]) * kvec[2])
                corrected = recede > 0.0
        if not corrected:
            for d in range(3):
                vA[d] = v[a, d]
                vB[d] = v[b, d]
            gvec[0] = vA[0] - vB[0] - shift
            gvec[1] = vA[1] - vB[1]
            gvec[2] = vA[2] - vB[2]
            gk, loss = collide(vA, vB, kvec, gvec, e)
        ov = CONTACT - dist
        if ov > facc[1]:
            facc[1] = ov
        J = 0.5 * (1.0 + e) * gk
        rr = (r1, r2, r3)
        for d in range(3):
            v[a, d] = vA[d]
            v[b, d] = vB[d]
            dpa = -J * kvec[d]
            for c in range(3):
                virial[c, d] += rr[c] * dpa
        facc[0] += loss
        iacc[0] += 1
        count[a] += 1
        count[b] += 1
        if iacc[2] < log_t.shape[0]:
            log_t[iacc[2]] = t_abs0 + t
            log_ij[iacc[2], 0] = a
            log_ij[iacc[2], 1] = b
            iacc[2] += 1
        n_events += 1
        if n_events > max_events:
            flag |= FLAG_RUNAWAY
            return flag, ht, hev
        ht, hev = heap_reserve(ht, hev, n, n + (nbr_start[a + 1] - nbr_start[a]) + (nbr_start[b + 1] - nbr_start[b]))
        for s in range(nbr_start[a], nbr_start[a + 1]):
            c = nbr[s]
            tc = _predict(x, v, tl, a, c, delta0, L, gamma, dt, facc)
            if tc < dt:
                n = heap_push(ht, hev, n, tc, a, c, count[a], count[c])
        for s in range(nbr_start[b], nbr_start[b + 1]):
            c = nbr[s]
            if c != a:
                tc = _predict(x, v, tl, b, c, delta0, L, gamma, dt, facc)
                if tc < dt:
                    n = heap_push(ht, hev, n, tc, b, c, count[b], count[c])
    # pair-list check at dt for the particles that collided; the others flew the straight
    # line whose end the caller's predicted_excursion already bounded below the budget
    worst2 = 0.0
    total2 = 0.0  # propagates a NaN, which max() may drop
    for s in range(n_saved):
        e2 = _end_excursion2(x, v, disp, pref, q, tl, undo_idx[s], dt, gamma)
        worst2 = max(worst2, e2)
        total2 += e2
    if not (worst2 <= budget * budget and total2 == total2):
        flag |= FLAG_STALE_LIST
    if flag != 0:
        _restore(x, v, disp, q, tl, mark, undo_idx, undo_val, n_saved)
        if facc[1] > OVERLAP_TOL:
            flag |= FLAG_OVERLAP
        return flag, ht, hev
    for i in range(N):
        _fly(x, v, disp, pref, q, i, dt - tl[i], gamma)
    tl[:] = 0.0
    for s in range(n_saved):
        mark[undo_idx[s]] = 0
    if facc[1] > OVERLAP_TOL:
        flag |= FLAG_OVERLAP
    return flag, ht, hev
