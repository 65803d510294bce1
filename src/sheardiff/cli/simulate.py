"""``sheardiff simulate``: run one simulation, print a summary table, optionally save it.

Bad input (a parameter out of range, a malformed number, an unknown option) prints one line on
stderr naming the parameter and exits with status 2; ``--out`` / ``--json`` are written to a
temporary file in the target directory and moved into place only when complete, so a failed or
interrupted run leaves nothing half-written.
"""
from __future__ import annotations

import math
import os
import sys
import warnings

import click

from sheardiff.params import ParameterError
from sheardiff.store import atomic_write_bytes, atomic_write_netcdf


def _number(text: str, name: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number; got {text!r}") from None
    if math.isnan(value):
        raise ParameterError(f"{name} must be a number; got {text!r}")
    return value


class _OneLineErrors(click.Command):
    """Turn click's usage errors (unknown option, bad value) into one line and exit status 2."""

    def make_context(self, info_name, args, parent=None, **extra):
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click.UsageError as exc:
            click.echo(f"error: {exc.format_message()}", err=True)
            raise click.exceptions.Exit(2) from None

    def main(self, *args, **kwargs):  # standalone use (python -m, tests on `command`)
        kwargs.setdefault("standalone_mode", True)
        try:
            return super().main(*args, **kwargs)
        except ParameterError as exc:  # pragma: no cover - standalone path
            click.echo(f"error: {exc}", err=True)
            sys.exit(2)


def _check_target(path, option: str):
    if path is None:
        return None
    path = os.path.abspath(path)
    parent = os.path.dirname(path)
    if not os.path.isdir(parent):
        raise ParameterError(f"{option}: directory {parent!r} does not exist")
    if os.path.isdir(path):
        raise ParameterError(f"{option}: {path!r} is a directory")
    if not os.access(parent, os.W_OK):
        raise ParameterError(f"{option}: directory {parent!r} is not writable")
    return path


def _fmt(x, digits=4):
    if x is None:
        return "-"
    x = float(x)
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if math.isnan(x):
        return "nan"
    return f"{x:.{digits}g}"


def format_summary(result) -> str:
    """Readable table of a run's summary (T_ij, tau_c, D with errors, energy residual...)."""
    s = result.summary()
    d = result.diagnostics
    inp = s["inputs"]
    tau_p = float(inp["tau_p"])
    tau_c = float(s["tau_c"])
    ratio = tau_p / tau_c if (tau_c > 0 and math.isfinite(tau_c)) else math.nan
    lines = []
    lines.append(f"sheardiff simulate  St = {_fmt(inp['St'])}  phi = {_fmt(inp['phi'])} "
                 f"(realised {_fmt(s['phi'], 5)})  e = {_fmt(inp['e'])}  L = {_fmt(inp['L'])}  "
                 f"N = {s['N']}  seed = {inp['seed']}"
                 + (f"  start = {s['start']} (T0 = {_fmt(s['T0'])})" if "start" in s else ""))
    lines.append(f"  dt = {_fmt(s['dt'])}  steps = {s['steps']}  time = {_fmt(s['time'])}  "
                 f"t_steady = {_fmt(d.get('t_steady'))}  averaging = {_fmt(d.get('averaging_time'))}"
                 + ("" if d.get("steady", True) else "  [NO STEADY STATE DETECTED]")
                 + (f"  state = {s['state']}" if "state" in s else ""))

    def matrix(name, err=None):
        M = s[name]
        E = s[err] if err else None
        out = []
        for i in range(3):
            cells = []
            for j in range(3):
                c = _fmt(M[i][j])
                if E is not None:
                    c += " +- " + _fmt(E[i][j], 2)
                cells.append(f"{c:>20}")
            out.append("    " + "".join(cells))
        return out

    T_text = _fmt(s["T"])
    if s.get("T_err") is not None:
        T_text += " +- " + _fmt(s["T_err"], 2)
        if not s.get("T_err_plateau", 1):
            T_text += ", a lower bound: no blocking plateau"
    lines.append(f"  kinetic stress T_ij = <C_i C_j>   (T = {T_text})  [(gamma a)^2]")
    lines += matrix("T_ij", "T_ij_err")
    lines.append(f"  tau_c = {_fmt(tau_c)}  collision frequency = {_fmt(s['collision_frequency'])}  "
                 f"tau_p/tau_c = {_fmt(ratio)}  collisions = {s['n_collisions']}"
                 + (f"  TC elastic = {_fmt(s.get('tc_fraction'), 3)} (tc_time = {_fmt(inp.get('tc_time'))})"
                    if float(inp.get("tc_time") or 0.0) > 0 else ""))
    lines.append("  self-diffusion D (MSD, Eq. 10)" + ("" if d.get("diffusive", True) else "  [NOT DIFFUSIVE YET]")
                 + f"  window [{_fmt(d.get('D_window_start'))}, {_fmt(d.get('D_window_end'))}]  [gamma a^2]")
    lines += matrix("D", "D_err")
    lines.append(f"  self-diffusion D (Green-Kubo, int <C_i(t) C_j(0)> dt, Eq. 8 convention, cut at t = "
                 f"{_fmt(d.get('gk_t_cut'))})")
    lines += matrix("D_green_kubo")
    if "D_eq9" in s:
        lines.append("  Eq. (9) from this run's T_ij, tau_c  (plain | dense-corrected, docs/theory.md 5b)")
        lines += [a + "  |" + b for a, b in zip(matrix("D_eq9"), matrix("D_eq9_corrected"))]
    lines.append("  collisional stress P^c  [m (gamma a)^2 / a^3]")
    lines += matrix("collisional_stress")
    lines.append(f"  pressure = {_fmt(s['pressure'])}  energy balance residual = {_fmt(s['energy_balance_residual'], 3)}  "
                 f"max overlap = {_fmt(s['max_overlap'], 2)}  wall time = {s['wall_time_s']:.1f} s")
    return "\n".join(lines)


@click.command(name="simulate", cls=_OneLineErrors, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--St", "St", default=None, metavar="FLOAT", help="Stokes number tau_p*gamma in (0, inf].")
@click.option("--tau-p", "tau_p", default=None, metavar="FLOAT", help="Relaxation time instead of --St ('inf' = no drag).")
@click.option("--phi", "phi", default=None, metavar="FLOAT", help="Solid volume fraction in (0, 0.45].  [required]")
@click.option("--e", "e", default="1", show_default=True, metavar="FLOAT", help="Restitution coefficient in (0, 1].")
@click.option("--L", "L", default="48", show_default=True, metavar="FLOAT", help="Box side in particle radii.")
@click.option("--shear-rate", "shear_rate", default="1", show_default=True, metavar="FLOAT", help="Shear rate gamma >= 0.")
@click.option("--T0", "T0", default="0", show_default=True, metavar="FLOAT",
              help="Initial granular temperature (> 0: an explicit start, 'given').")
@click.option("--start", "start", default=None, type=click.Choice(["cold", "hot", "theory", "given"]),
              help="cold: T0 = 0 (default); hot: T0 on the ignited branch of the kinetic theory; theory: "
                   "T0 at the theory's a-priori steady state, ignited or quenched (shorter transients; "
                   "both in sheardiff.settings.initial_temperature); given: the --T0 value.")
@click.option("--seed", "seed", default=0, show_default=True, type=int, help="RNG seed.")
@click.option("--collisions-per-particle", "collisions_per_particle", default="600", show_default=True,
              metavar="FLOAT", help="Collisions per particle during the averaging.")
@click.option("--dt-rule", "dt_rule", default="accuracy", show_default=True, type=click.Choice(["accuracy", "paper"]),
              help="Time step: 'accuracy' = tau_p/40 (collisions are exact inside a step); "
                   "'paper' = min(tau_p, tau_c)/dt-factor (section II).")
@click.option("--dt", "dt", default=None, metavar="FLOAT", help="Time step instead of --dt-rule.")
@click.option("--integrator", "integrator", default="split", show_default=True, type=click.Choice(["split", "exact"]),
              help="Drag between collisions: 'split' = kick-drift-kick (straight flights between half kicks); "
                   "'exact' = exact flights under drag in the shear (dt only paces the samples).")
@click.option("--dt-factor", "dt_factor", default="50", show_default=True, metavar="FLOAT",
              help="The paper rule's dt = min(tau_p, tau_c)/dt_factor.")
@click.option("--tc-time", "tc_time", default=None, metavar="FLOAT",
              help="TC model contact duration [1/gamma]: a collision within this time of a partner's previous "
                   "one is elastic (0 = off; default 0 for e = 1, 1e-4 for e < 1).")
@click.option("--max-time", "max_time", default=None, metavar="FLOAT", help="Cap on simulated time (transient included).")
@click.option("--shell-width", "shell_width", default=None, metavar="FLOAT",
              help="Neighbour-list shell width [a] in [0.05, 4]: a numerical choice that leaves the collisions "
                   "unchanged (default: sheardiff.settings.shell_width, from the a-priori T).")
@click.option("--out", "out", default=None, type=click.Path(dir_okay=False), help="Write the run as netCDF.")
@click.option("--json", "json_path", default=None, type=click.Path(dir_okay=False),
              help="Write the summary as strict JSON (inf, -inf, nan as the strings \"inf\", \"-inf\", \"nan\").")
@click.option("--checkpoint", "checkpoint", default=None, type=click.Path(dir_okay=False),
              help="Save the whole run to FILE every --checkpoint-every seconds and at the end of the transient; "
                   "the same command after a kill resumes from FILE (removed once the run completes).")
@click.option("--checkpoint-every", "checkpoint_every", default="300", show_default=True, metavar="SECONDS",
              help="Wall time between checkpoints.")
@click.option("--trajectory", "trajectory", default=None, type=click.Path(dir_okay=False),
              help="Write frames of the averaging window to FILE (GSD, HOOMD's schema; OVITO reads it).")
@click.option("--trajectory-every", "trajectory_every", default="1", show_default=True, metavar="DT",
              help="Simulated time between two trajectory frames [1/gamma] (rounded to whole sample intervals).")
@click.option("--trajectory-transient", "trajectory_transient", is_flag=True,
              help="Write the transient's frames too (default: the averaging window only).")
@click.option("--R-diss", "R_diss", default="1", show_default=True, metavar="FLOAT",
              help="Hydrodynamic dissipation factor (Sangani et al. 1996): drag rate x R_diss, tau_p -> tau_p/R_diss.")
@click.option("--threads", "threads", default=None, type=click.IntRange(1, 2), metavar="1|2",
              help="2: the samplers work in a second thread while the engine computes the next samples; "
                   "1: one thread. The result is the same. [default: 2 where the process may use more than one core]")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar, no table.")
def command(St, tau_p, phi, e, L, shear_rate, T0, start, seed, collisions_per_particle, dt_rule, dt, integrator,
            dt_factor,
            max_time, tc_time, shell_width, out, json_path, checkpoint, checkpoint_every, trajectory, trajectory_every,
            trajectory_transient, R_diss, threads, quiet):
    """Run one discrete particle simulation and print its summary."""
    # numba >= 0.59 warns that JIT_FLAGS' nopython=True is redundant; keep stderr to one line
    warnings.filterwarnings("ignore", message="nopython is set for njit", category=RuntimeWarning)
    from sheardiff import api
    from sheardiff.result import to_json
    from sheardiff.simulation import SimulationError
    from sheardiff.spec import RunSpec

    if phi is None:
        raise ParameterError("phi is required: --phi in (0, 0.45]")
    if St is None and tau_p is None:
        raise ParameterError("St is required: --St in (0, inf] (or --tau-p in (0, inf])")
    kwargs = dict(
        St=None if St is None else _number(St, "St"),
        tau_p=None if tau_p is None else _number(tau_p, "tau_p"),
        phi=_number(phi, "phi"), e=_number(e, "e"), L=_number(L, "L"),
        shear_rate=_number(shear_rate, "shear_rate"), T0=_number(T0, "T0"), start=start, seed=seed,
        collisions_per_particle=_number(collisions_per_particle, "collisions_per_particle"),
        dt_rule=dt_rule, dt=None if dt is None else _number(dt, "dt"), integrator=integrator,
        dt_factor=_number(dt_factor, "dt_factor"),
        max_time=None if max_time is None else _number(max_time, "max_time"),
    )
    if tc_time is not None:
        kwargs["tc_time"] = _number(tc_time, "tc_time")
    if shell_width is not None:
        kwargs["shell_width"] = _number(shell_width, "shell_width")
    every = _number(checkpoint_every, "checkpoint_every")
    if not every > 0:
        raise ParameterError(f"checkpoint_every must be > 0 seconds; got {checkpoint_every}")
    from sheardiff.params import with_dissipation_factor

    R_diss = _number(R_diss, "R_diss")
    RunSpec.from_inputs(with_dissipation_factor(kwargs, R_diss))  # validate everything before any work
    out = _check_target(out, "--out")
    json_path = _check_target(json_path, "--json")
    checkpoint = _check_target(checkpoint, "--checkpoint")
    trajectory = _check_target(trajectory, "--trajectory")
    traj_every = _number(trajectory_every, "trajectory_every")
    if not (traj_every > 0 and math.isfinite(traj_every)):
        raise ParameterError(f"trajectory_every must be a finite number > 0 [1/gamma]; got {trajectory_every}")
    try:
        result = api.simulate(progress=not quiet, checkpoint=checkpoint, checkpoint_every=every,
                              trajectory=trajectory, trajectory_every=traj_every,
                              trajectory_transient=trajectory_transient, R_diss=R_diss,
                              analysis_thread=None if threads is None else threads == 2, **kwargs)
    except SimulationError as exc:
        raise ParameterError(f"the simulation stopped: {exc}") from None
    if out is not None:
        ds = result.to_xarray()
        atomic_write_netcdf(out, ds)
    if json_path is not None:
        atomic_write_bytes(json_path, (to_json(result.summary(), indent=2) + "\n").encode())
    if not quiet:
        click.echo(format_summary(result))
