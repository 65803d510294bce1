"""``sheardiff sweep``: every (St, phi, seed) point as a Dask task, into a results store."""
from __future__ import annotations

import contextlib
import importlib
import json
import warnings

import click

from sheardiff.params import ParameterError
from sheardiff.settings import DEFAULT_DT_RULE, DT_RULES, INTEGRATORS, PAPER, START_RULES
from sheardiff.sweep.claims import DEFAULT_CLAIM_TIMEOUT_S
from sheardiff.sweep.runner import DEFAULT_CONNECT_TIMEOUT_S


def load_run_fn(spec: str | None):
    """``"package.module:function"`` -> the function (``None`` -> the default simulate)."""
    if not spec:
        return None
    module, _, name = spec.partition(":")
    if not module or not name:
        raise ParameterError(f"--run-fn must be 'module:function'; got {spec!r}")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ParameterError(f"--run-fn {spec!r}: {exc}") from None


def parse_starts(text: str) -> list[str]:
    """``"cold,hot"`` -> ``["cold", "hot"]`` (each a ``sheardiff.settings.START_RULES`` entry but 'given')."""
    starts = [t.strip() for t in str(text).split(",") if t.strip()]
    bad = [t for t in starts if t not in START_RULES or t == "given"]
    if not starts or bad:
        raise ParameterError(f"--start must be a comma list of 'cold', 'hot', 'theory' (e.g. 'cold,hot'); got {text!r}")
    return starts


@contextlib.contextmanager
def _one_line_store_warnings():
    """Store warnings (a corrupt run file moved to quarantine/) print as one ``warning: ...``
    line on stderr instead of file, line and source; other warnings as usual."""
    from sheardiff.store import CorruptRunWarning

    with warnings.catch_warnings():
        default = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, CorruptRunWarning):
                click.echo(f"warning: {message}", err=True)
            else:
                default(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield


def sweep_options(f):
    """Options shared by ``sweep`` and ``reproduce`` (store, scheduler, workers, time-step rule, integrator)."""
    f = click.option("--integrator", "integrator", type=click.Choice(INTEGRATORS), default="split", show_default=True,
                     help="Drag between collisions: 'split' = kick-drift-kick, 'exact' = exact flights under drag.")(f)
    f = click.option("--dt-rule", "dt_rule", type=click.Choice(DT_RULES), default=DEFAULT_DT_RULE, show_default=True,
                     help="Time-step rule: 'accuracy' = tau_p/40 (collisions are exact inside a step), "
                          "'paper' = min(tau_p, tau_c)/50 (section II).")(f)
    f = click.option("--workers", type=int, default=None,
                     help="LocalCluster worker processes (1 thread each); default: all cores.")(f)
    f = click.option("--scheduler", default=None, metavar="ADDRESS",
                     help="Address of a running Dask scheduler (dask-jobqueue, Kubernetes, ...); "
                          "default: a LocalCluster on this machine.")(f)
    f = click.option("--store", "store_path", default="results", show_default=True,
                     type=click.Path(), help="Results store directory.")(f)
    return f


@click.command(name="sweep")
@click.option("--St", "St", default="10,5,3.5,1", show_default=True,
              help="Stokes numbers: list 'a,b' or inclusive range 'start:stop:step'.")
@click.option("--phi", default="0.05:0.30:0.05", show_default=True,
              help="Volume fractions: list or inclusive range 'start:stop:step'.")
@click.option("--seeds", type=int, default=1, show_default=True, help="Seeds per (St, phi) point.")
@click.option("--first-seed", type=int, default=0, show_default=True, help="First seed.")
@click.option("--e", "e", default="1", show_default=True,
              help="Restitution coefficients: one value, a list '1,0.9,0.8' or a range (a sweep axis).")
@click.option("--L", "L", default=f"{PAPER.L:g}", show_default=True,
              help="Box sides [a]: one value, a list '32,48,64' or a range (a sweep axis).")
@click.option("--start", "start", default="cold", show_default=True,
              help="Starts: 'cold' (T0 = 0), 'hot' (T0 on the ignited branch), 'theory' (T0 at the theory's "
                   "a-priori steady state) or a list such as 'cold,hot' (a sweep axis).")
@click.option("--collisions-per-particle", type=float, default=PAPER.collisions_per_particle, show_default=True,
              help="Collisions per particle during averaging.")
@click.option("--max-time", type=float, default=None, help="Cap on simulated time per run [1/gamma].")
@sweep_options
@click.option("--connect-timeout", type=float, default=DEFAULT_CONNECT_TIMEOUT_S, show_default=True,
              help="Seconds to try reaching --scheduler before giving up (exit 2).")
@click.option("--wait/--no-wait", default=True, show_default=True,
              help="Wait for points another live sweep is computing (--no-wait: leave them to it, "
                   "count them as in_progress).")
@click.option("--claim-timeout", type=float, default=DEFAULT_CLAIM_TIMEOUT_S, show_default=True,
              help="Seconds without heartbeat after which another sweep's claim on a point expires.")
@click.option("--progress/--no-progress", default=True, show_default=True, help="Progress bar over runs.")
@click.option("--run-fn", default=None, hidden=True, help="Alternative task body 'module:function'.")
def command(St, phi, seeds, first_seed, e, L, start, collisions_per_particle, max_time, store_path, scheduler, workers,
            dt_rule, integrator, connect_timeout, wait, claim_timeout, progress, run_fn):
    """Run every (St, phi, e, L, start, seed) point on Dask into a results store.

    Points already complete in the store are skipped; failed, missing or quarantined ones
    are run, the longest (predicted) first. A failing run is recorded with its error and does
    not stop the others. Several sweeps may share a store: each point is claimed, and a point
    claimed by a live sweep is not computed twice. Prints one JSON line: points, skipped,
    submitted, complete, failed, elsewhere (finished by another sweep meanwhile), in_progress
    (left to another sweep), wall_time_s, compile_s (of it, the kernels' compile before the workers
    of its own LocalCluster started: 0 with warm caches). Exit 1 if a run failed, 2 on bad input, an unusable
    store or an unreachable scheduler.
    """
    from sheardiff.sweep import grid_points, parse_values, run_sweep

    points = grid_points(parse_values(St, "--St"), parse_values(phi, "--phi"), seeds=seeds, first_seed=first_seed,
                         axes={"e": parse_values(e, "--e"), "L": parse_values(L, "--L"),
                               "start": parse_starts(start)},
                         collisions_per_particle=collisions_per_particle, max_time=max_time,
                         dt_rule=dt_rule, integrator=None if integrator == "split" else integrator)
    if not connect_timeout > 0:
        raise ParameterError(f"--connect-timeout must be > 0 seconds; got {connect_timeout}")
    if not claim_timeout > 0:
        raise ParameterError(f"--claim-timeout must be > 0 seconds; got {claim_timeout}")
    with _one_line_store_warnings():
        report = run_sweep(points, store_path, scheduler=scheduler, workers=workers, run_fn=load_run_fn(run_fn),
                           progress=progress, wait=wait, claim_timeout_s=claim_timeout,
                           connect_timeout_s=connect_timeout)
    click.echo(json.dumps({"store": str(store_path)} | report.summary()))
    for key, err in report.failures.items():
        click.echo(f"failed {key}: {err.strip().splitlines()[-1] if err.strip() else err}", err=True)
    if report.n_failed:
        raise SystemExit(1)
