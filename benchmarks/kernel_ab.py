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
timed window runs exact flights at their own dt from the same (split-warmed) state. ``--T0``
starts the warm-up from a Maxwellian at that temperature instead of at rest (at the steady T the
transient is skipped: St 10, phi 0.15 needs ``--T0 40 --warm 5`` instead of tens of time units, which
matters at L 192-304).

``--paired``: on a shared 2-core machine a core's speed moves by 15-40 % within minutes, so trees
run one after the other compare machine moments as much as code. With ``--paired`` each round
runs the two trees *at the same time*, each pinned to one core (``taskset``), the cores swapped
the next round; the summary per point is the geometric mean of the rounds' ratios new/old,
which over an even number of rounds cancels a steady speed difference between the two cores.
The two runs share the L3 and the memory bus, so absolute costs at large N are higher than in a
run alone; the ratio is what it measures.

Usage: python benchmarks/kernel_ab.py --trees OLD_TREE NEW_TREE [--cases 10:0.3:48:2 10:0.15
       5:0.15:48:10 1:0.05:48:40 10:0.15:96:1] [--warm 40] [--window 5] [--repeat 3] [--rounds 2]
       [--integrator split|exact] [--T0 0] [--paired]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

DEFAULT_CASES = ["10:0.3:48:2", "10:0.15", "5:0.15:48:10", "1:0.05:48:40", "10:0.15:96:1"]

_CHILD = r"""
import json, math, os, pickle, sys, time
from sheardiff.params import SimParams
from sheardiff.sim import engine
St, phi, L, warm, window, repeat, path, integrator, T0 = sys.argv[1:10]
St, phi, L, warm, window, repeat, T0 = float(St), float(phi), float(L), float(warm), float(window), int(repeat), float(T0)
p = SimParams(phi=phi, St=St, L=L, seed=0, T0=T0)
if os.path.exists(path):
    s = pickle.load(open(path, "rb"))
else:
    s = engine.advance(engine.init(p), p, int(round(warm / p.dt)))
    s.nlist = None
    s.perm = None
    s.list_geometry = None
    pickle.dump(s, open(path, "wb"))
if integrator != "split":  # the same warmed state, run on with the other integrator at its own dt
    p = SimParams(phi=phi, St=St, L=L, seed=0, T0=T0, integrator=integrator)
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


def _start(tree, case, args, state_dir, core=None):
    """The child process of one tree on one point (pinned to ``core`` when given)."""
    St, phi, *rest = case.split(":")
    L = rest[0] if rest else "48"
    window = rest[1] if len(rest) > 1 else str(args.window)
    path = os.path.join(state_dir, f"state_{St}_{phi}_{L}_{args.warm}_T0{args.T0:g}.pkl")
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.abspath(tree), "src"))
    pin = [] if core is None else ["taskset", "-c", str(core)]
    return subprocess.Popen([*pin, sys.executable, "-c", _CHILD, St, phi, L, str(args.warm), window,
                             str(args.repeat), path, args.integrator, str(args.T0)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _result(proc, tree, case):
    out, err = proc.communicate()
    if proc.returncode != 0:
        raise SystemExit(f"{tree}, {case}: the child failed:\n{err[-2000:]}")
    return json.loads(out.strip().splitlines()[-1])


def _with(args, **changes):
    """``args`` with some fields changed."""
    return argparse.Namespace(**{**vars(args), **changes})


def _row(case, label, tree, res, core=None):
    where = "" if core is None else f", core {core}"
    print(f"| {case} | {res['N']} | {label} ({os.path.basename(os.path.abspath(tree))}{where}) | "
          f"{res['ms_per_time']:.2f} | {res['us_per_coll']:.3f} | {res['collisions']} |", flush=True)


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
    ap.add_argument("--T0", type=float, default=0.0, help="temperature of the Maxwellian start (0: at rest)")
    ap.add_argument("--paired", action="store_true",
                    help="run the two trees at once, one per core, the cores swapped each round")
    args = ap.parse_args()
    if args.paired and args.rounds % 2:
        ap.error("--paired needs an even --rounds (each tree on each core equally often)")
    state_dir = args.state_dir or tempfile.mkdtemp(prefix="kernel_ab_")
    os.makedirs(state_dir, exist_ok=True)
    print("| point | N | tree | ms per time unit | us per collision | collisions |")
    print("|---|---|---|---|---|---|")
    ratios = {}
    for case in args.cases:
        if args.paired:  # the state first, once, so that both trees read the same file
            _result(_start(args.trees[1], case, _with(args, repeat=1), state_dir), args.trees[1], case)
        for r in range(args.rounds):
            if args.paired:
                cores = (0, 1) if r % 2 == 0 else (1, 0)
                procs = [_start(tree, case, args, state_dir, core) for tree, core in zip(args.trees, cores)]
                old, new = (_result(p, tree, case) for p, tree in zip(procs, args.trees))
                for label, tree, res, core in zip(("old", "new"), args.trees, (old, new), cores):
                    _row(case, label, tree, res, core)
                ratios.setdefault(case, []).append(new["ms_per_time"] / old["ms_per_time"])
            else:
                for label, tree in zip(("old", "new"), args.trees):
                    _row(case, label, tree, _result(_start(tree, case, args, state_dir), tree, case))
    for case, v in ratios.items():
        # the geometric mean over an even number of rounds cancels a steady difference between the cores
        print(f"{case}: new/old {statistics.geometric_mean(v):.3f} (geometric mean of {len(v)} paired rounds, "
              f"{min(v):.3f}-{max(v):.3f})")



if __name__ == "__main__":
    main()
