"""``sheardiff reproduce``: the whole study = sweep + Fig. 1-8 + report.md.

``--full`` uses the paper's sizes (L = 48, 600 collisions per particle after the transient,
1 seed). ``--quick`` (default) keeps the same grid St = 10, 5, 3.5, 1 x phi = 0.05 .. 0.30 at
a reduced box and averaging length (:data:`QUICK`, sized to finish in under 15 minutes on
2 cores) and marks every figure as the quick variant.
"""
from __future__ import annotations

import json
import time

import click

from sheardiff.cli.sweep import load_run_fn, sweep_options

from sheardiff.settings import PAPER, QUICK as _QUICK, STUDY_START

#: The paper's study (section II), from :mod:`sheardiff.settings`. [-]
FULL = {"L": PAPER.L, "collisions_per_particle": PAPER.collisions_per_particle, "seeds": PAPER.seeds}
#: The quick variant: same grid, smaller box and shorter averaging (:data:`sheardiff.settings.QUICK`).
QUICK = {"L": _QUICK.L, "collisions_per_particle": _QUICK.collisions_per_particle, "seeds": _QUICK.seeds}


def study_points(variant: dict, e: float = 1.0, max_time=None, dt_rule: str | None = None,
                 integrator: str | None = None, start: str | None = STUDY_START) -> list[dict]:
    """Input dicts of the paper's grid at the sizes of ``variant`` (QUICK or FULL); ``integrator``
    ``None`` or ``"split"`` = the default (inputs as before the option); ``start``: how every run
    starts (:data:`sheardiff.settings.STUDY_START`; ``"cold"`` or ``None`` = the paper's cold
    starts, with the keys of runs from before the option)."""
    from sheardiff.sweep import PAPER_PHI, PAPER_ST, grid_points

    return grid_points(PAPER_ST, PAPER_PHI, seeds=variant["seeds"], e=e, L=variant["L"],
                       collisions_per_particle=variant["collisions_per_particle"], max_time=max_time,
                       dt_rule=dt_rule, integrator=None if integrator == "split" else integrator,
                       start=None if start == "cold" else start)


@click.command(name="reproduce")
@click.option("--quick/--full", "quick", default=True, show_default=True,
              help=f"--quick: L = {QUICK['L']:g}, {QUICK['collisions_per_particle']:g} collisions/particle "
                   f"(under 15 min on 2 cores); --full: the paper's L = {FULL['L']:g}, "
                   f"{FULL['collisions_per_particle']:g} collisions/particle.")
@sweep_options
@click.option("--out", "out_dir", default="figures", show_default=True, type=click.Path(file_okay=False),
              help="Output directory for the figures and report.md.")
@click.option("--start", "start", type=click.Choice(["theory", "cold"]), default=STUDY_START, show_default=True,
              help="theory: every run starts at the theory's a-priori steady temperature (shorter "
                   "transients, the same steady states); cold: T0 = 0, the paper's protocol.")
@click.option("--progress/--no-progress", default=True, show_default=True, help="Progress bar over runs.")
@click.option("--run-fn", default=None, hidden=True, help="Alternative task body 'module:function'.")
def command(quick, store_path, scheduler, workers, dt_rule, integrator, start, out_dir, progress, run_fn):
    """Reproduce the paper: sweep St x phi, then draw Fig. 1-8 and write report.md."""
    from sheardiff.figures import make_all
    from sheardiff.sweep import run_sweep

    variant = QUICK if quick else FULL
    t0 = time.perf_counter()
    report = run_sweep(study_points(variant, dt_rule=dt_rule, integrator=integrator, start=start), store_path, scheduler=scheduler, workers=workers,
                       run_fn=load_run_fn(run_fn), progress=progress)
    t_sweep = time.perf_counter() - t0
    out = make_all(store_path, out_dir, quick=quick, L=variant["L"],
                   collisions_per_particle=variant["collisions_per_particle"])
    click.echo(json.dumps({"variant": "quick" if quick else "full", "store": str(store_path), "out": str(out_dir),
                           "points": report.n_points, "skipped": report.n_skipped, "complete": report.n_complete,
                           "failed": report.n_failed, "figures": len(out["figures"]),
                           "report": str(out["report"]), "sweep_s": round(t_sweep, 1),
                           "compile_s": round(report.compile_s, 1), "total_s": round(time.perf_counter() - t0, 1)}))
    for key, err in report.failures.items():
        click.echo(f"failed {key}: {err.strip().splitlines()[-1] if err.strip() else err}", err=True)
    if report.n_failed:
        raise SystemExit(1)
