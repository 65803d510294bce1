"""Binary collisions of smooth hard spheres and the event-driven drift inside one time step.

Collision rule (docs/theory.md, section 2): with ``k`` the unit vector from B to A at contact
and ``g = v_A - v_B`` (Lees-Edwards velocity shift included for image pairs),

    v_A' = v_A - (1+e)/2 (g.k) k,   v_B' = v_B + (1+e)/2 (g.k) k,   only when g.k < 0.

Momentum is conserved; the kinetic energy lost is ``(1 - e^2)/4 (g.k)^2`` (m = 1).

TC model (Luding & McNamara, Granular Matter 1, 113 (1998); docs/theory.md, "Inelastic collapse
and the TC model"): every particle keeps the time of its latest collision; a collision at time
``t`` of a pair one of whose particles collided after ``t - t_c`` is elastic (``e = 1``), so a
group of particles colliding ever faster (the inelastic collapse) stops dissipating and the
number of collisions per unit time stays finite. ``t_c = 0`` is the plain rule, bit for bit.

Drift: during the straight-line part of a kick-drift-kick step every particle flies freely;
contact times of the listed neighbour pairs are exact roots of ``|r + g t|^2 = (2a)^2`` and
shell events (:mod:`.nlist`) exact roots of ``|e_i + w_i t| = delta_shell``; both are processed
in time order from one 4-ary heap (many per particle if they happen). Each particle keeps its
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
from sheardiff.sim import flight as _flight
from sheardiff.sim.prefetch import prefetch_row
from sheardiff.sim.nlist import (LIST_OK, attach, capacity_needed, excursion_of, grow, list_strain_of, relist_into,
                                  shell_root)
from sheardiff.sim.records import FLAG_OVERLAP, FLAG_RUNAWAY

#: Contact distance ``2a`` (one value for straight lines and exact flights). [a]
CONTACT = _flight.CONTACT
#: Largest tolerated overlap ``2a - |r|``. [a]
OVERLAP_TOL = 1e-9
#: Exact flights under drag: a pair event farther than this from contact is a re-check, not a
#: collision (a contact search that ran out of advances, :func:`.flight.contact_search`). [a]
RECHECK_GAP = 1e3 * _flight.GAP_TOL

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
    return _flight.line_time(c, b, g1 * g1 + g2 * g2 + g3 * g3)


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


@njit(inline="always", **JIT_FLAGS)
def tc_restitution(e, t, last_a, last_b, tc_time):
    """Restitution of a collision at time ``t`` under the TC model. [-]

    e : restitution coefficient of the material. [-]
    t : time of the collision. [time]
    last_a, last_b : times of the partners' previous collisions (``-inf`` = none). [time]
    tc_time : contact duration ``t_c >= 0`` (0 = plain rule). [time]

    Returns ``1`` if ``t - last_a < t_c`` or ``t - last_b < t_c`` (either partner collided less
    than ``t_c`` ago), else ``e``.
    """
    if t - last_a < tc_time or t - last_b < tc_time:
        return 1.0
    return e


@njit(inline="always", **JIT_FLAGS)
def is_encounter(last_a, last_b, id_a, id_b):
    """Whether a collision of ``A`` and ``B`` is an *encounter*: not a repeat of a pair whose two
    particles' latest collisions were with each other (``last_a == id_b and last_b == id_a``). [-]

    Repeats are the chattering of a pair held together (in the compressional quadrant of the
    shear, docs/theory.md "Exact flights"), whose count depends on how finely the integrator
    resolves it; the encounters do not.

    last_a, last_b : original indices of the latest partners of A and B (-1 = none). [-]
    id_a, id_b : original indices of A and B. [-]
    """
    return not (last_a == id_b and last_b == id_a)


# ---------------------------------------------------------------- event calendar
class Calendar(NamedTuple):
    """One pending event per particle; the particles that have one inside the drift form an
    indexed 4-ary min-heap (no stale entries; the others are not in it, ``pos = -1``).

    t : time of particle i's earliest predicted event in the drift (``inf`` = none), (N,). [time]
    partner : the other particle, or :data:`SHELL_EVENT` / :data:`NO_EVENT`, (N,). [-]
    pcount : the partner's event counter when the event was predicted (stale test), (N,). [-]
    heap : particle ids in heap order by ``t`` (the first n_heap entries; the children of slot
        ``k`` are ``4k+1 .. 4k+4``), (N,);
    key : their times, ``key[k] = t[heap[k]]``, (N,): a sift compares the four children in one
        cache line instead of loading ``t`` of each child id (``benchmarks/README.md``, 0.6.3). [time]
    pos : position of each particle in it or -1, (N,). [-]
    """

    t: np.ndarray
    partner: np.ndarray
    pcount: np.ndarray
    heap: np.ndarray
    key: np.ndarray
    pos: np.ndarray


@njit(**JIT_FLAGS)
def new_calendar(N):
    """Calendar storage for ``N`` particles (filled by :func:`drift`)."""
    return Calendar(np.full(N, np.inf), np.full(N, NO_EVENT, dtype=np.int64), np.zeros(N, dtype=np.int64),
                    np.arange(N), np.full(N, np.inf), np.arange(N))


@njit(**JIT_FLAGS)
def calendar_heapify(ct, heap, key, pos, n):
    """Order the particles ``heap[:n]`` (their ``pos`` set) into a 4-ary heap by ``ct`` (Floyd,
    O(n)), with ``key[k] = ct[heap[k]]`` (:class:`Calendar`).

    The sift-down is written out here, as the heap updates are in :func:`drift`: a helper taking
    the arrays would pay their reference counts at every call (see :func:`.box.wrap_point`)."""
    for k in range(n):
        key[k] = ct[heap[k]]
    for k0 in range((n - 2) // 4, -1, -1):
        i = heap[k0]
        ti = key[k0]
        k = k0
        while True:  # the smallest child moves up into the hole (the first of equal ones)
            c = 4 * k + 1
            if c >= n:
                break
            c_end = c + 4 if c + 4 <= n else n
            c_min = c
            tb = key[c]
            for cc in range(c + 1, c_end):
                if key[cc] < tb:
                    tb = key[cc]
                    c_min = cc
            if tb >= ti:
                break
            j = heap[c_min]
            heap[k] = j
            key[k] = tb
            pos[j] = k
            k = c_min
        heap[k] = i
        key[k] = ti
        pos[i] = k


# ---------------------------------------------------------------- drift with events
@njit(inline="always", **JIT_FLAGS)
def _flight_of(x1, x2, x3, v1, v2, v3, P1, P2, P3, R2, q, h, gamma, drag, tau_p, tau_inv):
    """One particle's flight by ``h >= 0``: straight (:func:`_straight`), or with ``drag`` the exact
    flight under drag in shear (:func:`.flight.fly_point`); returns the new ``(x, v, P, q)``
    (scalars in and out: the engine's hot loops load and store the rows themselves, see
    :func:`.box.wrap_point`)."""
    if drag:
        return _flight.fly_point(x1, x2, x3, v1, v2, v3, P1, P2, P3, R2, q, h, gamma, tau_p, tau_inv)
    x1, x2, x3, P1, P2, P3, q = _straight(x1, x2, x3, v1, v2, v3, P1, P2, P3, R2, q, h, gamma)
    return x1, x2, x3, v1, v2, v3, P1, P2, P3, q


@njit(inline="always", **JIT_FLAGS)
def _shell_event_time(x2, v1, v2, v3, P1, P2, P3, R1, R2, R3, q, gamma, delta_shell, drag, S, tau_inv):
    """Time from a particle's local time to its shell event (its row's values, as
    :func:`.nlist.excursion_of` takes them): the exact root in straight flight
    (:func:`.nlist.shell_root`; ``inf`` when a bound shows that none falls within ``S``), a
    never-late time within ``S`` in exact flight under drag (:func:`.flight.shell_time`). [time]"""
    e1, e2, e3, w1, w2, w3 = excursion_of(x2, v1, v2, v3, P1, P2, P3, R1, R2, R3, q, gamma)
    if not drag:
        # no event within S when |e + w t|^2 <= e^2 + 2 |e.w| S + w^2 S^2 stays inside the shell
        # (then the root, a square root and a division, is not needed: any time >= S means none)
        ee = e1 * e1 + e2 * e2 + e3 * e3
        ew = abs(e1 * w1 + e2 * w2 + e3 * w3)
        ww = w1 * w1 + w2 * w2 + w3 * w3
        if ee + (2.0 * ew + ww * S) * S < delta_shell * delta_shell:
            return np.inf
        return shell_root(e1, e2, e3, w1, w2, w3, delta_shell)
    return _flight.shell_time(e1, e2, e3, w1, w2, w3, v1 - gamma * x2, v2, v3, delta_shell, S, gamma, tau_inv)


@njit(inline="always", **JIT_FLAGS)
def _straight(x1, x2, x3, v1, v2, v3, P1, P2, P3, R2, q, h, gamma):
    """Straight flight by ``h >= 0``; returns the new ``(x, P, q)`` (``h = 0`` adds exact zeros).

    ``int C1 dt = v1 dtau - gamma x2_mid dtau`` over a straight segment; ``q`` accumulates
    ``int (P2 - P2_ref) dt`` (exact trapezoid, P2 is linear) for the excursion ``e_i`` (:mod:`.nlist`).
    """
    x2mid = x2 + 0.5 * v2 * h
    dp2_before = P2 - R2
    P1 += (v1 - gamma * x2mid) * h
    P2 += v2 * h
    P3 += v3 * h
    q += 0.5 * (dp2_before + P2 - R2) * h
    return x1 + v1 * h, x2 + v2 * h, x3 + v3 * h, P1, P2, P3, q


@njit(inline="always", **JIT_FLAGS)
def pair_event(r1, r2, r3, g1, g2, g3, h_left):
    """``(tau, overlap)`` of a pair at separation ``r`` (minimum image) and relative velocity ``g``
    (same image): time to contact if it falls within ``h_left`` (else ``inf``), and the overlap
    ``2a - |r|`` (0 when apart). [time, a]

    Cheap necessary test first: contact within ``h_left`` needs ``c + 2 b h_left <= 0``
    (``b = r.g < 0``, ``c = r^2 - 4``), since ``|r + g t|^2 - 4 = c + 2 b t + g^2 t^2``.
    """
    c = r1 * r1 + r2 * r2 + r3 * r3 - CONTACT * CONTACT
    ov = 0.0
    if c < 0.0:
        ov = CONTACT - math.sqrt(c + CONTACT * CONTACT)
    bb = r1 * g1 + r2 * g2 + r3 * g3
    if bb >= 0.0 or c + 2.0 * bb * h_left > 0.0:
        return np.inf, ov
    return contact_time(r1, r2, r3, g1, g2, g3), ov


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

    Restitution: ``cfg.e``, or 1 under the TC model (:func:`tc_restitution` with ``cfg.tc_time``
    and the partners' ``p.last_collision``, which every collision sets to its time); collisions
    of an inelastic run made elastic are counted in ``acc.n_tc_elastic``.

    Shell event of ``i`` (``|e_i| = delta_shell``): ``i`` is flown to the event, re-listed
    (:func:`.nlist.relist`), its counter bumped and its next event predicted.

    Cost: one pass over the neighbour rows at the start (every pair once), one re-prediction
    (a pass over one row) and O(log N) heap work per event, one pass over the particles at the
    end. While an event is processed, the rows of the particle of the likely next event (the
    earliest child of the calendar's root) are prefetched (:mod:`.prefetch`). Positions are left
    unwrapped; returns ``(flag, nl)``.
    """
    # records unpacked once (every use of a record field in compiled code is an atomic
    # reference-count update; see .nlist)
    x = p.x
    v = p.v
    tl = p.tl
    disp = p.disp
    count = p.count
    collisions = p.collisions
    last_collision = p.last_collision
    last_partner = p.last_partner
    n_encounters = acc.n_encounters
    perm = p.perm
    pref = nl.pref
    q = nl.q
    nbr = nl.nbr
    nn = nl.nn
    ct = cal.t
    partner = cal.partner
    pcount = cal.pcount
    heap = cal.heap
    hkey = cal.key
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
    drag = cfg.exact_drag and tau_inv > 0.0  # exact flights under drag (else straight lines + kicks)
    tau_p = 1.0 / tau_inv if drag else np.inf
    tc_time = cfg.tc_time
    n_tc_elastic = acc.n_tc_elastic
    delta_shell = cfg.delta_shell
    radius = nl.radius[0]  # the list's own cells and horizon (engine._global_rebuild)
    n_cells = nl.n_cells[0]
    reach = cfg.reach
    list_strain = list_strain_of(nl.horizon[0], gamma)
    delta0 = le_offset_at(gamma * t_abs0, L)
    s0 = gamma * (t_abs0 - nl.t_b[0])
    flag = 0
    ovmax = acc.max_overlap[0]
    shiftL = gamma * L
    for a in range(N):
        ct[a] = _shell_event_time(x[a, 1], v[a, 0], v[a, 1], v[a, 2], disp[a, 0], disp[a, 1], disp[a, 2],
                                  pref[a, 0], pref[a, 1], pref[a, 2], q[a], gamma, delta_shell, drag, h, tau_inv)
        partner[a] = SHELL_EVENT
    for a in range(N):
        xa0 = x[a, 0]
        xa1 = x[a, 1]
        xa2 = x[a, 2]
        va0 = v[a, 0]
        va1 = v[a, 1]
        va2 = v[a, 2]
        for k in range(nn[a]):
            b = nbr[a, k]
            if b > a:
                r1, r2, r3, k2 = min_image(xa0 - x[b, 0], xa1 - x[b, 1], xa2 - x[b, 2], delta0, L)
                if drag:
                    # only a contact before one of the two current bests matters (cheaper searches)
                    win = ct[a] if ct[a] > ct[b] else ct[b]
                    t, ov = _flight.pair_contact(r1, r2, r3, va0 - v[b, 0] - k2 * shiftL, va1 - v[b, 1],
                                                      va2 - v[b, 2], win if win < h else h, gamma, tau_p, tau_inv)
                else:
                    win = ct[a] if ct[a] > ct[b] else ct[b]
                    t, ov = pair_event(r1, r2, r3, va0 - v[b, 0] - k2 * shiftL, va1 - v[b, 1], va2 - v[b, 2],
                                       win if win < h else h)
                if ov > ovmax:
                    ovmax = ov
                if t < ct[a]:
                    ct[a] = t
                    partner[a] = b
                if t < ct[b]:
                    ct[b] = t
                    partner[b] = a
    n_heap = np.int64(0)  # the heap holds only the particles with an event in this drift (an int64
    # from the start: a literal 0 made numba compile calendar_heapify for Literal[int](0) as well)
    for a in range(N):
        if ct[a] < h:
            b = partner[a]
            pcount[a] = count[b] if b >= 0 else 0
            heap[n_heap] = a
            pos[a] = n_heap
            n_heap += 1
        else:
            ct[a] = np.inf
            partner[a] = NO_EVENT
            pos[a] = -1
    calendar_heapify(ct, heap, hkey, pos, n_heap)
    n_events = 0
    max_events = cfg.max_events_per_particle * N
    yhat = nl.yhat
    cell_of = nl.cell_of
    head = nl.head
    nxt = nl.nxt
    prv = nl.prv
    n_relist = nl.n_relist
    delta_b = nl.delta_b[0]
    n_shell = acc.n_shell
    resume = -1  # a particle whose shell event waits for its row to be entered after a growth
    while True:  # outer loop: runs again only after the neighbour list had to grow
        nbr = nl.nbr
        m_lb = nbr.shape[1] if drag else 0  # exact flights: contact lower bounds of one row, and whose
        lb_t = np.empty(m_lb)
        lb_k = np.empty(m_lb, dtype=np.int64)
        grown = -1
        grown_m = 0
        while True:
            # the particles to re-predict after this event (u1 = -1: only u0), and a pair to skip
            u1 = -1
            skip = -1
            if resume >= 0:
                u0 = resume
                resume = -1
            else:
                if n_heap == 0:
                    break
                a = heap[0]
                t = ct[a]
                if not t < h:
                    break
                b = partner[a]
                u0 = a
                if n_heap > 1:
                    # the likely next event is the earliest child of the root: its particle's rows
                    # start loading now, under this event's work (.prefetch; no value changes)
                    k_end = 5 if n_heap > 5 else n_heap
                    k_next = 1
                    t_next = hkey[1]
                    for kc in range(2, k_end):
                        if hkey[kc] < t_next:
                            t_next = hkey[kc]
                            k_next = kc
                    nx = heap[k_next]
                    prefetch_row(x, nx)
                    prefetch_row(v, nx)
                    prefetch_row(tl, nx)
                    prefetch_row(disp, nx)
                    prefetch_row(pref, nx)
                    prefetch_row(q, nx)
                    prefetch_row(count, nx)
                    prefetch_row(partner, nx)
                    prefetch_row(pcount, nx)
                    prefetch_row(pos, nx)
                    prefetch_row(nn, nx)
                    prefetch_row(nbr, nx)
                    prefetch_row(ct, nx)
                if b == SHELL_EVENT:
                    hf = t - tl[a]
                    if hf > 0.0:
                        (x[a, 0], x[a, 1], x[a, 2], v[a, 0], v[a, 1], v[a, 2], disp[a, 0], disp[a, 1], disp[a, 2],
                         q[a]) = _flight_of(x[a, 0], x[a, 1], x[a, 2], v[a, 0], v[a, 1], v[a, 2], disp[a, 0], disp[a, 1],
                                            disp[a, 2], pref[a, 1], q[a], hf, gamma, drag, tau_p, tau_inv)
                        tl[a] = t
                    count[a] += 1
                    n_shell[0] += 1
                    n_events += 1
                    if n_events > 2 * max_events:
                        flag |= FLAG_RUNAWAY
                        break
                    m = relist_into(yhat, pref, q, nbr, nn, cell_of, head, nxt, prv, n_relist, delta_b, x, disp,
                                    a, s0 + gamma * t, L, radius, n_cells, cand, reach, list_strain)
                    if m < 0:  # the rows are full: grow the list outside this loop, then go on
                        grown = a
                        grown_m = -m - 1
                        break
                elif pcount[a] == count[b]:  # (else the partner changed since the prediction: re-predict a)
                    # both flown to the event (the rows loaded and stored here: see _flight_of)
                    hf = t - tl[a]
                    if hf > 0.0:
                        (x[a, 0], x[a, 1], x[a, 2], v[a, 0], v[a, 1], v[a, 2], disp[a, 0], disp[a, 1], disp[a, 2],
                         q[a]) = _flight_of(x[a, 0], x[a, 1], x[a, 2], v[a, 0], v[a, 1], v[a, 2], disp[a, 0], disp[a, 1],
                                            disp[a, 2], pref[a, 1], q[a], hf, gamma, drag, tau_p, tau_inv)
                        tl[a] = t
                    hf = t - tl[b]
                    if hf > 0.0:
                        (x[b, 0], x[b, 1], x[b, 2], v[b, 0], v[b, 1], v[b, 2], disp[b, 0], disp[b, 1], disp[b, 2],
                         q[b]) = _flight_of(x[b, 0], x[b, 1], x[b, 2], v[b, 0], v[b, 1], v[b, 2], disp[b, 0], disp[b, 1],
                                            disp[b, 2], pref[b, 1], q[b], hf, gamma, drag, tau_p, tau_inv)
                        tl[b] = t
                    r1, r2, r3, k2 = min_image(x[a, 0] - x[b, 0], x[a, 1] - x[b, 1], x[a, 2] - x[b, 2],
                                               delta0 + shiftL * t, L)
                    dist = math.sqrt(r1 * r1 + r2 * r2 + r3 * r3)
                    k0 = r1 / dist
                    k1 = r2 / dist
                    kz = r3 / dist
                    shift = k2 * shiftL
                    va0 = v[a, 0]
                    va1 = v[a, 1]
                    va2 = v[a, 2]
                    vb0 = v[b, 0]
                    vb1 = v[b, 1]
                    vb2 = v[b, 2]
                    # the pair approaches along its straight-line (drift) velocities: it must collide
                    gk_drift = (va0 - vb0 - shift) * k0 + (va1 - vb1) * k1 + (va2 - vb2) * kz
                    if drag and dist > CONTACT + RECHECK_GAP:
                        # a contact search that ran out of advances (a graze): a re-predicts from here
                        n_events += 1
                        if n_events > 2 * max_events:
                            flag |= FLAG_RUNAWAY
                            break
                    elif gk_drift >= 0.0:  # (roundoff at a grazing contact) no impulse; a looks past b
                        skip = b
                    else:
                        # the TC model: elastic if either partner collided less than tc_time ago
                        t_now = t_abs0 + t
                        e_c = e
                        if tc_time > 0.0 and e < 1.0:
                            e_c = tc_restitution(e, t_now, last_collision[a], last_collision[b], tc_time)
                            if e_c != e:
                                n_tc_elastic[0] += 1
                        last_collision[a] = t_now
                        last_collision[b] = t_now
                        corrected = False
                        if tau_inv > 0.0 and not drag:
                            # drag correction around the impulse (see docstring)
                            pre = math.exp(-(t - t_mid) * tau_inv)
                            post = 1.0 / pre
                            ua = gamma * x[a, 1]
                            ub = gamma * x[b, 1]
                            pa0 = ua + (va0 - ua) * pre
                            pb0 = ub + (vb0 - ub) * pre
                            gk = (pa0 - pb0 - shift) * k0 + (va1 * pre - vb1 * pre) * k1 + (va2 * pre - vb2 * pre) * kz
                            if gk < 0.0:
                                J = 0.5 * (1.0 + e_c) * gk
                                na0 = ua + (pa0 - J * k0 - ua) * post
                                nb0 = ub + (pb0 + J * k0 - ub) * post
                                na1 = (va1 * pre - J * k1) * post
                                nb1 = (vb1 * pre + J * k1) * post
                                na2 = (va2 * pre - J * kz) * post
                                nb2 = (vb2 * pre + J * kz) * post
                                # accept only if the pair leaves contact on its new straight lines; otherwise
                                # (grazing, rare) fall back to the plain rule on the drift velocities
                                recede = (na0 - nb0 - shift) * k0 + (na1 - nb1) * k1 + (na2 - nb2) * kz
                                corrected = recede > 0.0
                        if not corrected:
                            gk = gk_drift
                            J = 0.5 * (1.0 + e_c) * gk
                            na0 = va0 - J * k0
                            nb0 = vb0 + J * k0
                            na1 = va1 - J * k1
                            nb1 = vb1 + J * k1
                            na2 = va2 - J * kz
                            nb2 = vb2 + J * kz
                        loss = 0.25 * (1.0 - e_c * e_c) * gk * gk
                        ov = CONTACT - dist
                        if ov > ovmax:
                            ovmax = ov
                        v[a, 0] = na0
                        v[a, 1] = na1
                        v[a, 2] = na2
                        v[b, 0] = nb0
                        v[b, 1] = nb1
                        v[b, 2] = nb2
                        # virial r_AB,i dp_A,j with dp_A = -J k
                        for c in range(3):
                            rc = r1 if c == 0 else (r2 if c == 1 else r3)
                            virial[c, 0] -= rc * J * k0
                            virial[c, 1] -= rc * J * k1
                            virial[c, 2] -= rc * J * kz
                        energy_loss[0] += loss
                        n_collisions[0] += 1
                        ida = perm[a]
                        idb = perm[b]
                        if is_encounter(last_partner[a], last_partner[b], ida, idb):
                            n_encounters[0] += 1
                        last_partner[a] = idb
                        last_partner[b] = ida
                        count[a] += 1
                        count[b] += 1
                        collisions[a] += 1
                        collisions[b] += 1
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
                        u1 = b
            # re-predict u0 (and u1): each one's earliest event in the drift (a collision with a
            # list neighbour, or its shell event) into the calendar, then restore the heap order
            # (the helpers are inlined: see .nlist on the reference counts that array arguments
            # of a called function cost in a hot loop).
            for w in range(2):
                i = u0 if w == 0 else u1
                if i < 0:
                    break
                sk = skip if w == 0 else -1
                ti = tl[i]
                xi0 = x[i, 0]
                xi1 = x[i, 1]
                xi2 = x[i, 2]
                vi0 = v[i, 0]
                vi1 = v[i, 1]
                vi2 = v[i, 2]
                best = ti + _shell_event_time(xi1, vi0, vi1, vi2, disp[i, 0], disp[i, 1], disp[i, 2], pref[i, 0],
                                              pref[i, 1], pref[i, 2], q[i], gamma, delta_shell, drag, h - ti, tau_inv)
                who = SHELL_EVENT
                # exact flights: pass 1 bounds every neighbour's contact from below on straight guesses
                # (no flight), pass 2 searches exactly in the order of the bounds until the next bound
                # is not earlier than the best found (usually one or two searches)
                n_lb = 0
                for k in range(nn[i] if drag else 0):
                    c = nbr[i, k]
                    if c == sk:
                        continue
                    tc = tl[c]
                    if tc > ti:  # a neighbour ahead of a stale i: searched from tc
                        lb_t[n_lb] = tc
                        lb_k[n_lb] = c
                        n_lb += 1
                        continue
                    hb = ti - tc
                    pe, ve = _flight.guess_errors(v[c, 0] - gamma * x[c, 1], v[c, 1], v[c, 2], hb, gamma, tau_inv)
                    r1, r2, r3, k2 = min_image(xi0 - (x[c, 0] + v[c, 0] * hb), xi1 - (x[c, 1] + v[c, 1] * hb),
                                               xi2 - (x[c, 2] + v[c, 2] * hb), delta0 + shiftL * ti, L)
                    lb = _flight.contact_lower_bound(r1, r2, r3, vi0 - v[c, 0] - k2 * shiftL, vi1 - v[c, 1],
                                                     vi2 - v[c, 2], h - ti, pe, ve, gamma, tau_inv)
                    if ti + lb < best:
                        lb_t[n_lb] = ti + lb
                        lb_k[n_lb] = c
                        n_lb += 1
                while n_lb > 0:
                    m = 0
                    for k in range(1, n_lb):
                        if lb_t[k] < lb_t[m]:
                            m = k
                    if not lb_t[m] < best:
                        break
                    c = lb_k[m]
                    t0 = lb_t[m]  # no contact before the bound: the search starts there
                    n_lb -= 1
                    lb_t[m] = lb_t[n_lb]
                    lb_k[m] = lb_k[n_lb]
                    tc = tl[c]
                    ha = t0 - ti
                    hb = t0 - tc
                    # both on their exact flights to the common time t0
                    ya0, ya1, ya2, wa0, wa1, wa2 = xi0, xi1, xi2, vi0, vi1, vi2
                    if ha > 0.0:
                        ya0, ya1, ya2, wa0, wa1, wa2 = _flight.flown(xi0, xi1, xi2, vi0, vi1, vi2, ha, gamma,
                                                                     tau_p, tau_inv)
                    yb0, yb1, yb2, wb0, wb1, wb2 = x[c, 0], x[c, 1], x[c, 2], v[c, 0], v[c, 1], v[c, 2]
                    if hb > 0.0:
                        yb0, yb1, yb2, wb0, wb1, wb2 = _flight.flown(yb0, yb1, yb2, wb0, wb1, wb2, hb, gamma,
                                                                     tau_p, tau_inv)
                    r1, r2, r3, k2 = min_image(ya0 - yb0, ya1 - yb1, ya2 - yb2, delta0 + shiftL * t0, L)
                    win = (best if best < h else h) - t0  # only a contact before the best matters
                    tp, ov = _flight.pair_contact(r1, r2, r3, wa0 - wb0 - k2 * shiftL, wa1 - wb1, wa2 - wb2,
                                                       win if win > 0.0 else 0.0, gamma, tau_p, tau_inv)
                    if ov > ovmax:
                        ovmax = ov
                    if t0 + tp < best:
                        best = t0 + tp
                        who = c
                for k in range(0 if drag else nn[i]):
                    c = nbr[i, k]
                    if c == sk:
                        continue
                    tc = tl[c]
                    t0 = ti if ti > tc else tc
                    ha = t0 - ti
                    hb = t0 - tc
                    r1, r2, r3, k2 = min_image((xi0 + vi0 * ha) - (x[c, 0] + v[c, 0] * hb),
                                               (xi1 + vi1 * ha) - (x[c, 1] + v[c, 1] * hb),
                                               (xi2 + vi2 * ha) - (x[c, 2] + v[c, 2] * hb),
                                               delta0 + shiftL * t0, L)
                    tp, ov = pair_event(r1, r2, r3, vi0 - v[c, 0] - k2 * shiftL, vi1 - v[c, 1], vi2 - v[c, 2],
                                        (best if best < h else h) - t0)
                    if ov > ovmax:
                        ovmax = ov
                    if t0 + tp < best:
                        best = t0 + tp
                        who = c
                if best < h:
                    ct[i] = best
                    partner[i] = who
                    pcount[i] = count[who] if who >= 0 else 0
                else:
                    ct[i] = np.inf
                    partner[i] = NO_EVENT
                ti = ct[i]
                kk = pos[i]
                if kk < 0:
                    if not ti < h:
                        continue  # no event in this drift, not in the heap
                    kk = n_heap  # enters at the bottom
                    n_heap += 1
                elif not ti < h:  # leaves the heap: its last entry takes the slot
                    pos[i] = -1
                    n_heap -= 1
                    if kk == n_heap:
                        continue
                    i = heap[n_heap]
                    ti = ct[i]
                # move particle i (time ti) from slot kk to its place in the 4-ary heap: the later
                # parents move down into the hole, or the earliest children up (written out, as
                # in calendar_heapify)
                if kk > 0 and hkey[(kk - 1) >> 2] > ti:
                    while kk > 0:
                        up = (kk - 1) >> 2
                        tu = hkey[up]
                        if tu <= ti:
                            break
                        j = heap[up]
                        heap[kk] = j
                        hkey[kk] = tu
                        pos[j] = kk
                        kk = up
                else:
                    while True:
                        c = 4 * kk + 1
                        if c >= n_heap:
                            break
                        c_end = c + 4 if c + 4 <= n_heap else n_heap
                        c_min = c
                        tb = hkey[c]
                        for cc in range(c + 1, c_end):
                            if hkey[cc] < tb:
                                tb = hkey[cc]
                                c_min = cc
                        if tb >= ti:
                            break
                        j = heap[c_min]
                        heap[kk] = j
                        hkey[kk] = tb
                        pos[j] = kk
                        kk = c_min
                heap[kk] = i
                hkey[kk] = ti
                pos[i] = kk
        if grown < 0:
            break
        need = capacity_needed(nn, grown, cand, grown_m)
        while True:
            nl = grow(nl, need)
            acc.n_overflows[0] += 1
            if attach(nl.nbr, nn, grown, cand, grown_m) == LIST_OK:
                break
            need = capacity_needed(nn, grown, cand, grown_m)
        resume = grown
    for i in range(N):
        (x[i, 0], x[i, 1], x[i, 2], v[i, 0], v[i, 1], v[i, 2], disp[i, 0], disp[i, 1], disp[i, 2],
         q[i]) = _flight_of(x[i, 0], x[i, 1], x[i, 2], v[i, 0], v[i, 1], v[i, 2], disp[i, 0], disp[i, 1], disp[i, 2],
                            pref[i, 1], q[i], h - tl[i], gamma, drag, tau_p, tau_inv)
    tl[:] = 0.0
    acc.max_overlap[0] = ovmax
    if ovmax > OVERLAP_TOL:
        flag |= FLAG_OVERLAP
    return flag, nl
