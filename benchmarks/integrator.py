"""Kernel cost of the two integrators, split (kick-drift-kick) and exact flights (a script, not a test).

For each ``St:phi`` at L = 48: init, warm up past the transient with the default (split)
integrator, then advance the same window of simulated time from the same warmed state with
``integrator="split"`` at its accuracy-rule dt and with ``integrator="exact"`` at its own dt (the
sampling pace), alternating ``--repeat`` times (the machine is shared: the fastest of the repeats
counts). Prints process-CPU milliseconds per unit time, collisions per particle per unit time,
microseconds per collision, shell events per collision, the window's T and the speed-up
split/exact per unit time.

Usage: python benchmarks/integrator.py [--cases 1:0.05 3.5:0.15 10:0.30] [--L 48] [--window 20]
       [--warm 40] [--repeat 2] [--json out.json]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time

from sheardiff.params import SimParams
from sheardiff.sim import engine

DEFAULT_CASES = ["1:0.05", "1:0.15", "1:0.30", "3.5:0.05", "3.5:0.15", "3.5:0.30",
                 "5:0.05", "5:0.15", "5:0.30", "10:0.05", "10:0.15", "10:0.30"]


def bench_case(St, phi, L, warm, window, repeat):
    base = SimParams(phi=phi, St=St, L=L, seed=0)
    s = engine.init(base)
    s = engine.advance(s, base, int(round(warm / base.dt)))
    runs = {}
    for integrator in ("split", "exact"):
        p = dataclasses.replace(base, tau_p=None, dt=None, integrator=integrator)
        s0 = engine.restep(s, p.dt)  # the integrator's dt, stretched to whole steps of the warmed time
        p = dataclasses.replace(p, tau_p=None, dt=s0.dt)
        s0.nlist = None
        engine.advance(s0.copy(), p, 1)  # compiled
        runs[integrator] = (p, s0)
    rows = {}
    best = {k: math.inf for k in runs}
    for _ in range(max(1, repeat)):
        for integrator, (p, s0) in runs.items():
            n = max(1, int(round(window / p.dt)))
            c0 = time.process_time()
            s1 = engine.advance(s0, p, n)
            cpu = time.process_time() - c0
            if cpu < best[integrator]:
                best[integrator] = cpu
                nc = s1.n_collisions - s0.n_collisions
                C = s1.peculiar_velocity(p.shear_rate)
                rows[integrator] = dict(St=St, phi=phi, N=p.N, integrator=integrator, dt=p.dt, steps=n,
                                        cpu_ms_per_time=cpu / (n * p.dt) * 1e3,
                                        coll_per_particle_per_time=2.0 * nc / (p.N * n * p.dt),
                                        us_per_coll=cpu / max(nc, 1) * 1e6,
                                        shell_per_coll=(s1.n_shell - s0.n_shell) / max(nc, 1),
                                        T_end=float((C**2).mean()))
    rows["exact"]["speedup"] = rows["split"]["cpu_ms_per_time"] / rows["exact"]["cpu_ms_per_time"]
    return [rows["split"], rows["exact"]]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=DEFAULT_CASES)
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--warm", type=float, default=40.0, help="warm-up time (split). [1/gamma]")
    ap.add_argument("--window", type=float, default=20.0, help="timed window. [1/gamma]")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    out = []
    print(f"{'St':>4} {'phi':>5} {'N':>5} {'integrator':>10} {'dt':>7} {'ms/time':>8} {'coll/p/t':>8} "
          f"{'us/coll':>8} {'shell/coll':>10} {'T_end':>8} {'speed-up':>8}")
    for case in a.cases:
        St, phi = (float(v) for v in case.split(":"))
        for r in bench_case(St, phi, a.L, a.warm, a.window, a.repeat):
            out.append(r)
            print(f"{r['St']:>4g} {r['phi']:>5g} {r['N']:>5d} {r['integrator']:>10} {r['dt']:>7.4g} "
                  f"{r['cpu_ms_per_time']:>8.2f} {r['coll_per_particle_per_time']:>8.3f} {r['us_per_coll']:>8.2f} "
                  f"{r['shell_per_coll']:>10.2f} {r['T_end']:>8.4g} {r.get('speedup', float('nan')):>8.2f}",
                  flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
