"""The neighbour list's strain horizon against the kernel's cost (a script, not a test).

For each ``St:phi[:window]`` point at L = 48 (seed 0): ``engine.init`` and ``--warm`` time units,
then the same ``window`` time units from that state with the adaptive horizon at several values of
``nlist.HORIZON_EXCURSION`` (``u t_h / delta_shell``, ``--excursions``) and with fixed horizons
(``--fixed``: ``HORIZON_EXCURSION = 0`` and ``S_MAX = S_MAX_DILUTE =`` the value, fitted to
whole steps above one step), and with the adaptive horizon at shell widths of ``--widths`` times the
rule's (``settings.shell_width``), in one process, the settings alternating ``--rounds`` times,
fastest of them (process CPU). Every setting rebuilds its own list from the same state. The horizon
changes no collision, only the cost (tests/sim/test_nlist.py); the collision counts differ by
the roundoff that the different rebuild times put into the trajectories.

Printed per point and setting: CPU milliseconds per simulated time unit, microseconds per
collision, shell events per collision, global rebuilds per time unit and the horizon of the last
list.

Usage: python benchmarks/horizon.py [--cases 1:0.05:40 5:0.15:10 10:0.3:2] [--excursions 0.45 0.65 0.9]
       [--fixed 0.08 0.2] [--widths 0.6 1.25] [--warm 40] [--rounds 2]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

DEFAULT_CASES = ["1:0.05:40", "1:0.3:10", "3.5:0.15:10", "5:0.15:10", "5:0.3:3", "10:0.05:10", "10:0.15:5",
                 "10:0.3:2"]


def bench_case(St, phi, window, L, warm, settings, rounds):
    from sheardiff.params import SimParams
    from sheardiff.sim import engine, nlist

    p = SimParams(phi=phi, St=St, L=L, seed=0)
    s = engine.init(p)
    s = engine.advance(s, p, int(round(warm / p.dt)))
    n = max(1, int(round(window / p.dt)))
    T = n * p.dt
    saved = (nlist.HORIZON_EXCURSION, nlist.S_MAX, nlist.S_MAX_DILUTE)
    rows = {}
    try:
        for _ in range(rounds):
            for kind, value in settings:
                q = p
                if kind == "adaptive":
                    nlist.HORIZON_EXCURSION, nlist.S_MAX, nlist.S_MAX_DILUTE = value, saved[1], saved[2]
                elif kind == "fixed":
                    nlist.HORIZON_EXCURSION, nlist.S_MAX, nlist.S_MAX_DILUTE = 0.0, value, value
                else:  # a shell width, the adaptive horizon
                    nlist.HORIZON_EXCURSION, nlist.S_MAX, nlist.S_MAX_DILUTE = saved
                    q = SimParams(phi=phi, St=St, L=L, seed=0, shell_width=min(max(value * p.shell_width, 0.05), 4.0))
                s.nlist = None  # a fresh list for this setting
                s.list_geometry = None
                c0 = time.process_time()
                s1 = engine.advance(s, q, n)
                cpu = time.process_time() - c0
                coll = max(s1.n_collisions - s.n_collisions, 1)
                row = rows.get((kind, value))
                if row is None or cpu < row["cpu"]:
                    rows[(kind, value)] = dict(cpu=cpu, ms=cpu / T * 1e3, us=cpu / coll * 1e6, coll=coll,
                                               shell=(s1.n_shell - s.n_shell) / coll,
                                               rebuilds=(s1.n_rebuilds - s.n_rebuilds) / T,
                                               horizon=float(s1.nlist.horizon[0]))
    finally:
        nlist.HORIZON_EXCURSION, nlist.S_MAX, nlist.S_MAX_DILUTE = saved
    return p, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=DEFAULT_CASES, help="St:phi[:window] points")
    ap.add_argument("--excursions", nargs="+", type=float, default=[0.45, 0.65, 0.9])
    ap.add_argument("--fixed", nargs="+", type=float, default=[0.08, 0.2])
    ap.add_argument("--widths", nargs="*", type=float, default=[], help="shell widths, times the rule's")
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--warm", type=float, default=40.0, help="warm-up, time units")
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args(argv)
    settings = ([("adaptive", c) for c in a.excursions] + [("fixed", s) for s in a.fixed]
                + [("width", f) for f in a.widths])
    print("| St | phi | dt | shell width | horizon | ms/time | us/coll | shell/coll | rebuilds/time | last horizon |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for case in a.cases:
        parts = [float(v) for v in case.split(":")]
        St, phi, window = parts[0], parts[1], (parts[2] if len(parts) > 2 else 5.0)
        p, rows = bench_case(St, phi, window, a.L, a.warm, settings, a.rounds)
        best = min(r["ms"] for r in rows.values())
        for (kind, value), r in rows.items():
            label = {"adaptive": f"u t/delta {value:g}", "fixed": f"fixed {value:g}",
                     "width": f"width x {value:g}"}[kind]
            mark = "**" if r["ms"] == best else ""
            print(f"| {St:g} | {phi:g} | {p.dt:.4g} | {p.shell_width:.3f} | {label} | {mark}{r['ms']:.2f}{mark} "
                  f"| {r['us']:.3f} | {r['shell']:.2f} | {r['rebuilds']:.1f} | {r['horizon']:.4g} |", flush=True)


if __name__ == "__main__":
    main()
