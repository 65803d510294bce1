"""Run a sweep of simulations on Dask distributed, one task per point, into a results store.

The client side (this module) owns the store: each task returns its ``xarray.Dataset`` (or
its error text) and the client writes it atomically as soon as it arrives
(``distributed.as_completed``), so killing the sweep loses only the runs still in flight,
and a second sweep over the same store submits only what is missing, failed or quarantined
(a run file that fails verification counts as missing, see :mod:`sheardiff.store`).

Points are submitted longest first (:func:`sheardiff.sweep.cost.predicted_cost`, also passed
to Dask as the task priority). Before a point is submitted the sweep claims it
(:mod:`sheardiff.sweep.claims`); a point claimed by another live sweep is not computed again:
the sweep waits for it (``wait=True``) or leaves it to its owner and reports it as
``in_progress``. A worker process that dies (``kill -9``, out of memory) loses only its
running task, which the scheduler runs again on another worker.

Where the work runs:

- no address: a ``LocalCluster`` sized to the machine (``workers`` processes, 1 thread
  each, numba/BLAS threads pinned to 1 so the processes do not oversubscribe the cores, and
  without Dask's ``MALLOC_TRIM_THRESHOLD_``, which makes every large allocation fault its pages
  in afresh: :mod:`sheardiff.sweep.allocator`; a task on someone else's worker resets the
  thresholds itself);
- ``scheduler="tcp://host:8786"``: the user's running scheduler (dask-jobqueue,
  dask-kubernetes, ``dask scheduler`` + ``dask worker`` ...), used unchanged;
- ``client=``: an existing ``distributed.Client`` (tests, notebooks).
"""
from __future__ import annotations

import contextlib
import inspect
import logging
import os
import sys
import time
import warnings
from dataclasses import dataclass, field

from sheardiff.errors import SchedulerError
from sheardiff.store import STATUS_COMPLETE, STATUS_FAILED, Store, format_exception, normalise_inputs, run_key

from .allocator import dask_config_without_trim, restore_adaptive_thresholds
from .claims import DEFAULT_CLAIM_TIMEOUT_S, Claims
from .cost import order_by_cost

#: Seconds to wait for a Dask scheduler to answer before giving up. [s]
DEFAULT_CONNECT_TIMEOUT_S = 5.0

#: The warm-up run that compiles the kernels before a LocalCluster starts
#: (:func:`compile_kernels_once`): a small box, a short window, a cap on its time.
WARM_UP_INPUTS = {"St": 5.0, "phi": 0.15, "L": 16.0, "collisions_per_particle": 20.0, "max_time": 100.0,
                  "seed": 0}
#: Inputs of the sweep's first point that the warm-up takes over (they choose the code paths).
WARM_UP_KEEPS = ("integrator", "dt_rule", "start", "e")
#: Folder of a store that holds the checkpoints of runs in flight.
CHECKPOINT_DIR = "checkpoints"
#: Environment of LocalCluster worker processes: one compute thread per process.
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def simulate_point(**inputs):
    """Default task body: ``sheardiff.simulate(**inputs)`` without a progress bar, the samplers in
    the engine's thread (the sweep's workers already use the cores)."""
    from sheardiff import api

    simulate = api.simulate
    try:
        params = inspect.signature(simulate).parameters
    except (TypeError, ValueError):  # pragma: no cover
        params = {}
    if "progress" in params:
        inputs = dict(inputs, progress=False)
    if "analysis_thread" in params:
        inputs = dict(inputs, analysis_thread=False)
    return simulate(**inputs)


def execute_point(inputs: dict, run_fn=None) -> dict:
    """Run one point; never raises. Returns ``{"status", "dataset" | "error", "wall_time_s"}``.

    Runs on a worker. ``run_fn(**inputs)`` returns a ``Result`` (with ``to_xarray()``) or an
    ``xarray.Dataset`` in that layout; any exception becomes the stored error text.
    """
    run_fn = simulate_point if run_fn is None else run_fn
    restore_adaptive_thresholds()  # a Dask worker's MALLOC_TRIM_THRESHOLD_ (sweep/allocator.py)
    t0 = time.perf_counter()
    try:
        out = run_fn(**inputs)
        ds = out.to_xarray() if hasattr(out, "to_xarray") else out
        if "summary_json" not in getattr(ds, "attrs", {}):
            raise TypeError(f"run function returned {type(out).__name__} without attrs['summary_json']")
        return {"status": STATUS_COMPLETE, "dataset": ds, "wall_time_s": time.perf_counter() - t0}
    except Exception as exc:  # failure isolation: the error is data, the sweep goes on
        return {"status": STATUS_FAILED, "error": format_exception(exc), "wall_time_s": time.perf_counter() - t0}


@dataclass
class SweepReport:
    """What a sweep did.

    Attributes
    ----------
    n_points : points asked for. [-]
    n_skipped : points already complete in the store (no work done). [-]
    n_submitted : tasks sent to Dask. [-]
    n_complete : tasks that finished and were stored. [-]
    n_failed : tasks recorded as failed (error text in the store). [-]
    n_elsewhere : points another sweep finished (complete or failed) while this one ran. [-]
    n_in_progress : points left to another live sweep, unfinished (``wait=False``). [-]
    keys : store key of every point, in the order given. [-]
    submitted : store keys in the order they were submitted (longest predicted first). [-]
    failures : key -> error text of this sweep's failed tasks. [-]
    wall_time_s : wall-clock time of the sweep. [s]
    compile_s : of it, the kernels' compile before a LocalCluster started (0 with warm caches,
        :func:`compile_kernels_once`). [s]
    """

    n_points: int = 0
    n_skipped: int = 0
    n_submitted: int = 0
    n_complete: int = 0
    n_failed: int = 0
    n_elsewhere: int = 0
    n_in_progress: int = 0
    keys: list = field(default_factory=list)
    submitted: list = field(default_factory=list)
    failures: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    compile_s: float = 0.0

    def summary(self) -> dict:
        """The counts as the CLI prints them (``points``, ``skipped``, ``submitted``, ...)."""
        return {"points": self.n_points, "skipped": self.n_skipped, "submitted": self.n_submitted,
                "complete": self.n_complete, "failed": self.n_failed, "elsewhere": self.n_elsewhere,
                "in_progress": self.n_in_progress, "wall_time_s": round(self.wall_time_s, 2),
                "compile_s": round(self.compile_s, 2)}


def default_workers() -> int:
    """Worker processes of the default LocalCluster: the cores this process may use. [-]"""
    from sheardiff.simulation import usable_cores

    return max(1, usable_cores())


@contextlib.contextmanager
def connect(scheduler: str | None = None, workers: int | None = None,
            timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S):
    """A ``distributed.Client``: to ``scheduler`` if given, else to a new LocalCluster.

    ``workers`` sizes the LocalCluster (processes, 1 thread each); ignored with an address.
    ``timeout_s``: how long to try reaching ``scheduler``. [s] Raises
    :class:`sheardiff.errors.SchedulerError` (address and reason) when it cannot be reached.
    """
    from distributed import Client, LocalCluster

    if scheduler:
        if not timeout_s > 0:
            from sheardiff.params import ParameterError

            raise ParameterError(f"connect timeout must be > 0 seconds; got {timeout_s}")
        try:
            client = Client(scheduler, timeout=timeout_s)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise SchedulerError(f"--scheduler {scheduler}: cannot reach a Dask scheduler within "
                                 f"{timeout_s:g} s: {reason}") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        from sheardiff.params import ParameterError

        raise ParameterError(f"workers must be >= 1; got {workers}")
    with dask_config_without_trim():  # glibc's adaptive malloc thresholds (sweep/allocator.py)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR, env=dict(WORKER_ENV))
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def compile_kernels_once(inputs: dict, *, progress: bool = True) -> float:
    """Compile the kernels once, in this process, before a LocalCluster's workers start; returns
    the seconds it took (0 when they are compiled or cached already, :func:`.engine.kernels_compiled`).

    A cold numba cache (the first sweep after an install or an edit of the kernel sources) would
    otherwise be compiled by every worker at once, each for about a minute on its core, inside the
    wall time of its first run (the report's cost of the runs). Here one small run of the first
    point's integrator, time-step rule, start and restitution (:data:`WARM_UP_INPUTS`, a box of
    ``L = 16``) compiles and caches them, and the workers load them. A warm-up that fails is only
    warned about: the workers then compile as before.
    """
    from sheardiff.sim import engine

    if engine.kernels_compiled():
        return 0.0
    from sheardiff.api import simulate

    if progress:
        print("compiling the kernels once for the workers (the first sweep after an install or an edit; "
              "about a minute)", file=sys.stderr, flush=True)
    small = dict(WARM_UP_INPUTS)
    small.update({k: inputs[k] for k in WARM_UP_KEEPS if k in inputs})
    t0 = time.perf_counter()
    try:
        simulate(**small)
    except Exception as exc:  # an optimisation only: the sweep goes on and its workers compile
        warnings.warn(f"the kernels' warm-up run failed ({type(exc).__name__}: {exc}); the workers compile them",
                      RuntimeWarning, stacklevel=2)
    return time.perf_counter() - t0


def plan(points, store) -> tuple[list[tuple[str, dict]], list[str], list[str]]:
    """Split ``points`` into (to run, keys already complete, all keys) for ``store``.

    Every point is validated and normalised first (``ParameterError`` before any work);
    duplicate points are run once. A run file that fails verification is quarantined (with
    a warning naming it) and its point is to run. "To run" is in the order given.
    """
    store = store if isinstance(store, Store) else Store(store)
    todo, done, keys, seen = [], [], [], set()
    for point in points:
        inputs = normalise_inputs(point)
        key = run_key(inputs)
        keys.append(key)
        if key in seen:
            continue
        seen.add(key)
        if store.is_complete(key):
            done.append(key)
        else:
            todo.append((key, inputs))
    return todo, done, keys


def _task_error(fut) -> str:
    try:
        exc = fut.exception()
        return format_exception(exc) if exc is not None else f"task {fut.status}"
    except Exception as exc2:  # pragma: no cover
        return f"task {fut.status}: {exc2!r}"


def run_sweep(points, store, *, scheduler: str | None = None, workers: int | None = None, client=None,
              run_fn=None, progress: bool = True, wait: bool = True,
              claim_timeout_s: float = DEFAULT_CLAIM_TIMEOUT_S, poll_s: float = 1.0,
              connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S, checkpoints: bool = True) -> SweepReport:
    """Run every point not yet complete in ``store``, longest first; store each result as it arrives.

    Parameters
    ----------
    points : iterable of input dicts for ``sheardiff.simulate`` (see ``grid_points``). [-]
    store : store directory or :class:`sheardiff.store.Store`. [-]
    scheduler : address of a running Dask scheduler; ``None`` = a LocalCluster. [-]
    workers : LocalCluster worker processes (default: the machine's cores). [-]
    client : an existing ``distributed.Client`` (overrides ``scheduler``/``workers``). [-]
    run_fn : task body ``run_fn(**inputs) -> Result | Dataset`` (default ``sheardiff.simulate``);
        must be picklable for process workers. [-]
    progress : tqdm progress bar over runs on stderr. [-]
    wait : wait for points that another live sweep has claimed (and take them over if that
        sweep dies); ``False``: leave them to it and count them as ``n_in_progress``. [-]
    claim_timeout_s : heartbeat age after which another sweep's claim expires. [s]
    poll_s : how often points claimed elsewhere are looked at while waiting. [s]
    connect_timeout_s : how long to try reaching ``scheduler``. [s]
    checkpoints : with the default task body, every run checkpoints itself into
        ``<store>/checkpoints/<key>.ckpt`` (every 5 wall minutes and at the end of its transient),
        so a sweep killed mid-run resumes the run where it was; the file goes once the run is done. [-]

    Raises :class:`sheardiff.errors.StoreError` if the store cannot be created or written and
    :class:`sheardiff.errors.SchedulerError` if the scheduler cannot be reached, both before
    any work.
    """
    from distributed import as_completed
    from tqdm.auto import tqdm

    t0 = time.perf_counter()
    store = store if isinstance(store, Store) else Store(store)
    todo, done, keys = plan(points, store)  # ParameterError first: it is the user's to fix
    store.ensure_writable()
    store.remove_stale_temporaries()
    todo = order_by_cost(todo)
    report = SweepReport(n_points=len(keys), n_skipped=len(done), keys=keys)
    if not todo:
        report.wall_time_s = time.perf_counter() - t0
        return report

    if client is None and scheduler is None and run_fn is None:
        report.compile_s = compile_kernels_once(todo[0][1], progress=progress)
    claims = Claims(store, timeout_s=claim_timeout_s)
    ctx = contextlib.nullcontext(client) if client is not None else connect(scheduler, workers, connect_timeout_s)
    with ctx as cl, claims:
        token = claims.sweep_id
        meta = {}
        pending = as_completed([])
        elsewhere: dict[str, tuple[dict, int, float]] = {}  # key -> (inputs, priority, first seen)
        bar = tqdm(total=len(todo), desc="runs", unit="run", disable=not progress, dynamic_ncols=True)

        def finished_elsewhere(key: str) -> None:
            report.n_elsewhere += 1
            bar.update(1)

        def claim_and_submit(key: str, inputs: dict, priority: int) -> bool:
            """Submit ``key`` if this sweep gets its claim; ``False`` if a live sweep holds it."""
            if not claims.try_claim(key):
                return False
            if store.is_complete(key):  # finished by another sweep between planning and claiming
                claims.release(key)
                finished_elsewhere(key)
                return True
            task_inputs = inputs
            if checkpoints and run_fn is None:
                ckpt_dir = store.path / CHECKPOINT_DIR
                ckpt_dir.mkdir(exist_ok=True)
                task_inputs = dict(inputs, checkpoint=str(ckpt_dir / f"{key}.ckpt"))
            fut = cl.submit(execute_point, task_inputs, run_fn, key=f"sheardiff-{key}-{token}", pure=False,
                            retries=0, priority=priority)
            meta[fut.key] = (key, inputs)
            pending.add(fut)
            report.n_submitted += 1
            report.submitted.append(key)
            return True

        def store_outcome(key: str, inputs: dict, outcome: dict) -> None:
            try:
                if outcome["status"] == STATUS_COMPLETE:
                    try:
                        store.write_result(key, inputs, outcome["dataset"])
                        report.n_complete += 1
                    except Exception as exc:
                        outcome = {"status": STATUS_FAILED, "error": "could not store the result:\n" +
                                   format_exception(exc)}
                if outcome["status"] == STATUS_FAILED:
                    store.write_failure(key, inputs, outcome["error"])
                    report.n_failed += 1
                    report.failures[key] = outcome["error"]
            finally:
                claims.release(key)  # after the write: "no claim and a run file" means done

        def look_at_elsewhere() -> None:
            for key, (inputs, priority, seen_at) in list(elsewhere.items()):
                if store.is_complete(key):
                    del elsewhere[key]
                    finished_elsewhere(key)
                    continue
                state, _, _ = claims.inspect(key)
                if state == "live":
                    continue
                fail = store.failure_path(key)
                try:
                    failed_meanwhile = fail.stat().st_mtime >= seen_at - 1.0
                except FileNotFoundError:
                    failed_meanwhile = False
                if state == "free" and failed_meanwhile:  # its owner recorded a failure and let go
                    del elsewhere[key]
                    finished_elsewhere(key)
                elif claim_and_submit(key, inputs, priority):  # released without a result, or expired
                    del elsewhere[key]

        try:
            n = len(todo)
            for rank, (key, inputs) in enumerate(todo):
                if not claim_and_submit(key, inputs, n - rank):
                    elsewhere[key] = (inputs, n - rank, time.time())
            if not wait:
                report.n_in_progress = len(elsewhere)
                elsewhere.clear()
            last_look = time.monotonic()
            while not pending.is_empty() or elsewhere:
                if elsewhere:
                    batch = pending.next_batch(block=False) if not pending.is_empty() else []
                    if time.monotonic() - last_look >= poll_s:
                        look_at_elsewhere()
                        last_look = time.monotonic()
                    if not batch:
                        time.sleep(min(0.1, poll_s))
                else:
                    batch = pending.next_batch(block=True)
                for fut in batch:
                    outcome = None
                    if fut.status == "finished":
                        try:
                            outcome = fut.result()
                        except Exception:  # its result was lost with its worker meanwhile
                            outcome = None
                    if outcome is None and fut.status in ("pending", "lost"):
                        # finished on a worker that died before the result was fetched: the
                        # scheduler computes it again; wait for it once more
                        pending.add(fut)
                        continue
                    key, inputs = meta.pop(fut.key)
                    if outcome is None:  # the task itself died (unpicklable result, KilledWorker, ...)
                        outcome = {"status": STATUS_FAILED, "error": _task_error(fut)}
                    fut.release()
                    store_outcome(key, inputs, outcome)
                    bar.update(1)
                    bar.set_postfix(failed=report.n_failed, refresh=False)
        finally:
            bar.close()
    report.wall_time_s = time.perf_counter() - t0
    return report
