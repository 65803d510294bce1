"""Engine: ``init(params) -> State``, ``advance(state, params, n) -> State``.

One step of length dt (``SimParams.dt``: the engine takes the step, the rules that choose it live
in :mod:`sheardiff.settings`) is a kick-drift-kick (Strang) splitting of the paper's model (paper
section II: the law of motion ``dv/dt = (u - v)/tau_p`` with binary hard-sphere collisions;
docs/theory.md, sections 1-2):

1. half kick: exact drag relaxation at fixed x, ``C <- C exp(-dt/(2 tau_p))`` (:mod:`.drag`);
2. drift: straight-line free flight for dt with every collision processed exactly, in time
   order (:func:`.collide.drift`), then wrap into the Lees-Edwards box; a pair colliding at time
   ``t_c`` of the step has its drag moved from ``dt/2`` to ``t_c`` around the impulse (factor
   ``exp(-(t_c - dt/2)/tau_p)`` before, its inverse after), which keeps the scheme second order
   in dt with collisions (without it: first order);
3. half kick.

Collisions are exact, so dt only controls the drag splitting and may be long (many collisions
per particle per step). Candidate pairs come from per-particle neighbour lists in the frozen
shear frame (:mod:`.nlist`), kept complete inside the drift by shell events: when a particle's
excursion from its reference point reaches ``delta_shell`` it is re-listed at that instant. The
only global rebuild is required by the strain horizon of the frozen frame, which each list built
at a step start chooses from the state (:func:`.nlist.choose_horizon`: about the time a particle
of the rms peculiar speed takes to cross 0.65 shell widths, in whole steps or whole fractions of a
step); a drift that would pass it is cut there into exact sub-drifts (nothing changes in the
physics). All steps of one ``advance`` call run inside one numba kernel, :func:`run_steps`:

    half_kick                                   # step 0 only; later steps: in _close_step
    for each step:
        repeat (sub-drifts: one, or k for a horizon of 1/k step):
            if list invalid or the horizon is near: global rebuild (at a step start a new horizon;
                                                    spatial sort, cells, lists)
            h = min(rest of the step, time to the strain horizon)
            drift(h)                            # heap of contacts and shell events
        _close_step: wrap, half kick, [next step: half kick]

Without kicks and shear (``tau_p = inf`` or exact flights, ``gamma = 0``: equilibrium, homogeneous
cooling) nothing happens at a step boundary, and the list is refreshed after the time of the same
rule in whole steps (:func:`.nlist.choose_horizon`): the steps up to the refresh (at most
``MERGE_STEPS``, never past a snapshot or the end of the call) are then one drift, with one pass
over the pairs instead of one per step. The trajectory is the same up to the roundoff of the
predicted event times.

Spatial sorting: at every global rebuild the particles are reordered in cell order (memory
locality of the neighbour rows); the kernel's arrays carry the permutation ``perm`` and
:func:`advance` returns ``x, v, disp`` in the original particle order (a gather/scatter of
O(N) per call). Costs against dt, density and N: ``benchmarks/engine_dt.py``,
``benchmarks/engine_scaling.py`` (results in ``benchmarks/README.md``).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS, is_compiled
from sheardiff.params import SimParams
from sheardiff.sim import nlist as _nl
from sheardiff.sim import seed as _seed
from sheardiff.sim.box import le_offset, wrap_all, wrap_point
from sheardiff.sim.cells import n_cells
from sheardiff.sim.collide import OVERLAP_TOL, drift, new_calendar
from sheardiff.sim.drag import half_kick, kick_decay, kicked
from sheardiff.sim.nlist import choose_horizon, horizon_radius, list_lifetime, list_strain_of, rebuild, sort_order
from sheardiff.sim.records import Accumulators, EngineFlag, KernelConfig, Particles, Snapshots, new_log, new_snapshots
from sheardiff.state import State

#: Runaway guard: collisions allowed in one drift per particle. [-]
MAX_EVENTS_PER_PARTICLE = 1_000
#: Reorder the particles in cell order at every global rebuild (memory locality). [-]
SORT = True
#: Longest run of steps drifted as one without kicks and shear (the list's refresh time sets it;
#: this bounds it when nothing moves or the rule is off). [-]
MERGE_STEPS = 64
#: Melting of a lattice (no drag, no shear, T = 1): time step and steps per ``advance`` call. [1/gamma, -]
MELT_DT = 0.1
MELT_CHUNK = 10
#: Snapshot buffer of a call that records none.
_NO_SNAPSHOTS = new_snapshots(0, 0, 0)


@njit(**JIT_FLAGS)
def _permute(x, v, disp, perm, collisions, last_collision, last_partner, order):
    """Reorder the particle arrays in place, row ``r`` taking row ``order[r]`` (one gather into
    scratch and one copy back: numba's fancy indexing ``arr[order]`` is twice as slow)."""
    N = x.shape[0]
    f = np.empty((N, 10))
    k = np.empty((N, 3), dtype=np.int64)
    for r in range(N):
        j = order[r]
        for d in range(3):
            f[r, d] = x[j, d]
            f[r, 3 + d] = v[j, d]
            f[r, 6 + d] = disp[j, d]
        f[r, 9] = last_collision[j]
        k[r, 0] = perm[j]
        k[r, 1] = collisions[j]
        k[r, 2] = last_partner[j]
    for r in range(N):
        for d in range(3):
            x[r, d] = f[r, d]
            v[r, d] = f[r, 3 + d]
            disp[r, d] = f[r, 6 + d]
        last_collision[r] = f[r, 9]
        perm[r] = k[r, 0]
        collisions[r] = k[r, 1]
        last_partner[r] = k[r, 2]


@njit(**JIT_FLAGS)
def _gather(src, perm):
    """``src[perm]`` for (N,) or (N, k) ``src`` (the kernel's sorted order from the public one):
    numpy's fancy indexing of rows costs 17 us at N = 1320, this 3 us; the same values."""
    out = np.empty_like(src)
    a = src.reshape(src.shape[0], -1)  # rows of one element for (N,): element loops, no row
    b = out.reshape(out.shape[0], -1)  # assignment (whose broadcast checks cost seconds of compile)
    for i in range(perm.shape[0]):
        j = perm[i]
        for d in range(a.shape[1]):
            b[i, d] = a[j, d]
    return out


@njit(**JIT_FLAGS)
def _scatter(src, perm):
    """``out[perm] = src`` (back to the public order from the kernel's); the same values."""
    out = np.empty_like(src)
    a = src.reshape(src.shape[0], -1)  # (as in _gather)
    b = out.reshape(out.shape[0], -1)
    for i in range(perm.shape[0]):
        j = perm[i]
        for d in range(a.shape[1]):
            b[j, d] = a[i, d]
    return out


@njit(**JIT_FLAGS)
def _global_rebuild(p, nl, cfg, acc, t, choose):
    """Global rebuild at time ``t`` (positions wrapped): with ``choose`` a new strain horizon
    (:func:`.nlist.choose_horizon`) and its cells, else the list's own; optional spatial sort, then
    every particle listed afresh with reference time ``t_b = t`` (:func:`.nlist.rebuild`). Returns
    the list."""
    gamma = cfg.gamma
    if choose:
        nl.horizon[0] = choose_horizon(p.x, p.v, gamma, cfg.dt, cfg.delta_shell, cfg.horizon_excursion, cfg.s_max,
                                       cfg.s_cap)
        R = horizon_radius(cfg.reach, nl.horizon[0], gamma)
        nc = n_cells(cfg.L, R)  # (the rule of cells.pair_rows, which then finds the particles in cell order)
    else:
        R = nl.radius[0]
        nc = nl.n_cells[0]
    if cfg.sort:
        _permute(p.x, p.v, p.disp, p.perm, p.collisions, p.last_collision, p.last_partner,
                 sort_order(p.x, cfg.L, nc))
    p.count[:] = 0
    nl, n_over = rebuild(nl, p.x, p.disp, t, le_offset(gamma * t, cfg.L), cfg.L, R, nc, cfg.reach,
                         list_strain_of(nl.horizon[0], gamma))
    acc.n_overflows[0] += n_over
    acc.n_rebuilds[0] += 1
    return nl


@njit(inline="always", **JIT_FLAGS)
def _list_due(nl, gamma, t, rest):
    """Whether the list is to be rebuilt at ``t`` before a drift of ``rest``: it is invalid, or
    its end (:func:`.nlist.list_lifetime`) falls inside the drift with less than half its life
    left (a rebuild now rather than a short drift cut at the end). [-]"""
    life = list_lifetime(nl.horizon[0], gamma)
    left = nl.t_b[0] + life - t
    return nl.valid[0] == 0 or (left < rest and left < 0.5 * life)


@njit(**JIT_FLAGS)
def _close_step(x, v, delta_end, L, gamma, decay_half, prepare):
    """End a step and, with ``prepare``, begin the next, in one pass over the particles: wrap into
    the box (:func:`.box.wrap_point`, offset ``delta_end``), the closing half kick and, with
    ``prepare``, the opening half kick of the next step (scalar helpers: see :func:`.box.wrap_point`)."""
    kick = decay_half != 1.0
    for i in range(x.shape[0]):
        x1, x2, x3, v1 = wrap_point(x[i, 0], x[i, 1], x[i, 2], v[i, 0], delta_end, L, gamma)
        v2 = v[i, 1]
        v3 = v[i, 2]
        if kick:
            v1, v2, v3 = kicked(v1, v2, v3, x2, gamma, decay_half)
            if prepare:
                v1, v2, v3 = kicked(v1, v2, v3, x2, gamma, decay_half)
        x[i, 0] = x1
        x[i, 1] = x2
        x[i, 2] = x3
        v[i, 0] = v1
        v[i, 1] = v2
        v[i, 2] = v3


@njit(**JIT_FLAGS)
def _record(p, acc, snap):
    """Write the step-boundary state (original particle order) into the next snapshot slot."""
    k = snap.n[0]
    for r in range(p.x.shape[0]):
        i = p.perm[r]
        for d in range(3):
            snap.x[k, i, d] = p.x[r, d]
            snap.v[k, i, d] = p.v[r, d]
            snap.disp[k, i, d] = p.disp[r, d]
        snap.collisions[k, i] = p.collisions[r]
    snap.n_collisions[k] = acc.n_collisions[0]
    for a in range(3):
        for b in range(3):
            snap.virial[k, a, b] = acc.virial[a, b]
    snap.energy_loss[k] = acc.energy_loss[0]
    snap.n_tc_elastic[k] = acc.n_tc_elastic[0]
    snap.n_encounters[k] = acc.n_encounters[0]
    snap.n[0] = k + 1


@njit(**JIT_FLAGS)
def run_steps(p, nl, cfg, acc, log, snap, step0, n_steps):
    """Advance ``n_steps`` kick-drift-kick steps in place (see module docstring).

    p : :class:`.records.Particles`; nl : :class:`.nlist.NeighbourList` (rebuilt when invalid);
    cfg : :class:`.records.KernelConfig`; acc : :class:`.records.Accumulators`;
    log : :class:`.records.EventLog`; snap : :class:`.records.Snapshots` (filled every
    ``snap.every`` steps while there is room); step0 : index of the first step (its start time
    is ``step0 * dt``, so the trajectory does not depend on how the steps are split into
    calls). [-]; n_steps : steps. [-]

    Returns ``(flag, steps_done, nl)``; flag 0 (``EngineFlag.OK``) = success.
    """
    N = p.x.shape[0]
    dt = cfg.dt
    gamma = cfg.gamma
    cal = new_calendar(N)
    cand = np.empty(N, dtype=np.int64)
    capacity = snap.x.shape[0]
    # without kicks and shear nothing happens at a step boundary: the steps to the list's refresh are one drift
    merge = cfg.decay_half == 1.0 and gamma == 0.0
    s = 0
    while s < n_steps:
        t = (step0 + s) * dt
        if s == 0:
            half_kick(p.x, p.v, gamma, cfg.decay_half)  # later steps get it from _close_step
        m = 1  # steps in this drift
        if merge:
            if _list_due(nl, gamma, t, dt):  # (a new list first: the drift then runs to its end)
                nl = _global_rebuild(p, nl, cfg, acc, t, merge)  # (merge is True here; a literal
                # True would make numba compile the rebuild a second time, for Literal[bool])
            ahead = (nl.t_b[0] + list_lifetime(nl.horizon[0], gamma) - t) / dt + 0.5  # (inf: never refreshed)
            m = int(ahead) if ahead < MERGE_STEPS else MERGE_STEPS
            if m < 1:
                m = 1
            if m > n_steps - s:
                m = n_steps - s
            if snap.every > 0 and snap.n[0] < capacity and m > snap.every - s % snap.every:
                m = snap.every - s % snap.every  # never past a snapshot
        span = m * dt
        done = 0.0
        while True:
            tseg = t + done
            rest = span - done
            if _list_due(nl, gamma, tseg, rest):
                # a new horizon at a step start (or for a new list), the list's own within a step
                nl = _global_rebuild(p, nl, cfg, acc, tseg, done == 0.0 or nl.valid[0] == 0)
                left = list_lifetime(nl.horizon[0], gamma)
            else:
                left = nl.t_b[0] + list_lifetime(nl.horizon[0], gamma) - tseg
            h = rest
            last = True
            if left < rest:
                h = left
                last = False
            flag, nl = drift(p, nl, cfg, acc, log, h, tseg, 0.5 * dt - done, cal, cand)
            if flag != 0:
                return flag, s, nl
            if last:
                t_end = (step0 + s + m) * dt
                record = snap.every > 0 and (s + m) % snap.every == 0 and snap.n[0] < capacity
                # wrap, closing half kick, and (unless a snapshot comes between) the next step's opening kick
                _close_step(p.x, p.v, le_offset(gamma * t_end, cfg.L), cfg.L, gamma, cfg.decay_half,
                            s + m < n_steps and not record)
                if record:
                    _record(p, acc, snap)
                    if s + m < n_steps:
                        half_kick(p.x, p.v, gamma, cfg.decay_half)
                break
            wrap_all(p.x, p.v, le_offset(gamma * (tseg + h), cfg.L), cfg.L, gamma)
            done += h
            acc.n_subdrifts[0] += 1
        s += m
    return 0, n_steps, nl


_FLAG_TEXT = {
    EngineFlag.OVERLAP: f"overlap above {OVERLAP_TOL:g} a",
    EngineFlag.RUNAWAY: (f"runaway number of collisions in one step (more than {MAX_EVENTS_PER_PARTICLE} per "
                         "particle: inelastic collapse; raise tc_time, the TC model's contact duration)"),
}


def kernels_compiled() -> bool:
    """Whether the engine's kernel (:func:`run_steps`, with everything compiled into it) is
    compiled in this process or cached on disk; ``False``: the next run compiles it first (about
    a minute on one core after an install or an edit of the kernel sources, :mod:`sheardiff._jit`)."""
    return is_compiled(run_steps)


def _flag_message(flag: int) -> str:
    return "; ".join(text for bit, text in _FLAG_TEXT.items() if flag & bit) or f"flag {flag}"


def kernel_config(state: State, params: SimParams) -> KernelConfig:
    """The kernel's constants for ``state`` under ``params``."""
    gamma = float(params.shear_rate)
    geom = _nl.shell_geometry(float(params.L), float(params.phi_realised), gamma, params.shell_width,
                              step_strain=gamma * float(state.dt))
    tau_p = float(params.tau_p)
    exact = params.integrator == "exact"  # (without drag both integrators fly straight: the kernel checks)
    return KernelConfig(L=float(params.L), gamma=gamma, e=float(params.e),
                        tau_inv=0.0 if math.isinf(tau_p) else 1.0 / tau_p,
                        decay_half=1.0 if exact else kick_decay(0.5 * float(state.dt), tau_p), dt=float(state.dt),
                        radius=geom.radius, delta_shell=geom.delta_shell, s_max=geom.s_max,
                        n_cells=geom.n_cells, reach=geom.reach, s_cap=geom.s_cap,
                        horizon_excursion=_nl.HORIZON_EXCURSION,
                        max_events_per_particle=MAX_EVENTS_PER_PARTICLE,
                        sort=SORT,
                        tc_time=float(params.tc_time), exact_drag=exact)


def advance(state: State, params: SimParams, n_steps: int, event_log: dict | None = None, *,
            copy: bool = True, snapshots: Snapshots | None = None) -> State:
    """Return the state ``n_steps`` time steps later (the input state is not modified).

    state : current state (from :func:`init` or a previous :func:`advance`).
    params : the run's parameters (the same as for :func:`init`).
    n_steps : number of steps, ``>= 0``. [-]
    event_log : optional dict with ``capacity`` (int); filled with ``t`` (absolute collision
        times) and ``pairs`` (i, j) of the collisions (original particle indices), for tests.
    copy : ``False`` reuses ``state``'s book-keeping (neighbour list) instead of copying it and
        returns ``state`` itself, advanced (for a run loop that keeps only the newest state; the
        result is the same to the bit). The public arrays are new arrays either way.
    snapshots : optional :class:`.records.Snapshots` (:func:`.records.new_snapshots`) that the
        kernel fills at every ``snapshots.every``-th step boundary, in the original particle
        order: one call then serves many sample intervals. Never changes the trajectory.

    Step ``k`` starts at ``k * dt`` and ``state.time = state.step * dt``, so the trajectory is the
    same to the bit however the steps are split into calls.

    Raises ``RuntimeError`` when a kernel flag reports a problem (overlap, runaway).
    """
    n_steps = int(n_steps)
    if n_steps < 0:
        raise ValueError("n_steps must be >= 0")
    s = state.copy() if copy else state
    N = s.x.shape[0]
    cfg = kernel_config(s, params)
    geom = _nl.ShellGeometry(cfg.radius, cfg.delta_shell, cfg.s_max, cfg.n_cells, cfg.reach, cfg.s_cap)
    if s.perm is None:
        s.perm = np.arange(N, dtype=np.int64)
    if s.nlist is None or s.list_geometry != geom:
        s.nlist = _nl.empty_list(N, _nl.most_cells(cfg.L, cfg.reach))  # (R >= reach at any horizon)
        s.list_geometry = geom
    perm = s.perm
    # the kernel works in its own (sorted) order; gather the public arrays into it
    p = Particles(x=_gather(s.x, perm), v=_gather(s.v, perm), disp=_gather(s.disp, perm), perm=perm,
                  count=np.zeros(N, dtype=np.int64),
                  collisions=(np.zeros(N, dtype=np.int64) if s.collisions is None else _gather(s.collisions, perm)),
                  tl=np.zeros(N),
                  last_collision=(np.full(N, -np.inf) if s.last_collision is None else _gather(s.last_collision, perm)),
                  last_partner=(np.full(N, -1, dtype=np.int64) if s.last_partner is None
                                else _gather(s.last_partner, perm)))
    acc = Accumulators(virial=np.ascontiguousarray(s.virial, dtype=np.float64),
                       energy_loss=np.array([s.energy_loss]), max_overlap=np.array([s.max_overlap]),
                       n_collisions=np.array([s.n_collisions], dtype=np.int64),
                       n_rebuilds=np.array([s.n_rebuilds], dtype=np.int64),
                       n_shell=np.array([s.n_shell], dtype=np.int64),
                       n_subdrifts=np.array([s.n_subdrifts], dtype=np.int64),
                       n_overflows=np.array([s.n_overflows], dtype=np.int64),
                       n_tc_elastic=np.array([s.n_tc_elastic], dtype=np.int64),
                       n_encounters=np.array([s.n_encounters], dtype=np.int64))
    log = new_log(int(event_log["capacity"]) if event_log is not None else 0)
    snap = snapshots if snapshots is not None else _NO_SNAPSHOTS
    if snap.x.shape[0] > 0 and snap.x.shape[1] != N:
        raise ValueError(f"snapshots are for {snap.x.shape[1]} particles, the state has {N}")
    flag, done, nl = run_steps(p, s.nlist, cfg, acc, log, snap, int(s.step), n_steps)
    if flag != 0:
        raise RuntimeError(f"engine stopped at step {s.step + done} (t = {(s.step + done) * s.dt:.6g}): "
                           f"{_flag_message(flag)}")
    # scatter back into the original particle order
    for name, arr in (("x", p.x), ("v", p.v), ("disp", p.disp), ("collisions", p.collisions),
                      ("last_collision", p.last_collision), ("last_partner", p.last_partner)):
        setattr(s, name, _scatter(arr, p.perm))
    s.perm = p.perm
    s.nlist = nl
    s.virial = acc.virial
    s.energy_loss = float(acc.energy_loss[0])
    s.max_overlap = float(acc.max_overlap[0])
    s.n_collisions = int(acc.n_collisions[0])
    s.n_rebuilds = int(acc.n_rebuilds[0])
    s.n_shell = int(acc.n_shell[0])
    s.n_subdrifts = int(acc.n_subdrifts[0])
    s.n_overflows = int(acc.n_overflows[0])
    s.n_tc_elastic = int(acc.n_tc_elastic[0])
    s.n_encounters = int(acc.n_encounters[0])
    s.step = int(s.step + n_steps)
    s.time = float(s.step * s.dt)
    if event_log is not None:
        m = int(log.n[0])
        event_log["t"] = log.t[:m].copy()
        event_log["pairs"] = log.ij[:m].copy()
    return s


def advance_sampled(state: State, params: SimParams, n_samples: int, steps_per_sample: int, *,
                    copy: bool = True) -> tuple[State, list[State]]:
    """Advance ``n_samples * steps_per_sample`` steps in one kernel call and return ``(final,
    samples)``: ``samples[k]`` is the state after ``(k + 1) * steps_per_sample`` steps, equal to
    the bit to what :func:`advance` called ``k + 1`` times with ``steps_per_sample`` would return
    (public fields and the per-particle ``collisions``; no book-keeping, ``max_overlap`` and
    the engine counters are those of the final state). ``final`` is as from :func:`advance`.

    n_samples, steps_per_sample : ``>= 1`` each. [-]
    copy : as in :func:`advance`.
    """
    n_samples, every = int(n_samples), int(steps_per_sample)
    if n_samples < 1 or every < 1:
        raise ValueError("n_samples and steps_per_sample must be >= 1")
    snap = new_snapshots(n_samples, state.N, every)
    step0 = int(state.step)
    final = advance(state, params, n_samples * every, copy=copy, snapshots=snap)
    dt = float(final.dt)
    samples = []
    for k in range(n_samples):
        step = step0 + (k + 1) * every
        samples.append(State(x=snap.x[k], v=snap.v[k], disp=snap.disp[k], time=float(step * dt), step=step,
                             n_collisions=int(snap.n_collisions[k]), virial=snap.virial[k],
                             energy_loss=float(snap.energy_loss[k]), max_overlap=final.max_overlap, dt=dt,
                             collisions=snap.collisions[k], n_tc_elastic=int(snap.n_tc_elastic[k]),
                             n_encounters=int(snap.n_encounters[k])))
    return final, samples


def restep(state: State, dt: float) -> State:
    """A copy of ``state`` that goes on with a time step close to ``dt`` (a rule or an integrator
    switched mid-run). [1/gamma]

    A state's time is ``step * dt`` (:func:`advance`; the Lees-Edwards offset of a step follows from
    it), so changing ``dt`` alone would move the box's offset under the particles; here ``dt`` is
    stretched so that the state's time is a whole number of steps (``|dt' / dt - 1| <= dt / (2 t)``
    once ``t >= dt``). A state at ``t = 0`` takes ``dt`` as it is.
    """
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number > 0; got {dt}")
    s = state.copy()
    if state.time == 0.0:
        s.dt, s.step = float(dt), 0
        return s
    s.step = max(1, int(round(state.time / dt)))
    s.dt = state.time / s.step
    s.time = s.step * s.dt
    return s


def make_state(x, v, dt: float) -> State:
    """Fresh State at t = 0 from positions [a] and velocities [gamma a] (copied), time step ``dt``. [1/gamma]"""
    x = np.ascontiguousarray(x, dtype=np.float64).copy()
    v = np.ascontiguousarray(v, dtype=np.float64).copy()
    N = x.shape[0]
    return State(x=x, v=v, disp=np.zeros((N, 3)), time=0.0, step=0, n_collisions=0,
                 virial=np.zeros((3, 3)), energy_loss=0.0, max_overlap=0.0, dt=float(dt))


def melt(x, params: SimParams, rng, collisions_per_particle: float = _seed.MELT_COLLISIONS) -> np.ndarray:
    """Melt a configuration with this engine's exact hard-sphere dynamics (no drag, no shear,
    Maxwellian ``T = 1`` from ``rng``, ``dt = MELT_DT``, the engine's own shell width
    :func:`.nlist.default_shell_width`, so that the seeding does not follow the run-level rules of
    :mod:`sheardiff.settings`) for ``collisions_per_particle`` collisions per particle; returns the
    wrapped positions. [a]"""
    mp = replace(params, St=None, tau_p=math.inf, shear_rate=0.0, T0=1.0, start="given", e=1.0, dt=MELT_DT,
                 shell_width=_nl.default_shell_width(float(params.phi_realised)))
    s = make_state(x, _seed.maxwellian(x.shape[0], 1.0, rng), MELT_DT)
    target = 0.5 * collisions_per_particle * x.shape[0]
    while s.n_collisions < target:
        s = advance(s, mp, MELT_CHUNK)
    return s.x


def init(params: SimParams) -> State:
    """Initial state (paper section II: random non-overlapping positions, velocities of the local
    fluid; ``T0 > 0`` is an extension): positions, then velocities.

    Positions: random sequential addition at low phi, above a random subset of a lattice melted
    by :func:`melt` (:mod:`.seed`); velocities equal the local fluid velocity (``T0 = 0``) or the
    fluid velocity plus a Maxwellian at ``T0`` with zero total peculiar momentum. Bit-identical
    from ``(params, seed)`` (numpy ``Generator(PCG64(seed))``). The time step is ``params.dt``
    (chosen above the engine, by the rules of :mod:`sheardiff.settings`).
    """
    rng = np.random.Generator(np.random.PCG64(params.seed))
    x = _seed.initial_positions(params.N, params.L, params.phi_realised, rng)
    if _seed.needs_melting(params.phi_realised):
        x = melt(x, params, rng)
    v = _seed.initial_velocities(x, params.shear_rate, params.T0, rng)
    return make_state(x, v, float(params.dt))
