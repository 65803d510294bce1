"""``sheardiff info RUN.nc``: the summary table of a stored run (a file written by ``simulate
--out`` or a sweep's store), read back through :meth:`sheardiff.result.Result.from_xarray`.

A missing, unreadable or foreign file prints one line on stderr naming it and exits with status 2.
"""
from __future__ import annotations

import math
import os

import click

from sheardiff.params import ParameterError

from .simulate import _fmt, _OneLineErrors, format_summary


def load_run(path):
    """The :class:`~sheardiff.result.Result` and the attributes of the run file ``path``."""
    import xarray as xr

    from sheardiff.result import Result

    if not os.path.exists(path):
        raise ParameterError(f"RUN: file {path!r} does not exist")
    if os.path.isdir(path):
        raise ParameterError(f"RUN: {path!r} is a directory, not a run file")
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except Exception as exc:  # noqa: BLE001 - any reader failure is an unreadable file
        raise ParameterError(f"RUN: {path!r} is not a readable netCDF file ({type(exc).__name__})") from None
    try:
        return Result.from_xarray(ds), dict(ds.attrs)
    except (ValueError, KeyError) as exc:
        raise ParameterError(f"RUN: {path!r} is not a sheardiff run ({exc})") from None


@click.command(name="info", cls=_OneLineErrors, context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("run", type=click.Path(dir_okay=True))
def command(run):
    """Print the summary of a stored run (netCDF written by simulate --out or a sweep)."""
    result, attrs = load_run(run)
    click.echo(format_summary(result))
    s = result.summary()
    if "homogeneous" in s:
        h = s["homogeneous"]
        verdict = "undetermined" if (h is None or (isinstance(h, float) and math.isnan(h))) else \
            ("homogeneous" if h else "NOT HOMOGENEOUS")
        click.echo(f"  profiles across x2: {verdict} (largest deviation {_fmt(s.get('homogeneity_z'), 3)} "
                   "standard errors)")
    click.echo(f"  file: {os.path.abspath(run)}  written by {attrs.get('source', '?')}")
