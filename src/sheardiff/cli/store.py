"""``sheardiff store verify STORE``: check every file of a results store.

Every run file is compared with its SHA-256 checksum and read in full; every failure record
is parsed; stray checksums are listed. One line per problem, then one summary line. Nothing is
changed unless ``--quarantine`` is given (then bad files go to ``STORE/quarantine/`` with a
note why, so the next sweep re-runs their points, and complete run files without a checksum
get one). Reading a store (catalog, load, sweep planning) quarantines bad files anyway;
``verify`` is the read-only way to look first.

Exit status: 0 clean, 1 something is wrong (also after quarantining it), 2 not a store.
"""
from __future__ import annotations

from pathlib import Path

import click

from sheardiff.errors import StoreError


@click.group(name="store")
def command():
    """Inspect a results store."""


@command.command(name="verify")
@click.argument("store_path", metavar="STORE", type=click.Path())
@click.option("--quarantine/--no-quarantine", default=False, show_default=True,
              help="Move bad files to STORE/quarantine/ (their points are re-run by the next sweep) and "
                   "write missing checksums of complete runs; default: only report.")
def verify(store_path, quarantine):
    """Check every run file (checksum, full read) and failure record of STORE.

    One line per problem, then a summary. Exit 0 clean, 1 problems found, 2 not a store.
    """
    from sheardiff.store import MARKER_FILE, RUNS_DIR, Store

    path = Path(store_path)
    if not path.is_dir():
        what = "does not exist" if not path.exists() else "is not a directory"
        raise StoreError(f"store {path}: {what}")
    if not (path / MARKER_FILE).is_file() and not (path / RUNS_DIR).is_dir():
        raise StoreError(f"store {path}: not a results store (no {MARKER_FILE} and no {RUNS_DIR}/)")
    report = Store(path).verify(repair=quarantine)
    for problem in report.problems:
        click.echo(problem.line())
    unverified = ""
    if report.n_adopted:
        unverified = (f", {report.n_adopted} complete without checksum"
                      f"{' (checksum written)' if quarantine else ' (--quarantine writes it)'}")
    state = "clean" if report.ok else f"{len(report.problems)} problem(s)"
    click.echo(f"store {path}: {report.n_runs} run files, {report.n_failures} failure records{unverified}: {state}")
    if not report.ok:
        raise SystemExit(1)
