"""Binary collisions of smooth hard spheres and the event-driven drift inside one time step.

Collision rule (SPEC section 2, paper Eq. (2)): with ``k`` the unit vector from B to A at contact
and ``g = v_A - v_B`` (Lees-Edwards velocity shift included for image pairs),

    v_A' = v_A - (1+e)/2 (g.k) k,   v_B' = v_B + (1+e)/2 (g.k) k,   only when g.k < 0.

Momentum is conserved; the kinetic energy lost is ``(1 - e^2)/4 (g.k)^2`` (m = 1).

Drift: during the straight-line part of a kick-drift-kick step every particle flies freely;
contact times of the listed neighbour pairs are exact roots of ``|r + g t|^2 = (2a)^2`` and
shell events (:mod:`.nlist`) exact roots of ``|e_i + w_i t| = delta_shell``; both are processed
in time order from one binary heap (many per particle if they happen). Each particle keeps its
own local time; after an event only the particles involved are re-predicted, with their list
neighbours, and stale events are recognised by per-particle event counters.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS
from sheardiff.sim.box import le_offset as le_offset_at
from sheardiff.sim.box import min_image
from sheardiff.sim.nlist import relist, shell_time
from sheardiff.sim.records import FLAG_OVERLAP, FLAG_RUNAWAY

#: Contact distance ``2a``. [a]
CONTACT = 2.0
#: Largest tolerated overlap ``2a - |r|``. [a]
OVERLAP_TOL = 1e-9

#: Marker of a shell event in the heap's second particle slot.
SHELL_EVENT = -1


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
    ``int (P2 - P2_ref) dt`` (exact trapezoid, P2 is linear) for the excursion ``e_i`` (:mod:`.nlist`).
    """
    h = t - tl[i]
    if h > 0.0:
        _fly(x, v, disp, pref, q, i, h, gamma)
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
def _predict(x, v, tl, a, b, delta0, L, gamma, dt, ovmax):
    """Within-drift contact time of list pair (a, b); ``inf`` if none before ``dt``; returns
    ``(t, ovmax)`` with overlaps recorded.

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
        if ov > ovmax:
            ovmax = ov
    bb = r1 * g1 + r2 * g2 + r3 * g3
    if bb >= 0.0 or c + 2.0 * bb * (dt - t0) > 0.0:
        return np.inf, ovmax
    return t0 + contact_time(r1, r2, r3, g1, g2, g3), ovmax


@njit(inline="always", **JIT_FLAGS)
def _push_shell(p, nl, cfg, i, h, ht, hev, n):
    """Schedule particle ``i``'s shell event if it falls inside the drift; returns the heap size."""
    ts = p.tl[i] + shell_time(p.x, p.v, p.disp, nl.pref, nl.q, i, cfg.gamma, cfg.delta_shell)
    if ts < h:
        n = heap_push(ht, hev, n, ts, i, SHELL_EVENT, p.count[i], 0)
    return n


@njit(inline="always", **JIT_FLAGS)
def _push_partners(p, nl, cfg, a, skip, h, delta0, ht, hev, n, ovmax):
    """Predict particle ``a`` against every list neighbour but ``skip``; returns (heap size, ovmax)."""
    for k in range(nl.nn[a]):
        c = nl.nbr[a, k]
        if c != skip:
            tc, ovmax = _predict(p.x, p.v, p.tl, a, c, delta0, cfg.L, cfg.gamma, h, ovmax)
            if tc < h:
                n = heap_push(ht, hev, n, tc, a, c, p.count[a], p.count[c])
    return n, ovmax


@njit(**JIT_FLAGS)
def drift(p, nl, cfg, acc, log, h, t_abs0, t_mid, ht, hev, cand):
    """Straight-line drift of duration ``h`` with every collision and shell event processed exactly.

    p : particles (:class:`.records.Particles`), in place; ``p.tl`` all 0 on entry and on return.
    nl : neighbour list (:class:`.nlist.NeighbourList`), complete on entry (strain since ``t_b``
        at the end of the drift at most ``cfg.s_max``); kept complete by shell events.
    cfg : :class:`.records.KernelConfig`; acc : :class:`.records.Accumulators`, in place.
    log : :class:`.records.EventLog` (capacity 0 = off).
    h : drift duration. [time]
    t_abs0 : absolute time of the start of this drift. [time]
    t_mid : time from the start of this drift to the middle of the kick-drift-kick step. [time]
    ht, hev : heap storage (reused, grown when needed); cand : work array of N indices.

    Drag at a collision (second order with impulses): the half kicks give every particle the
    drag of half a step before and after its drift, but a pair colliding at time ``t_c`` of the
    step should carry the drag of ``t_c`` before and ``dt - t_c`` after the impulse. The pair's
    velocities are therefore relaxed by ``exp(-(t_c - dt/2)/tau_p)`` just before the impulse and
    by ``exp(-(dt/2 - t_c)/tau_p)`` just after (at fixed positions, like the kicks), which makes
    the velocity entering the collision rule exact to O(dt^2) instead of O(dt). Whether a pair
    collides is decided on its straight-line velocities (it is at contact and approaching); if
    the corrected rule would not leave the pair receding along those lines (grazing contacts),
    the plain rule on the drift velocities is used, so overlaps are impossible.

    Shell event of ``i`` (``|e_i| = delta_shell``): ``i`` is flown to the event, re-listed
    (:func:`.nlist.relist`), its counter bumped (its pending events become stale) and its
    collisions with the new neighbours and its next shell event are predicted.

    Cost: one pass over the neighbour rows at the start (only pairs in contact before ``h`` and
    shell events before ``h`` enter the heap), a few predictions per event, one pass over the
    particles at the end. Positions are left unwrapped; returns ``(flag, nl, ht, hev)``.
    """
    x = p.x
    v = p.v
    tl = p.tl
    count = p.count
    N = x.shape[0]
    L = cfg.L
    gamma = cfg.gamma
    e = cfg.e
    tau_inv = cfg.tau_inv
    delta0 = le_offset_at(gamma * t_abs0, L)
    s0 = gamma * (t_abs0 - nl.t_b[0])
    flag = 0
    n = 0
    ovmax = acc.max_overlap[0]
    n_pairs = 0
    for i in range(N):
        n_pairs += nl.nn[i]
    ht, hev = heap_reserve(ht, hev, 0, n_pairs // 2 + N + 64)
    for a in range(N):
        for k in range(nl.nn[a]):
            b = nl.nbr[a, k]
            if b > a:
                t, ovmax = _predict_start(x, v, a, b, delta0, L, gamma, h, ovmax)
                if t < h:
                    n = heap_push(ht, hev, n, t, a, b, count[a], count[b])
        n = _push_shell(p, nl, cfg, a, h, ht, hev, n)
    kvec = np.empty(3, dtype=np.float64)
    gvec = np.empty(3, dtype=np.float64)
    vA = np.empty(3, dtype=np.float64)
    vB = np.empty(3, dtype=np.float64)
    n_events = 0
    max_events = cfg.max_events_per_particle * N
    while n > 0:
        t, a, b, ca, cb, n = heap_pop(ht, hev, n)
        if b == SHELL_EVENT:
            if ca != count[a]:
                continue
            _advance_to(x, v, p.disp, nl.pref, nl.q, tl, a, t, gamma)
            nl, n_over = relist(nl, x, p.disp, a, s0 + gamma * t, L, cfg.radius, cfg.n_cells, cand)
            acc.n_overflows[0] += n_over
            acc.n_shell[0] += 1
            count[a] += 1
            ht, hev = heap_reserve(ht, hev, n, n + nl.nn[a] + 1)
            n, ovmax = _push_partners(p, nl, cfg, a, -1, h, delta0, ht, hev, n, ovmax)
            n = _push_shell(p, nl, cfg, a, h, ht, hev, n)
            n_events += 1
            if n_events > 2 * max_events:
                flag |= FLAG_RUNAWAY
                break
            continue
        if ca != count[a] or cb != count[b]:
            continue
        _advance_to(x, v, p.disp, nl.pref, nl.q, tl, a, t, gamma)
        _advance_to(x, v, p.disp, nl.pref, nl.q, tl, b, t, gamma)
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
        if ov > ovmax:
            ovmax = ov
        J = 0.5 * (1.0 + e) * gk
        rr = (r1, r2, r3)
        for d in range(3):
            v[a, d] = vA[d]
            v[b, d] = vB[d]
            dpa = -J * kvec[d]
            for c in range(3):
                acc.virial[c, d] += rr[c] * dpa
        acc.energy_loss[0] += loss
        acc.n_collisions[0] += 1
        count[a] += 1
        count[b] += 1
        m = log.n[0]
        if m < log.t.shape[0]:
            log.t[m] = t_abs0 + t
            log.ij[m, 0] = p.perm[a]
            log.ij[m, 1] = p.perm[b]
            log.n[0] = m + 1
        n_events += 1
        if n_events > max_events:
            flag |= FLAG_RUNAWAY
            break
        ht, hev = heap_reserve(ht, hev, n, n + nl.nn[a] + nl.nn[b] + 2)
        n, ovmax = _push_partners(p, nl, cfg, a, -1, h, delta0, ht, hev, n, ovmax)
        n, ovmax = _push_partners(p, nl, cfg, b, a, h, delta0, ht, hev, n, ovmax)
        n = _push_shell(p, nl, cfg, a, h, ht, hev, n)
        n = _push_shell(p, nl, cfg, b, h, ht, hev, n)
    for i in range(N):
        _fly(x, v, p.disp, nl.pref, nl.q, i, h - tl[i], gamma)
    tl[:] = 0.0
    acc.max_overlap[0] = ovmax
    if ovmax > OVERLAP_TOL:
        flag |= FLAG_OVERLAP
    return flag, nl, ht, hev
