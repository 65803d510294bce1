"""``Simulation``: one run, owning its state and its operations; resumable from a checkpoint.

The run loop holds no physics: the engine (:mod:`sheardiff.sim.engine`) advances the state, the
samplers (:mod:`sheardiff.samplers`) measure, :class:`sheardiff.result.Result` is built from the
samplers' declared outputs. A run is reproducible bit for bit from its
:class:`~sheardiff.spec.RunSpec`, and a run resumed from a checkpoint ends with the same summary as
one that was never interrupted (the checkpoint is taken between two engine calls of the same
sequence and holds the whole state: engine, samplers, loop counters).
"""
from __future__ import annotations

import copy
import math
import os
import pickle
import sys
import time as _time
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from .analysis.steady import detect_steady_state, plateau_candidate
from .analysis.stress import granular_temperature, kinetic_stress, peculiar_velocity_into
from .params import ParameterError
from .result import Result
from .samplers import Frame, Frames, Output, default_samplers
from .spec import RunSpec

__all__ = ["Simulation", "SimulationError", "Context", "RUN_OUTPUTS", "CHECKPOINT_EVERY_S"]

#: Default wall time between two checkpoints. [s]
CHECKPOINT_EVERY_S = 300.0
#: Steps per chunk or sample when the interval is unknown (no drag, no collision time yet). [-]
UNKNOWN_INTERVAL_STEPS = 5
#: Layout version of checkpoint files (5: 0.6.6, the neighbour list records its own strain horizon
#: and cells; an older checkpoint then fails to unpickle and is reported unreadable).
CHECKPOINT_VERSION = 5
#: Samples of the averaging window between two evaluations of its stopping rules: the window
#: ends at the first such boundary where they hold, and one kernel call serves them all. [-]
STOP_CHECK_SAMPLES = 32
#: Memory for the snapshots of one kernel call (``sim.records.Snapshots``); more samples than
#: fit are split into several calls (the result does not depend on it). [B]
SNAPSHOT_BUDGET_BYTES = 64 * 2**20
#: States of one piece of the transient while the early window is open (their snapshots are held
#: until the piece's samples have been taken). [-]
TRANSIENT_PIECE_STATES = 256

#: Outputs of the run itself (the samplers add theirs); summary order.
RUN_OUTPUTS = (
    Output("N", (), "1", "number of particles", summary="N"),
    Output("phi_realised", (), "1", "volume fraction of the N particles", summary="phi"),
    Output("dt", (), "1/gamma", "time step", summary="dt"),
    Output("steps", (), "1", "time steps taken, transient included", summary="steps"),
    Output("total_time", (), "1/gamma", "simulated time, transient included", summary="time"),
    Output("max_overlap", (), "a", "largest overlap 2a - |r| ever seen", summary="max_overlap"),
    Output("total_collisions", (), "1", "collisions of the whole run, transient included (n_collisions: the "
           "window's)", summary="total_collisions"),
    Output("wall_time_s", (), "s", "wall time of the run", summary="wall_time_s"),
    Output("t_steady", (), "1/gamma", "end of the transient (start of the plateau)", summary="t_steady"),
    Output("window_start", (), "1/gamma",
           "start of the averaging window (t_steady <= window_start: opened on the plateau, before or at its "
           "confirmation)", summary="window_start"),
    Output("averaging_time", (), "1/gamma", "length of the averaging window"),
    Output("steady", (), "1", "1 if a plateau of T was detected, else 0", summary="steady"),
    Output("sample_interval", (), "1/gamma", "time between two averaging samples"),
    Output("resumed_from_time", (), "1/gamma", "simulated time of the checkpoint the run resumed from",
           summary="resumed_from_time"),
    Output("D_eq9", ("i", "j"), "gamma a^2",
           "Eq. (9) fed with the run's own T_ij and tau_c (a-priori test)", summary="D_eq9"),
    Output("D_eq9_corrected", ("i", "j"), "gamma a^2",
           "Eq. (9) with the dense correlated-motion correction, the run's own T_ij and tau_c",
           summary="D_eq9_corrected"),
    Output("start_rule", (), "1", "how the run started: cold (T0 = 0), hot (T0 on the ignited branch) "
           "or given (explicit T0)", summary="start"),
    Output("initial_temperature", (), "(gamma a)^2", "initial granular temperature T0 of the run", summary="T0"),
    Output("T_transient", ("transient_time",), "(gamma a)^2", "granular temperature during the transient"),
)


def a_priori_diffusion(results: dict, params) -> dict:
    """``D_eq9`` and ``D_eq9_corrected`` (3x3): Eq. (9) and its dense correction
    (:mod:`sheardiff.theory.dense`) fed with the run's measured ``T_ij`` and ``tau_c`` (the paper's
    a-priori test, Figs. 4-5); the run's own ``tau_p``, ``shear_rate``, ``e`` and realised phi
    (without shear Eq. (9) is ``T_ij/phi_a``, case (i) of section IV.A). NaN without collisions.
    [gamma a^2]"""
    from .theory import diffusion_corrected, diffusion_pure_shear

    nan = np.full((3, 3), np.nan)
    T_ij, tau_c = results.get("T_ij_mean"), results.get("tau_c", math.nan)
    if T_ij is None or not (math.isfinite(tau_c) and tau_c > 0):
        return {"D_eq9": nan, "D_eq9_corrected": nan.copy()}
    T_ij = np.asarray(T_ij, dtype=float)
    args = (T_ij, tau_c, float(params.tau_p), float(params.phi_realised), float(params.e), float(params.shear_rate))
    return {"D_eq9": np.asarray(diffusion_pure_shear(*args), dtype=float),
            "D_eq9_corrected": np.asarray(diffusion_corrected(*args), dtype=float)}


class SimulationError(RuntimeError):
    """The engine stopped (overlap, runaway collisions, ...): the message says when and why."""


@dataclass
class Context:
    """What samplers may read about the run: parameters, sample interval, plateau collision time.

    sample_interval : time between two samples of the window. [1/gamma]
    tau_c : collision time measured on the transient's plateau (inf without collisions). [1/gamma]
    """

    params: object
    control: object
    sample_interval: float
    tau_c: float


class _Progress:
    """tqdm bar on stderr (or nothing); counts collisions per particle of the averaging window."""

    def __init__(self, enabled: bool, total: float):
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm

            # the first run after an install or an edit compiles the kernels (no progress meanwhile)
            from .sim import engine

            desc = "transient" if engine.kernels_compiled() else "compiling the kernels (once)"
            self.bar = tqdm(total=float(total), file=sys.stderr, unit="coll/particle", desc=desc,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} {unit} "
                                       "[{elapsed}<{remaining}]{postfix}", dynamic_ncols=True, leave=True)

    def set(self, desc=None, n=None, **postfix):
        if self.bar is None:
            return
        if desc is not None:
            self.bar.set_description_str(desc, refresh=False)
        if n is not None:
            self.bar.n = min(float(n), self.bar.total)
        if postfix:
            self.bar.set_postfix({k: f"{v:.4g}" for k, v in postfix.items()}, refresh=False)
        self.bar.refresh()

    def close(self):
        if self.bar is not None:
            self.bar.close()


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS reports one). [-]"""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


class _AnalysisThread:
    """The samplers' work on one kernel call's samples, run beside the engine's next call.

    The engine's kernel releases the GIL (``_jit.JIT_FLAGS``: ``nogil``), so while one thread
    computes kernel call ``k + 1`` a second one feeds the samplers the samples of call ``k``.
    At most one job is pending and the jobs run in the order they were submitted, so the samplers
    take the same samples in the same order as in one thread: the result is the same to the bit.
    Whatever reads the samplers (the stopping rule, a checkpoint, the result) waits first
    (:meth:`settle`). ``enabled=False``: every job runs at once, in the caller's thread. With a
    job pending, the snapshots of two kernel calls are alive at once (at most twice
    :data:`SNAPSHOT_BUDGET_BYTES`).
    """

    def __init__(self, enabled: bool):
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="sheardiff-samplers") if enabled else None
        self._pending = None

    def submit(self, job) -> None:
        """Run ``job()`` after the pending one (in the second thread) or now."""
        if self._pool is None:
            job()
            return
        self.settle()
        self._pending = self._pool.submit(job)

    def settle(self) -> None:
        """Wait for the pending job; its exception, if any, is raised here."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.result()

    def close(self) -> None:
        """Wait for the pending job (its error discarded: a run that fails already raises) and
        stop the thread."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.exception()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None


_SERIAL = _AnalysisThread(False)


class Simulation:
    """One run of a :class:`~sheardiff.spec.RunSpec`.

    spec : the run (physics + run control).
    samplers : observables of the averaging window (default :func:`sheardiff.samplers.default_samplers`).
    """

    def __init__(self, spec: RunSpec, samplers=None):
        self.spec = spec
        self.samplers = list(samplers) if samplers is not None else default_samplers(spec.control)
        self.phase = "init"
        self.state = None
        self.resumed_from_time = None
        self.wall_before = 0.0  # wall seconds spent before the last resume
        self.warnings: list[str] = []
        self.trajectory = None  # a sheardiff.trajectory.Trajectory (does not change the result)
        self._analysis = _SERIAL  # where the samplers take their samples (run(): maybe a second thread)

    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("_analysis", None)  # a thread is not part of the run (re-made by run())
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._analysis = _SERIAL

    @property
    def params(self):
        """The run's :class:`~sheardiff.params.SimParams`."""
        return self.spec.params

    # ------------------------------------------------------------------ helpers
    def _coll_per_particle(self, n_coll):
        return 2.0 * n_coll / self.params.N

    def _steps_for(self, interval):
        """Steps in ``interval`` (at least one; :data:`UNKNOWN_INTERVAL_STEPS` for an infinite one,
        a run without drag whose collision time is not known yet)."""
        dt = self.params.dt
        return max(1, int(interval / dt)) if math.isfinite(interval) else UNKNOWN_INTERVAL_STEPS

    def _states_per_call(self) -> int:
        """Sample states whose snapshots fit :data:`SNAPSHOT_BUDGET_BYTES` (at least one). [-]"""
        from .sim.records import SNAPSHOT_BYTES_PER_PARTICLE

        return max(1, SNAPSHOT_BUDGET_BYTES // (SNAPSHOT_BYTES_PER_PARTICLE * self.params.N))

    def _advance_sampled(self, n_samples, steps_per_sample):
        """Advance ``n_samples`` intervals of ``steps_per_sample`` steps; returns the state after
        each (from the kernel's snapshots: as many samples per kernel call as
        :data:`SNAPSHOT_BUDGET_BYTES` allows) and notes their collision counts."""
        from .sim import engine

        per_call = self._states_per_call()
        states = []
        left = int(n_samples)
        while left > 0:
            k = min(left, per_call)
            try:
                self.state, batch = engine.advance_sampled(self.state, self.params, k, steps_per_sample, copy=False)
            except RuntimeError as exc:
                raise SimulationError(str(exc)) from None
            states.extend(batch)
            left -= k
        for st in states:
            if st.n_collisions != self.last_coll[0]:
                self.last_coll = (st.n_collisions, st.time)
        return states

    def _frozen(self):
        """True after ``freeze_time`` without a single collision (counts noted at every sample)."""
        st = self.state
        if st.n_collisions != self.last_coll[0]:
            self.last_coll = (st.n_collisions, st.time)
            return False
        return st.time - self.last_coll[1] > self.freeze_time

    def _warn(self, message):
        self.warnings.append(message)
        warnings.warn(message, RuntimeWarning, stacklevel=4)

    def _temperature(self, st=None):
        st = self.state if st is None else st
        return float(granular_temperature(kinetic_stress(st.peculiar_velocity(self.params.shear_rate))))

    def _frame(self):
        """The current state's frame."""
        return self._frames([self.state])[0]

    def _frames(self, states):
        """:class:`~.samplers.base.Frames` of consecutive sample states (peculiar velocities in
        one vectorised pass, kept stacked with the gradient coordinates for the samplers)."""
        gamma = float(self.params.shear_rate)
        n, N = len(states), self.params.N
        C, x2 = np.empty((n, N, 3)), np.empty((n, N))
        for k, st in enumerate(states):
            peculiar_velocity_into(st.v, st.x, gamma, C[k], x2[k])
        return Frames([Frame(time=float(st.time), C=C[k], disp=st.disp, n_collisions=int(st.n_collisions),
                             virial=np.asarray(st.virial), energy_loss=float(st.energy_loss), x=st.x,
                             shear_rate=gamma, n_tc_elastic=int(st.n_tc_elastic), n_encounters=int(st.n_encounters))
                       for k, st in enumerate(states)], C=C, x2=x2)

    def _attach_trajectory(self, trajectory) -> None:
        """Use ``trajectory`` for this run; after a resume, continue the checkpoint's own writer
        (same file: frames up to the checkpoint kept) or begin the new one at the current phase."""
        old = self.trajectory
        if trajectory is None:
            self.trajectory = None
            return
        if old is not None and old.path == trajectory.path and old.n_frames > 0:
            old.every, old.warn_bytes = trajectory.every, trajectory.warn_bytes
            old.reopen()
            self.trajectory = old
            return
        self.trajectory = trajectory
        if self.phase == "transient" and trajectory.transient:
            trajectory.begin(self.state, self.params, self.chunk * self.params.dt, "transient")
        elif self.phase == "averaging":
            trajectory.begin(self.state, self.params, self.ctx.sample_interval, "averaging", self._expected_window())

    def _expected_window(self) -> float:
        """Expected length of the averaging window (for the trajectory size warning). [1/gamma]"""
        p = self.params
        tau_c = self.ctx.tau_c
        est = p.collisions_per_particle * tau_c if math.isfinite(tau_c) else math.inf
        if p.max_time is not None:
            est = min(est, float(p.max_time) - float(self.state.time))
        return est

    # ------------------------------------------------------------------ phases
    def _setup(self):
        from . import settings
        from .sim import engine

        p, c = self.params, self.spec.control
        if p.shear_rate == 0 and math.isinf(float(p.tau_p)) and p.e < 1:
            raise SimulationError("no steady state: without shear and drag an inelastic gas (e < 1) cools for ever "
                                  "(homogeneous cooling, Haff's law T ~ t^-2); give shear_rate > 0 or e = 1, or run "
                                  "sheardiff.sim.engine directly")
        self.state = engine.init(p)
        tau_p = float(p.tau_p)
        self.tau_c0 = settings.a_priori_tau_c(p.St, p.phi, p.e, p.shear_rate, p.T0)
        self.chunk = self._steps_for(min(tau_p, self.tau_c0) / c.samples_per_tau)
        self.t_rec, self.T_rec, self.nc_rec = [self.state.time], [self._temperature()], [self.state.n_collisions]
        self.next_check = 20
        self.freeze_time = c.freeze_factor * max(self.tau_c0, tau_p if math.isfinite(tau_p) else 0.0)
        self.last_coll = (self.state.n_collisions, self.state.time)
        self.steady = False
        self.phase = "transient"
        self.window_step = None  # step at which the (early) averaging window opened; None = not open
        self._window_frames = []  # with a trajectory: the open window's states at its frame times
        self._held_transient = []  # and the transient frames held back while the window is open
        self._pristine = copy.deepcopy(self.samplers)  # unstarted samplers, for a window (re)opened
        traj = self.trajectory
        if traj is not None and traj.transient:
            traj.begin(self.state, p, self.chunk * p.dt, "transient")

    def _transient_step(self, bar):
        """Chunks of the transient up to the next check; returns True when the transient has ended.

        ``T(t)`` is recorded after every chunk; the plateau test, the freeze test and the caps are
        evaluated when the record reaches ``next_check`` (about every 10 % of its length), so
        one kernel call serves all the chunks in between.

        Early window: the plateau is confirmed (:func:`.analysis.steady.detect_steady_state`) only
        once the record is about twice as long as the transient, so a run would simulate about
        ``t_steady`` of plateau that it never averages. Once the transient has lasted its minimum
        (``transient_collisions``, ``transient_tau_p``) the averaging window therefore opens at a
        check, with the plateau start the MSER sees today (:func:`.analysis.steady.plateau_candidate`)
        behind it; it reopens at a later check if that start moves past the window's. When the
        plateau is confirmed with ``t_steady`` at or before the window's start, the window
        goes on (its samples are all on the plateau); otherwise it opens afresh, as at a cap."""
        p, c = self.params, self.spec.control
        tau_p = float(p.tau_p)
        n = max(1, self.next_check - len(self.t_rec))
        self._advance_transient(n)
        st = self.state
        cpp = self._coll_per_particle(st.n_collisions)
        idx = None
        self.next_check = int(len(self.t_rec) * 1.1) + 5
        bar.set(desc="transient", T=self.T_rec[-1], t=st.time)
        enough = cpp >= c.transient_collisions and (not math.isfinite(tau_p) or st.time >= c.transient_tau_p * tau_p)
        if enough:
            idx = detect_steady_state(np.asarray(self.t_rec), np.asarray(self.T_rec))
            if idx is not None:
                self.steady = True
        t_cap = math.inf if p.max_time is None else float(p.max_time)
        if idx is None and self._frozen():
            idx = len(self.t_rec) // 2
            self._warn(f"no collision during {self.freeze_time:.4g} time units (the suspension froze, "
                       f"T = {self.T_rec[-1]:.3g}); averaging anyway")
        if idx is None and (st.time >= 0.5 * t_cap or cpp >= c.max_transient_factor * p.collisions_per_particle):
            idx = len(self.t_rec) // 2
            self._warn(f"no steady state detected by t = {st.time:.4g} ({cpp:.3g} collisions per particle); "
                       "averaging anyway")
        if idx is None:
            if enough:
                cand = plateau_candidate(np.asarray(self.T_rec))
                if cand is not None and (self.window_step is None or self.t_rec[cand] > self.ref_time):
                    self._open_window(cand)  # (re)open at this check, the candidate plateau behind it
            return False
        self.t_steady = float(self.t_rec[idx])
        if not (self.steady and self.window_step is not None and self.t_steady <= self.ref_time):
            self._open_window(idx)
        else:
            self._to_sample_boundary()
        self.phase = "averaging"
        self.last_coll = (self.state.n_collisions, self.state.time)  # the window lasts >= freeze_time
        if self.trajectory is not None:
            # the window's frames from its start (those already covered by transient frames are skipped)
            traj, kept = self.trajectory, self._window_frames
            traj.begin(kept[0], self.params, self.ctx.sample_interval, "averaging", self._expected_window())
            for st in kept[1:]:
                traj.write(st)
            traj.count = self.n_samples - 1
        self._window_frames = []
        self._held_transient = []  # (covered by the window's frames)
        return True

    def _advance_transient(self, n_chunks):
        """Advance ``n_chunks`` chunks, recording ``T`` after each; while an early window is open
        its samplers also take their samples (every ``sample_steps``, counted from the window's
        start), from the same kernel calls (states every ``gcd(chunk, sample_steps)`` steps)."""
        traj = self.trajectory if self.trajectory is not None and self.trajectory.phase == "transient" else None
        unit = self.chunk if self.window_step is None else math.gcd(self.chunk, self.sample_steps)
        per_chunk = self.chunk // unit
        # pieces of at most TRANSIENT_PIECE_STATES states and of the snapshot budget: a piece's
        # states are held until its samples have been taken
        per_piece = min(TRANSIENT_PIECE_STATES, self._states_per_call())
        left = int(n_chunks)
        while left > 0:
            k = min(left, max(1, per_piece // per_chunk))
            left -= k
            samples = []
            for st in self._advance_sampled(k * per_chunk, unit):
                if self.window_step is not None and (st.step - self.window_step) % self.sample_steps == 0:
                    samples.append(st)
                if st.step % self.chunk == 0:
                    if traj is not None and self.window_step is None:
                        traj.step(st)
                    elif traj is not None and traj.due():  # held back: the window's frames may replace it
                        self._held_transient.append(st)
                    self.t_rec.append(st.time)
                    self.T_rec.append(self._temperature(st))
                    self.nc_rec.append(st.n_collisions)
            self._take_samples(samples)

    def _take_samples(self, states):
        """The window's samplers take the consecutive sample ``states``; so does a trajectory: at
        once in the averaging phase, and while an early window is open by holding back the states
        of the window's frames (written if the window is kept). The samplers' work (and the
        trajectory's writes) is a job of the run's :class:`_AnalysisThread`: done now, or beside
        the engine's next kernel call."""
        if not states:
            return
        samplers, traj = self.samplers, self.trajectory
        writes = traj is not None and self.phase == "averaging"

        def job():  # (in the second thread, beside the engine's next call, when there is one)
            frames = self._frames(states)
            for s in samplers:
                s.sample_batch(frames)
            if writes:
                for st in states:
                    traj.step(st)

        self._analysis.submit(job)
        if traj is not None and not writes:
            stride = traj.stride_for(self.ctx.sample_interval)
            self._window_frames.extend(st for j, st in enumerate(states) if (self.n_samples + j) % stride == 0)
        self.n_samples += len(states)

    def _to_sample_boundary(self):
        """Advance a kept early window to its next sample (the transient ends on a chunk, the
        window samples every ``sample_steps`` from its start) and take that sample."""
        r = (-(int(self.state.step) - self.window_step)) % self.sample_steps
        if r == 0:
            return
        self._take_samples(self._advance_sampled(1, r))

    def _open_window(self, idx):
        """Open the averaging window at the current state (fresh samplers), the plateau taken to
        start at record index ``idx`` (its collision time sets the sampling interval)."""
        p, c = self.params, self.spec.control
        self._analysis.settle()  # (a discarded window's samplers may still be taking samples)
        if self.trajectory is not None:  # the transient frames held back by a discarded window
            for st in self._held_transient:
                self.trajectory.write(st)
        self._held_transient = []
        dnc = self.nc_rec[-1] - self.nc_rec[idx]
        tau_c_plateau = p.N * (self.t_rec[-1] - self.t_rec[idx]) / (2.0 * dnc) if dnc > 0 else math.inf
        self.sample_steps = self._steps_for(min(float(p.tau_p), tau_c_plateau) / c.samples_per_tau)
        self.ctx = Context(params=p, control=c, sample_interval=self.sample_steps * p.dt, tau_c=tau_c_plateau)
        self.ref_time, self.ref_nc = self.state.time, self.state.n_collisions
        self.window_step = int(self.state.step)
        self.samplers = copy.deepcopy(self._pristine)
        frame = self._frame()
        for s in self.samplers:
            s.start(frame, self.ctx)
        self.n_samples = 1
        self._window_frames = [self.state.copy()] if self.trajectory is not None else []

    def _averaging_step(self, bar):
        """Sample intervals up to the next check (every :data:`STOP_CHECK_SAMPLES` samples, or the
        time cap); returns True when the window has ended."""
        p, c = self.params, self.spec.control
        n = STOP_CHECK_SAMPLES - (self.n_samples - 1) % STOP_CHECK_SAMPLES
        interval = self.sample_steps * p.dt
        t_cap = math.inf if p.max_time is None else float(p.max_time)
        if math.isfinite(t_cap):
            n = min(n, max(1, math.ceil((t_cap - self.state.time) / interval - 1e-9)))
        self._take_samples(self._advance_sampled(n, self.sample_steps))
        cpp = self._coll_per_particle(self.state.n_collisions - self.ref_nc)
        bar.set(desc="averaging", n=cpp, t=self.state.time)
        if self.state.time >= t_cap:
            return True
        target = p.collisions_per_particle
        if cpp >= target:
            self._analysis.settle()  # the samplers say whether the window is diffusive
            if all(s.ready(self.ctx) for s in self.samplers):
                return True
        if cpp >= c.max_collisions_factor * target:
            return True
        if self._frozen():
            self._warn(f"no collision during {self.freeze_time:.4g} time units (the suspension froze); "
                       "averaging stopped")
            return True
        return False

    # ------------------------------------------------------------------ run
    def run(self, progress: bool = False, checkpoint=None, checkpoint_every: float = CHECKPOINT_EVERY_S,
            trajectory=None, analysis_thread: bool | None = None) -> Result:
        """Run to the end and return the :class:`~sheardiff.result.Result`.

        Loop order:

        1. setup: ``engine.init(params)`` (positions, velocities), the a-priori ``tau_c``;
        2. transient: record ``T(t)`` every ``chunk`` steps (about ``min(tau_p, tau_c)/samples_per_tau``);
           at every check (the record grown by about 10 %) stop when a plateau is detected after
           ``transient_collisions`` collisions per particle and ``transient_tau_p`` relaxation
           times (or at a cap, with a warning); checkpoint;
        3. averaging: every sample interval (``min(tau_p, tau_c)/samples_per_tau`` with ``tau_c``
           measured on the plateau, at least one step) every sampler samples; every
           :data:`STOP_CHECK_SAMPLES` samples (or at the time cap) stop when every particle has
           had ``collisions_per_particle`` collisions on average and every sampler is ready (a
           diffusive MSD window), or at a cap;
           the engine runs all the samples between two checks in one kernel call, which records
           them (``engine.advance_sampled``); the samplers then take them in order
           (``Sampler.sample_batch``), so the result does not depend on how the calls are split;
           a trajectory, if given, is fed the same samples (and, with ``transient=True``, the
           transient's chunks) and writes a frame every ``stride`` of them;
        4. every sampler finishes; the Result is built from their declared outputs.

        With a second thread (``analysis_thread``) the samplers take the samples of one kernel
        call while the engine computes the next (:class:`_AnalysisThread`); the order of the
        samples, the stopping rules' checks and hence the result are those of one thread, to the
        bit. The stopping rule waits for the samplers only where it asks them (once the window
        has its collisions), so the engine is never run ahead of a decision.

        progress : tqdm bar on stderr.
        checkpoint : file to save the whole run to, every ``checkpoint_every`` wall seconds and at
            the end of the transient (atomically); ``None`` = no checkpoints. [path]
        checkpoint_every : wall time between checkpoints. [s]
        trajectory : a :class:`sheardiff.trajectory.Trajectory` fed at every sample (frames of the
            averaging window, optionally the transient); never changes the result and never
            enters a checkpoint's file handle (re-opened on resume). ``None`` = no trajectory.
        analysis_thread : run the samplers in a second thread beside the engine (same result);
            ``None`` = where this process may use more than one core (a sweep's workers, which
            already use the cores, pass ``False``).
        """
        wall0 = _time.perf_counter()
        last_save = wall0
        bar = _Progress(progress, self.params.collisions_per_particle)
        if analysis_thread is None:
            analysis_thread = usable_cores() > 1
        self._analysis = _AnalysisThread(bool(analysis_thread))
        try:
            self._attach_trajectory(trajectory)
            if self.phase == "init":
                self._setup()
            while self.phase == "transient":
                if self._transient_step(bar) and checkpoint is not None:
                    self.save(checkpoint, wall0)
                    last_save = _time.perf_counter()
                elif checkpoint is not None and _time.perf_counter() - last_save >= checkpoint_every:
                    self.save(checkpoint, wall0)
                    last_save = _time.perf_counter()
            while self.phase == "averaging":
                if self._averaging_step(bar):
                    self.phase = "finish"
                elif checkpoint is not None and _time.perf_counter() - last_save >= checkpoint_every:
                    self.save(checkpoint, wall0)
                    last_save = _time.perf_counter()
            self._analysis.settle()
            bar.set(desc="done", n=self._coll_per_particle(self.state.n_collisions - self.ref_nc))
        finally:
            self._analysis.close()
            self._analysis = _SERIAL
            bar.close()
            if self.trajectory is not None:
                self.trajectory.close()
        return self._result(self.wall_before + _time.perf_counter() - wall0)

    def _result(self, wall_time_s: float) -> Result:
        p, st = self.params, self.state
        frame = self._frame()
        results: dict = {}
        for s in self.samplers:
            results.update(s.finish(frame, self.ctx, results))
        if not results.get("diffusive", True):
            warnings.warn("the MSD has no diffusive window yet: D is the slope at the longest lags",
                          RuntimeWarning, stacklevel=3)
        results.update({
            "N": int(p.N), "phi_realised": float(p.phi_realised), "dt": float(p.dt), "steps": int(st.step),
            "total_time": float(st.time), "max_overlap": float(st.max_overlap), "wall_time_s": float(wall_time_s),
            "total_collisions": int(st.n_collisions),
            "t_steady": self.t_steady, "window_start": float(self.ref_time),
            "averaging_time": float(st.time - self.ref_time), "steady": bool(self.steady),
            "sample_interval": float(self.ctx.sample_interval), "resumed_from_time": self.resumed_from_time,
            "start_rule": str(p.start), "initial_temperature": float(p.T0),
            "T_transient": np.asarray(self.T_rec, dtype=float),
            "transient_time": np.asarray(self.t_rec, dtype=float),
        })
        results.update(a_priori_diffusion(results, p))
        outputs = list(RUN_OUTPUTS)
        for s in self.samplers:
            outputs.extend(s.outputs)
        return Result.from_outputs(self.spec.inputs(), outputs, results)

    # ------------------------------------------------------------------ checkpoints
    def save(self, path, wall0: float | None = None) -> None:
        """Write the whole run (engine state, samplers, counters) to ``path`` atomically."""
        from .store import atomic_write_bytes

        self._analysis.settle()  # the samplers hold every sample taken so far
        wall = self.wall_before + (0.0 if wall0 is None else _time.perf_counter() - wall0)
        if self.trajectory is not None:
            self.trajectory.flush()  # the frames the checkpoint counts are on disk
        payload = {"version": CHECKPOINT_VERSION, "inputs": self.spec.inputs(), "simulation": self,
                   "wall_time_s": wall, "time": float(self.state.time) if self.state is not None else 0.0}
        atomic_write_bytes(os.fspath(path), pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL))

    @classmethod
    def load(cls, path, spec: RunSpec | None = None) -> "Simulation":
        """The run saved in ``path``; with ``spec``, a ParameterError if it belongs to another run."""
        try:
            with open(path, "rb") as fh:
                payload = pickle.load(fh)
        except Exception as exc:  # a truncated or foreign file
            raise ParameterError(f"checkpoint {os.fspath(path)!r} is unreadable ({type(exc).__name__})") from None
        if not isinstance(payload, dict) or payload.get("version") != CHECKPOINT_VERSION:
            raise ParameterError(f"checkpoint {os.fspath(path)!r} is not a sheardiff checkpoint of this version")
        sim = payload["simulation"]
        if spec is not None and payload["inputs"] != spec.inputs():
            raise ParameterError(f"checkpoint {os.fspath(path)!r} belongs to another run (different inputs)")
        sim.resumed_from_time = float(payload["time"])
        sim.wall_before = float(payload["wall_time_s"])
        return sim
