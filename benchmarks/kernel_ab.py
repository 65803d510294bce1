"""Kernel cost of two source trees on the same states, alternately (a script, not a test).

For each ``St:phi[:L[:window]]`` point a steady state is made once (``engine.init`` and ``--warm`` time
units at the accuracy-rule dt, seed 0) and kept in ``--state-dir`` without its book-keeping
(neighbour list, permutation), so that every tree starts from the same positions, velocities and
displacements and rebuilds its own lists. Each tree then runs ``engine.advance`` over
``--window`` time units from that state, best of ``--repeat`` (process CPU time), in its own
process (``PYTHONPATH=<tree>/src``), the trees alternating ``--rounds`` times. Printed per point
and tree: CPU milliseconds per simulated time unit and microseconds per collision, and the
collisions, so that a change that moves the trajectory shows.

With ``--integrator exact`` the
timed window runs exact flights at their own dt from the same (split-warmed) state.

Usage: python benchmarks/kernel_ab.py --trees OLD_TREE NEW_TREE [--cases 10:0.3:48:2 10:0.15
       5:0.15:48:10 1:0.05:48:40 10:0.15:96:1] [--warm 40] [--window 5] [--repeat 3] [--rounds 2]
       [--integrator split|exact]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

DEFAULT_CASES = ["10:0.3:48:2", "10:0.15", "5:0.15:48:10", "1:0.05:48:40", "10:0.15:96:1"]

_CHILD = r"""
import json, math, os, pickle, sys, time
from sheardiff.params import SimParams
from sheardiff.sim import engine
St, phi, L, warm, window, repeat, path, integrator = sys.argv[1:9]
St, phi, L, warm, window, repeat = float(St), float(phi), float(L), float(warm), float(window), int(repeat)
p = SimParams(phi=phi, St=St, L=L, seed=0)
if os.path.exists(path):
    s = pickle.load(open(path, "rb"))
else:
    s = engine.advance(engine.init(p), p, int(round(warm / p.dt)))
    s.nlist = None
    s.perm = None
    s.list_geometry = None
    pickle.dump(s, open(path, "wb"))
if integrator != "split":  # the same warmed state, run on with the other integrator at its own dt
    p = SimParams(phi=phi, St=St, L=L, seed=0, integrator=integrator)
    s = engine.restep(s, p.dt)
n = max(1, int(round(window / p.dt)))
engine.advance(s, p, 1)  # compile or load the kernels, untimed
best = math.inf
for _ in range(repeat):
    c0 = time.process_time()
    s2 = engine.advance(s, p, n)
    best = min(best, time.process_time() - c0)
nc = s2.n_collisions - s.n_collisions
print(json.dumps(dict(N=s.N, ms_per_time=1e3 * best / (n * p.dt), us_per_coll=1e6 * best / max(nc, 1), collisions=nc)))
"""


def _run(tree, case, args, state_dir):
    St, phi, *rest = case.split(":")
    L = rest[0] if rest else "48"
    window = rest[1] if len(rest) > 1 else str(args.window)
    path = os.path.join(state_dir, f"state_{St}_{phi}_{L}_{args.warm}.pkl")
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.abspath(tree), "src"))
    out = subprocess.run([sys.executable, "-c", _CHILD, St, phi, L, str(args.warm), window,
                          str(args.repeat), path, args.integrator], env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{tree}, {case}: the child failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trees", nargs=2, required=True, metavar=("OLD", "NEW"))
    ap.add_argument("--cases", nargs="*", default=DEFAULT_CASES)
    ap.add_argument("--warm", type=float, default=40.0)
    ap.add_argument("--window", type=float, default=5.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--state-dir", default=None)
    ap.add_argument("--integrator", default="split", choices=("split", "exact"),
                    help="integrator of the timed window (the warm-up is always split)")
    args = ap.parse_args()
    state_dir = args.state_dir or tempfile.mkdtemp(prefix="kernel_ab_")
    os.makedirs(state_dir, exist_ok=True)
    print("| point | N | tree | ms per time unit | us per collision | collisions |")
    print("|---|---|---|---|---|---|")
    for case in args.cases:
        for r in range(args.rounds):
            for label, tree in zip(("old", "new"), args.trees):
                res = _run(tree, case, args, state_dir)
                print(f"| {case} | {res['N']} | {label} ({os.path.basename(os.path.abspath(tree))}) | "
                      f"{res['ms_per_time']:.2f} | {res['us_per_coll']:.3f} | {res['collisions']} |", flush=True)


if __name__ == "__main__":
    main()
