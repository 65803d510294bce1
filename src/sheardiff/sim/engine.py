"""Engine: ``time_step(params)``, ``init(params) -> State``, ``advance(state, params, n) -> State``.

One step of length dt is a kick-drift-kick (Strang) splitting of the paper's model (SPEC
section 2, paper Eq. (1)-(2)):

1. half kick: exact drag relaxation at fixed x, ``C <- C exp(-dt/(2 tau_p))`` (:mod:`.drag`);
2. drift: straight-line free flight for dt with every collision processed exactly, in time
   order, from the pair list (:func:`.collide.drift`), then wrap into the Lees-Edwards box;
   a pair colliding at time ``t_c`` of the step has its drag moved from ``dt/2`` to ``t_c``
   around the impulse (factor ``exp(-(t_c - dt/2)/tau_p)`` before, its inverse after), which
   keeps the scheme second order in dt with collisions (without it: first order);
3. half kick.

Second order in dt for the drag (tested on single trajectories with ~40 collisions), exact
contact times for the straight-line drift. Since collisions are exact, dt only controls the
drag splitting; the steady T at St = 5 is unchanged within 2 % up to dt = tau_p/50. The pair
list is rebuilt before a step whenever the rigorous criterion of :mod:`.cells` could fail during
it; every sub-drift is undone (undo log of the particles that collided) and redone with a fresh
list (and, if needed, cut in shorter exact sub-drifts) should the criterion fail in flight, so
no collision is ever missed. All steps of one ``advance`` call run inside one numba kernel:

    half_kick                                   # step 0 only; later steps: in close_step
    for each step:
        repeat (sub-drifts, normally one):
            budget = list_budget(strain since build at the end of the sub-drift)
            pred = predicted_excursion(h)       # from close_step for a whole step
            if pred >= budget: rebuild pair list (cell list), or halve h
            drift(h)                            # heap of in-step contacts, exact collisions
            on stale list: restore accumulators, rebuild, redo with h/2
        close_step: wrap, half kick, [next step: half kick, predicted_excursion(dt)]

Per step at low density the cost is O(N + pairs) with small constants: one pass over the pair
list (``drift``), two over the particles (``drift``'s final flight, ``close_step``), and the
pair-list rebuild every few steps (see ``benchmarks/engine.py``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS
from sheardiff.params import SimParams
from sheardiff.sim import collide as _co
from sheardiff.sim.box import le_offset, wrap_all, wrap_particle
from sheardiff.sim.cells import (build_csr, build_pair_list, effective_skin, excursion_particle, list_budget,
                                 predicted_excursion)
from sheardiff.sim.drag import half_kick, kick_decay, kick_particle
from sheardiff.state import State

#: Largest move of a particle relative to its neighbours in one step, in units of ``a``. [a]
MAX_MOVE_PER_STEP = 0.05
#: Runaway guard: collisions allowed in one drift per particle. [-]
MAX_EVENTS_PER_PARTICLE = 1_000


def time_step(params: SimParams) -> float:
    """Time step ``dt = min(tau_p, tau_c)/dt_factor`` capped at ``0.05 a / v_scale`` (SPEC section 2). [1/gamma]

    ``tau_c = theory.a_priori_tau_c(St, phi, e, shear_rate, T0)``; ``v_scale`` is the largest of
    ``sqrt(T0)``, ``gamma a`` and the speed ``sqrt(T)`` implied by ``tau_c`` through the Enskog
    relation ``tau_c = a sqrt(pi) / (12 phi g0 sqrt(T))``.
    """
    from sheardiff import theory

    tau_c = float(theory.a_priori_tau_c(params.St, params.phi, params.e, params.shear_rate, params.T0))
    tau_p = float(params.tau_p)
    base = min(tau_p, tau_c) if math.isfinite(tau_p) else tau_c
    dt = base / params.dt_factor
    g0 = float(theory.g0(params.phi, "carnahan-starling"))
    sqrtT_implied = math.sqrt(math.pi) / (12.0 * params.phi * g0 * tau_c)
    v_scale = max(math.sqrt(params.T0), params.shear_rate * 1.0, sqrtT_implied)
    return float(min(dt, MAX_MOVE_PER_STEP / v_scale))


@njit(**JIT_FLAGS)
def _rebuild(x, disp, pref, q, L, delta, skin):
    pair_i, pair_j = build_pair_list(x, L, delta, 2.0 + skin)
    nbr_start, nbr = build_csr(x.shape[0], pair_i, pair_j)
    pref[:, :] = disp
    q[:] = 0.0
    return pair_i, pair_j, nbr_start, nbr


@njit(**JIT_FLAGS)
def _close_step(x, v, disp, pref, q, delta_end, L, gamma, decay_half, h_next, prepare):
    """End a step and, with ``prepare``, begin the next, in one pass over the particles.

    Per particle: wrap into the box (:func:`.box.wrap_particle`, offset ``delta_end``), the
    closing half kick; with ``prepare`` also the opening half kick of the next step and the
    terms of :func:`.cells.predicted_excursion` for a drift of ``h_next`` (the same arithmetic
    as the separate kernels). Returns ``predicted_excursion``'s pair (zeros without ``prepare``).
    """
    kick = decay_half != 1.0
    dmax2 = 0.0
    cmax2 = 0.0
    for i in range(x.shape[0]):
        wrap_particle(x, v, i, delta_end, L, gamma)
        if kick:
            kick_particle(x, v, i, gamma, decay_half)
        if prepare:
            if kick:
                kick_particle(x, v, i, gamma, decay_half)
            a, b, cc = excursion_particle(x, v, disp, pref, q, i, gamma, h_next)
            if a > dmax2:
                dmax2 = a
            if b > dmax2:
                dmax2 = b
            if cc > cmax2:
                cmax2 = cc
    return math.sqrt(dmax2), math.sqrt(cmax2)


@njit(**JIT_FLAGS)
def run_steps(x, v, disp, pref, q, count, pair_i, pair_j, nbr_start, nbr, list_valid, t_build,
              time0, dt, n_steps, L, gamma, decay_half, e, skin, virial, facc, iacc,
              log_t, log_ij, tau_inv):
    """Advance ``n_steps`` kick-drift-kick steps in place (see module docstring).

    The drift of one step may be cut into shorter exact sub-drifts (each preceded by the
    pair-list check, with a rebuild when needed) when particles are too fast for the skin;
    this changes nothing in the physics, the drift being exact free flight with collisions.

    facc = [energy_loss, max_overlap]; iacc = [n_collisions, n_rebuilds, n_logged, n_subdrifts].
    Returns ``(flag, steps_done, t_build, pair_i, pair_j, nbr_start, nbr)``; flag 0 = success.
    """
    N = x.shape[0]
    ht = np.empty(2 * pair_i.shape[0] + 64, dtype=np.float64)
    hev = np.empty((ht.shape[0], 4), dtype=np.int64)
    max_events = MAX_EVENTS_PER_PARTICLE * N
    tl = np.zeros(N, dtype=np.float64)
    mark = np.zeros(N, dtype=np.int64)
    undo_idx = np.empty(N, dtype=np.int64)
    undo_val = np.empty((N, 10), dtype=np.float64)
    cvir = np.empty_like(virial)
    cf = np.empty_like(facc)
    ci = np.empty_like(iacc)
    pred_next = 0.0
    have_next = False  # pred_next is predicted_excursion(..., dt) of the current state
    for s in range(n_steps):
        t = time0 + s * dt
        if s == 0:
            half_kick(x, v, gamma, decay_half)  # later steps get it from _close_step
        done = 0.0
        n_redo = 0
        while True:
            tseg = t + done
            h = dt - done
            last = True
            rebuilt = False
            ok = False
            if n_redo > 1:  # a fresh list was not enough: shorter sub-drift
                h = h * 0.5 ** (n_redo - 1)
                last = False
            for attempt in range(64):
                budget = list_budget(gamma * (tseg + h - t_build), skin)
                if have_next:  # first attempt of a whole step (h = dt), nothing changed since
                    pred = pred_next
                    have_next = False
                else:
                    pred, cmax = predicted_excursion(x, v, disp, pref, q, gamma, h)
                if list_valid and pred < budget:
                    ok = True
                    break
                if not rebuilt or not list_valid:
                    pair_i, pair_j, nbr_start, nbr = _rebuild(x, disp, pref, q, L, le_offset(gamma * tseg, L), skin)
                    list_valid = True
                    rebuilt = True
                    iacc[1] += 1
                    t_build = tseg
                else:
                    h *= 0.5
                    last = False
            if not ok:
                return _co.FLAG_DT_TOO_LARGE, s, t_build, pair_i, pair_j, nbr_start, nbr
            if not last:
                iacc[3] += 1
            delta0 = le_offset(gamma * tseg, L)
            # collisions can speed particles up beyond the prediction: on a stale-list flag the
            # drift has put the particles back (undo log); restore the accumulators, rebuild and
            # redo the sub-drift at half the length
            cvir[:, :] = virial
            cf[:] = facc
            ci[:] = iacc
            flag, ht, hev = _co.drift(x, v, disp, pref, q, count, pair_i, pair_j, nbr_start, nbr, h, delta0,
                                      L, gamma, e, budget, virial, facc, iacc, ht, hev, log_t, log_ij,
                                      max_events, tau_inv, 0.5 * dt - done, tseg, tl, mark, undo_idx, undo_val)
            if flag == _co.FLAG_STALE_LIST:
                virial[:, :] = cvir
                facc[:] = cf
                iacc[:] = ci
                list_valid = False
                n_redo += 1
                if n_redo > 64:
                    return flag, s, t_build, pair_i, pair_j, nbr_start, nbr
                continue
            if flag != 0:
                return flag, s, t_build, pair_i, pair_j, nbr_start, nbr
            if last:
                # wrap, closing half kick, and the next step's opening kick and prediction
                have_next = s + 1 < n_steps
                pred_next, cmax = _close_step(x, v, disp, pref, q, le_offset(gamma * (t + dt), L), L, gamma,
                                              decay_half, dt, have_next)
                break
            wrap_all(x, v, le_offset(gamma * (tseg + h), L), L, gamma)
            done += h
            n_redo = 0
    return 0, n_steps, t_build, pair_i, pair_j, nbr_start, nbr


_FLAG_TEXT = {
    _co.FLAG_STALE_LIST: "pair list became incomplete during a step (a collision could be missed)",
    _co.FLAG_OVERLAP: f"overlap above {_co.OVERLAP_TOL:g} a",
    _co.FLAG_RUNAWAY: "runaway number of collisions in one step (inelastic collapse?)",
    _co.FLAG_DT_TOO_LARGE: "a particle too fast for the pair-list skin even over a tiny sub-drift",
}


def _flag_message(flag: int) -> str:
    return "; ".join(text for bit, text in _FLAG_TEXT.items() if flag & bit) or f"flag {flag}"


def advance(state: State, params: SimParams, n_steps: int, event_log: dict | None = None) -> State:
    """Return the state ``n_steps`` time steps later (the input state is not modified).

    state : current state (from :func:`init` or a previous :func:`advance`).
    params : the run's parameters (the same as for :func:`init`).
    n_steps : number of steps, ``>= 0``. [-]
    event_log : optional dict with ``capacity`` (int); filled with ``t`` (absolute collision
        times) and ``pairs`` (i, j) of the collisions, for tests.

    Raises ``RuntimeError`` when a kernel flag reports a problem (overlap, stale list, runaway).
    """
    n_steps = int(n_steps)
    if n_steps < 0:
        raise ValueError("n_steps must be >= 0")
    s = state.copy()
    N = s.x.shape[0]
    if s.pref is None:
        s.pref = s.disp.copy()
        s.q = np.zeros(N)
        s.count = np.zeros(N, dtype=np.int64)
        s.list_valid = False
    cap = int(event_log["capacity"]) if event_log is not None else 0
    log_t = np.zeros(cap)
    log_ij = np.zeros((cap, 2), dtype=np.int64)
    facc = np.array([s.energy_loss, s.max_overlap], dtype=np.float64)
    iacc = np.array([s.n_collisions, s.n_rebuilds, 0, s.n_subdrifts], dtype=np.int64)
    virial = np.ascontiguousarray(s.virial, dtype=np.float64)
    decay_half = kick_decay(0.5 * s.dt, float(params.tau_p))
    flag, done, t_build, pi, pj, ns, nb = run_steps(
        s.x, s.v, s.disp, s.pref, s.q, s.count, s.pair_i, s.pair_j, s.nbr_start, s.nbr, s.list_valid,
        float(s.t_build), float(s.time), float(s.dt), n_steps, float(params.L), float(params.shear_rate),
        decay_half, float(params.e), effective_skin(float(params.L), float(params.skin)), virial, facc, iacc, log_t, log_ij,
        0.0 if math.isinf(params.tau_p) else 1.0 / float(params.tau_p))
    if flag != 0:
        raise RuntimeError(f"engine stopped at step {s.step + done} (t = {s.time + done * s.dt:.6g}): "
                           f"{_flag_message(flag)}")
    s.pair_i, s.pair_j, s.nbr_start, s.nbr = pi, pj, ns, nb
    s.list_valid = True if n_steps > 0 else s.list_valid
    s.t_build = float(t_build)
    s.virial = virial
    s.energy_loss = float(facc[0])
    s.max_overlap = float(facc[1])
    s.n_collisions = int(iacc[0])
    s.n_rebuilds = int(iacc[1])
    s.n_subdrifts = int(iacc[3])
    s.time = float(s.time + n_steps * s.dt)
    s.step = int(s.step + n_steps)
    if event_log is not None:
        m = int(iacc[2])
        event_log["t"] = log_t[:m].copy()
        event_log["pairs"] = log_ij[:m].copy()
    return s


def make_state(x, v, params: SimParams, dt: float, shear_rate: float | None = None) -> State:
    """Fresh State at t = 0 from positions and velocities (copied). [-]"""
    x = np.ascontiguousarray(x, dtype=np.float64).copy()
    v = np.ascontiguousarray(v, dtype=np.float64).copy()
    N = x.shape[0]
    return State(x=x, v=v, disp=np.zeros((N, 3)), time=0.0, step=0, n_collisions=0,
                 virial=np.zeros((3, 3)), energy_loss=0.0, max_overlap=0.0, dt=float(dt),
                 shear_rate=float(params.shear_rate if shear_rate is None else shear_rate), L=float(params.L))


def init(params: SimParams) -> State:
    """Initial state (SPEC section 2): non-overlapping random positions, then velocities.

    Positions: random sequential addition at low phi, a melted lattice above
    (:mod:`.seed`); velocities equal the local fluid velocity (``T0 = 0``) or the fluid velocity
    plus a Maxwellian at ``T0`` with zero total peculiar momentum. Bit-identical from
    ``(params, seed)`` (numpy ``Generator(PCG64(seed))``).
    """
    from sheardiff.sim import seed as _seed

    rng = np.random.Generator(np.random.PCG64(params.seed))
    x = _seed.initial_positions(params.N, params.L, params.phi_realised, rng)
    v = _seed.initial_velocities(x, params.shear_rate, params.T0, rng)
    dt = getattr(params, "dt", None)
    return make_state(x, v, params, time_step(params) if dt is None else float(dt))
