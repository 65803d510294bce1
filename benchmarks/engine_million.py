"""A million particles: memory and cost per particle-step against N = 4 k (a script, not a test).

St = 10, phi = 0.15 at the default time step (``dt_rule="accuracy"``), boxes L = 48 (N = 3960),
L = 152 (127 k) and L = 304 (1.0 M) by default, each in a fresh process so that the peak resident
memory (``ru_maxrss``) is that of one size: init, a warm-up of ``--warm`` steps, then
``--steps`` timed steps (ns per particle-step, CPU time). Prints one JSON line per size.

The start is Maxwellian at ``--T0`` (default 40, the steady T of this point at L = 48 is 40.7), so
that the timed steps see the steady collision rate (about 1.3 collisions and shell events per
particle per step). ``--T0 0`` is a cold start: the timed steps then fall in the early transient
(few collisions), where the cost is that of the per-step passes alone (the numbers of 0.3.0).

Usage: python benchmarks/engine_million.py [--L 48 152 304] [--steps 20] [--warm 16] [--T0 40]
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time


def one(L: float, steps: int, warm: int, T0: float) -> dict:
    from sheardiff.params import BYTES_PER_PARTICLE, SimParams
    from sheardiff.sim import engine

    p = SimParams(St=10.0, phi=0.15, L=L, seed=0, T0=T0)
    t0 = time.perf_counter()
    s = engine.init(p)
    t_init = time.perf_counter() - t0
    s = engine.advance(s, p, warm, copy=False)
    c0, n0, sh0 = time.process_time(), s.n_collisions, s.n_shell
    s = engine.advance(s, p, steps, copy=False)
    cpu = time.process_time() - c0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    return dict(L=L, N=p.N, T0=T0, dt=p.dt, init_s=round(t_init, 2), steps=steps,
                events_per_particle_step=round((s.n_collisions - n0 + s.n_shell - sh0) / (steps * p.N), 3),
                ns_per_particle_step=round(cpu / (steps * p.N) * 1e9, 1),
                us_per_collision=round(cpu / max(1, s.n_collisions - n0) * 1e6, 3),
                peak_rss_GB=round(rss / 1e9, 3), bytes_per_particle=round(rss / p.N),
                estimated_bytes_per_particle=BYTES_PER_PARTICLE)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--L", type=float, nargs="+", default=[48.0, 152.0, 304.0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--warm", type=int, default=16)
    ap.add_argument("--T0", type=float, default=40.0, help="initial T (0 = cold start)")
    ap.add_argument("--one", type=float, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.one is not None:
        print(json.dumps(one(a.one, a.steps, a.warm, a.T0)), flush=True)
        return
    for L in a.L:
        subprocess.run([sys.executable, __file__, "--one", str(L), "--steps", str(a.steps), "--warm", str(a.warm),
                        "--T0", str(a.T0)], check=True)


if __name__ == "__main__":
    main()
