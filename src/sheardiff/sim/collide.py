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
from typing import NamedTuple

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

#: Partner markers in the calendar: a shell event, no event in this drift.
SHELL_EVENT = -1
NO_EVENT = -2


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


# ---------------------------------------------------------------- event calendar
class Calendar(NamedTuple):
    """One pending event per particle in an indexed binary min-heap (no stale entries).

    t : time of particle i's earliest predicted event in the drift (``inf`` = none), (N,). [time]
    partner : the other particle, or :data:`SHELL_EVENT` / :data:`NO_EVENT`, (N,). [-]
    pcount : the partner's event counter when the event was predicted (stale test), (N,). [-]
    heap : particle ids in heap order by ``t``, (N,); pos : position of each particle in it, (N,). [-]
    """

    t: np.ndarray
    partner: np.ndarray
    pcount: np.ndarray
    heap: np.ndarray
    pos: np.ndarray


@njit(**JIT_FLAGS)
def new_calendar(N):
    """Calendar storage for ``N`` particles (filled by :func:`drift`)."""
    return Calendar(np.full(N, np.inf), np.full(N, NO_EVENT, dtype=np.int64), np.zeros(N, dtype=np.int64),
                    np.arange(N), np.arange(N))


@njit(inline="always", **JIT_FLAGS)
def _sift_up(ct, heap, pos, k):
    i = heap[k]
    ti = ct[i]
    while k > 0:
        up = (k - 1) >> 1
        j = heap[up]
        if ct[j] <= ti:
            break
        heap[k] = j
        pos[j] = k
        k = up
    heap[k] = i
    pos[i] = k


@njit(inline="always", **JIT_FLAGS)
def _sift_down(ct, heap, pos, k):
    n = heap.shape[0]
    i = heap[k]
    ti = ct[i]
    while True:
        c = 2 * k + 1
        if c >= n:
            break
        if c + 1 < n and ct[heap[c + 1]] < ct[heap[c]]:
            c += 1
        j = heap[c]
        if ct[j] >= ti:
            break
        heap[k] = j
        pos[j] = k
        k = c
    heap[k] = i
    pos[i] = k


@njit(inline="always", **JIT_FLAGS)
def calendar_update(ct, heap, pos, i):
    """Restore the heap order after ``ct[i]`` (the calendar's ``t``) changed. O(log N)."""
    k = pos[i]
    if k > 0 and ct[heap[(k - 1) >> 1]] > ct[i]:
        _sift_up(ct, heap, pos, k)
    else:
        _sift_down(ct, heap, pos, k)


@njit(**JIT_FLAGS)
def calendar_heapify(ct, heap, pos):
    """Build the heap over all particles from the times ``ct`` (Floyd, O(N))."""
    n = heap.shape[0]
    for k in range(n):
        heap[k] = k
        pos[k] = k
    for k in range(n // 2 - 1, -1, -1):
        _sift_down(ct, heap, pos, k)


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
def _schedule(x, v, tl, disp, pref, q, nbr, nn, count, ct, partner, pcount, heap, pos, a, skip, h, delta0,
              L, gamma, delta_shell, ovmax):
    """Predict particle ``a``'s earliest event in the drift (collision with a list neighbour other
    than ``skip``, or its shell event) into the calendar (``ct, partner, pcount``) and restore the
    heap order; returns ``ovmax``. (Arrays, not records: see :mod:`.nlist` on reference counts.)"""
    best = tl[a] + shell_time(x, v, disp, pref, q, a, gamma, delta_shell)
    who = SHELL_EVENT
    for k in range(nn[a]):
        c = nbr[a, k]
        if c == skip:
            continue
        tc, ovmax = _predict(x, v, tl, a, c, delta0, L, gamma, h, ovmax)
        if tc < best:
            best = tc
            who = c
    if best < h:
        ct[a] = best
        partner[a] = who
        pcount[a] = count[who] if who >= 0 else 0
    else:
        ct[a] = np.inf
        partner[a] = NO_EVENT
    calendar_update(ct, heap, pos, a)
    return ovmax


@njit(**JIT_FLAGS)
def drift(p, nl, cfg, acc, log, h, t_abs0, t_mid, cal, cand):
    """Straight-line drift of duration ``h`` with every collision and shell event processed exactly.

    p : particles (:class:`.records.Particles`), in place; ``p.tl`` all 0 on entry and on return.
    nl : neighbour list (:class:`.nlist.NeighbourList`), complete on entry (strain since ``t_b``
        at the end of the drift at most ``cfg.s_max``); kept complete by shell events.
    cfg : :class:`.records.KernelConfig`; acc : :class:`.records.Accumulators`, in place.
    log : :class:`.records.EventLog` (capacity 0 = off).
    h : drift duration. [time]
    t_abs0 : absolute time of the start of this drift. [time]
    t_mid : time from the start of this drift to the middle of the kick-drift-kick step. [time]
    cal : :class:`Calendar` storage (overwritten); cand : work array of N indices.

    Calendar: every particle holds its earliest predicted event (collision with a list neighbour
    or shell event) in an indexed heap; the earliest of all is processed. An event whose partner
    has changed since the prediction (counter test) only makes its owner re-predict. After a
    collision both partners re-predict, after a shell event the re-listed particle; since every
    particle's entry is never later than its true next event, none is missed.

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
    (:func:`.nlist.relist`), its counter bumped and its next event predicted.

    Cost: one pass over the neighbour rows at the start (every pair once), one re-prediction
    (a pass over one row) and O(log N) heap work per event, one pass over the particles at the
    end. Positions are left unwrapped; returns ``(flag, nl)``.
    """
    # records unpacked once (every use of a record field in compiled code is an atomic
    # reference-count update; see .nlist)
    x = p.x
    v = p.v
    tl = p.tl
    disp = p.disp
    count = p.count
    perm = p.perm
    pref = nl.pref
    q = nl.q
    nbr = nl.nbr
    nn = nl.nn
    ct = cal.t
    partner = cal.partner
    pcount = cal.pcount
    heap = cal.heap
    pos = cal.pos
    virial = acc.virial
    energy_loss = acc.energy_loss
    n_collisions = acc.n_collisions
    log_t = log.t
    log_ij = log.ij
    log_n = log.n
    N = x.shape[0]
    L = cfg.L
    gamma = cfg.gamma
    e = cfg.e
    tau_inv = cfg.tau_inv
    delta_shell = cfg.delta_shell
    radius = cfg.radius
    n_cells = cfg.n_cells
    delta0 = le_offset_at(gamma * t_abs0, L)
    s0 = gamma * (t_abs0 - nl.t_b[0])
    flag = 0
    ovmax = acc.max_overlap[0]
    for a in range(N):
        ct[a] = shell_time(x, v, disp, pref, q, a, gamma, delta_shell)
        partner[a] = SHELL_EVENT
    for a in range(N):
        for k in range(nn[a]):
            b = nbr[a, k]
            if b > a:
                t, ovmax = _predict_start(x, v, a, b, delta0, L, gamma, h, ovmax)
                if t < ct[a]:
                    ct[a] = t
                    partner[a] = b
                if t < ct[b]:
                    ct[b] = t
                    partner[b] = a
    for a in range(N):
        if ct[a] < h:
            b = partner[a]
            pcount[a] = count[b] if b >= 0 else 0
        else:
            ct[a] = np.inf
            partner[a] = NO_EVENT
    calendar_heapify(ct, heap, pos)
    kvec = np.empty(3, dtype=np.float64)
    gvec = np.empty(3, dtype=np.float64)
    vA = np.empty(3, dtype=np.float64)
    vB = np.empty(3, dtype=np.float64)
    n_events = 0
    max_events = cfg.max_events_per_particle * N
    while True:
        a = heap[0]
        t = ct[a]
        if not t < h:
            break
        b = partner[a]
        if b == SHELL_EVENT:
            _advance_to(x, v, disp, pref, q, tl, a, t, gamma)
            nl, n_over = relist(nl, x, disp, a, s0 + gamma * t, L, radius, n_cells, cand)
            nbr = nl.nbr  # (a new array if the list grew)
            acc.n_overflows[0] += n_over
            acc.n_shell[0] += 1
            count[a] += 1
            ovmax = _schedule(x, v, tl, disp, pref, q, nbr, nn, count, ct, partner, pcount, heap, pos, a, -1, h, delta0,
                              L, gamma, delta_shell, ovmax)
            n_events += 1
            if n_events > 2 * max_events:
                flag |= FLAG_RUNAWAY
                break
            continue
        if pcount[a] != count[b]:  # the partner changed since the prediction
            ovmax = _schedule(x, v, tl, disp, pref, q, nbr, nn, count, ct, partner, pcount, heap, pos, a, -1, h, delta0,
                              L, gamma, delta_shell, ovmax)
            continue
        _advance_to(x, v, disp, pref, q, tl, a, t, gamma)
        _advance_to(x, v, disp, pref, q, tl, b, t, gamma)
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
        if gk_drift >= 0.0:  # (roundoff at a grazing contact) no impulse; a looks past b
            ovmax = _schedule(x, v, tl, disp, pref, q, nbr, nn, count, ct, partner, pcount, heap, pos, a, b, h, delta0,
                              L, gamma, delta_shell, ovmax)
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
                virial[c, d] += rr[c] * dpa
        energy_loss[0] += loss
        n_collisions[0] += 1
        count[a] += 1
        count[b] += 1
        m = log_n[0]
        if m < log_t.shape[0]:
            log_t[m] = t_abs0 + t
            log_ij[m, 0] = perm[a]
            log_ij[m, 1] = perm[b]
            log_n[0] = m + 1
        n_events += 1
        if n_events > max_events:
            flag |= FLAG_RUNAWAY
            break
        ovmax = _schedule(x, v, tl, disp, pref, q, nbr, nn, count, ct, partner, pcount, heap, pos, a, -1, h, delta0,
                              L, gamma, delta_shell, ovmax)
        ovmax = _schedule(x, v, tl, disp, pref, q, nbr, nn, count, ct, partner, pcount, heap, pos, b, -1, h, delta0,
                              L, gamma, delta_shell, ovmax)
    for i in range(N):
        _fly(x, v, disp, pref, q, i, h - tl[i], gamma)
    tl[:] = 0.0
    acc.max_overlap[0] = ovmax
    if ovmax > OVERLAP_TOL:
        flag |= FLAG_OVERLAP
    return flag, nl
