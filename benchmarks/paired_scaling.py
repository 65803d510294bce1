"""Two source trees timed at once, one per core, on the same warmed states (a script, not a test).

On a shared 2-core machine the speed of a core moves by 15-40 % within minutes, so timings of
two trees run one after the other compare machine moments as much as code. Here both trees run
*at the same time*, each pinned to one core (``taskset``), and swap cores every repetition; each
repetition gives one paired ratio per size, and their geometric mean over an even number of
repetitions cancels a steady speed difference between the two cores. Both time the same trajectory: the warmed states are
made once (``engine.init`` and ``--warm`` steps at St 10, phi 0.15 by default, Maxwellian at the
steady T) and pickled in ``--states``, and every timed round re-advances a copy of that state by
``--steps`` steps (process CPU, ns per particle-step, best round of ``--rounds``).

Running together, the two trees share the L3 cache and the memory bus, so the cost at large N is
higher than that of one run alone; the ratio new/old is what this measures.

Usage:
  python benchmarks/paired_scaling.py --old /tmp/old/src --new src [--L 48 96 192 304] [--reps 4]
      [--rounds 2] [--steps 6] [--St 10] [--phi 0.15] [--T0 40] [--warm 40] [--states DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import pickle
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _state_file(d: Path, St: float, phi: float, L: float, T0: float, warm: int) -> Path:
    return d / f"state_St{St:g}_phi{phi:g}_L{L:g}_T0{T0:g}_warm{warm}.pkl"


def child(a) -> None:
    """Inside one tree (PYTHONPATH): time every size, print one JSON line."""
    from sheardiff.params import SimParams
    from sheardiff.sim import engine

    out = {}
    for L in a.L:
        p = SimParams(St=a.St, phi=a.phi, L=L, seed=0, T0=a.T0)
        with open(_state_file(Path(a.states), a.St, a.phi, L, a.T0, a.warm), "rb") as f:
            s = pickle.load(f)
        engine.advance(s, p, 1)  # loads (or compiles) the kernel; the state is copied
        best = float("inf")
        coll = 0
        for _ in range(a.rounds):
            c0 = time.process_time()
            s1 = engine.advance(s, p, a.steps)
            cpu = time.process_time() - c0
            if cpu < best:
                best, coll = cpu, s1.n_collisions - s.n_collisions
        out[str(L)] = dict(N=p.N, ns_per_particle_step=best / (a.steps * p.N) * 1e9,
                           us_per_collision=best / max(coll, 1) * 1e6)
    print(json.dumps(out), flush=True)


def make_states(a) -> None:
    from sheardiff.params import SimParams
    from sheardiff.sim import engine

    for L in a.L:
        f = _state_file(Path(a.states), a.St, a.phi, L, a.T0, a.warm)
        if f.exists():
            continue
        p = SimParams(St=a.St, phi=a.phi, L=L, seed=0, T0=a.T0)
        t0 = time.perf_counter()
        s = engine.advance(engine.init(p), p, a.warm, copy=False)
        with open(f, "wb") as fh:
            pickle.dump(s, fh)
        print(f"state L {L:g} (N {p.N}) made in {time.perf_counter() - t0:.1f} s -> {f}", flush=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=False, help="src folder of the baseline tree")
    ap.add_argument("--new", required=False, help="src folder of the tree under test")
    ap.add_argument("--L", type=float, nargs="+", default=[48.0, 96.0, 192.0, 304.0])
    ap.add_argument("--reps", type=int, default=4, help="paired repetitions (cores swapped each time)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--St", type=float, default=10.0)
    ap.add_argument("--phi", type=float, default=0.15)
    ap.add_argument("--T0", type=float, default=40.0, help="Maxwellian start (the steady T of St 10, phi 0.15)")
    ap.add_argument("--warm", type=int, default=40, help="steps from init to the timed state")
    ap.add_argument("--states", default="/tmp/sheardiff-paired-states")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    Path(a.states).mkdir(parents=True, exist_ok=True)
    if a.child:
        child(a)
        return
    if not (a.old and a.new):
        ap.error("--old and --new (two src folders) are required")
    if a.reps % 2:
        ap.error("--reps must be even (each tree on each core equally often)")
    make_states(a)  # with whatever sheardiff this interpreter imports: both trees read the same states
    args = [sys.executable, __file__, "--child", "--L", *map(str, a.L), "--rounds", str(a.rounds), "--steps",
            str(a.steps), "--St", str(a.St), "--phi", str(a.phi), "--T0", str(a.T0), "--warm", str(a.warm),
            "--states", a.states]
    ratios = {str(L): [] for L in a.L}
    for r in range(a.reps):
        cores = (0, 1) if r % 2 == 0 else (1, 0)
        procs = [subprocess.Popen(["taskset", "-c", str(c), *args], stdout=subprocess.PIPE, text=True,
                                  env={**os.environ, "PYTHONPATH": str(Path(src).resolve())})
                 for src, c in zip((a.old, a.new), cores)]
        old, new = (json.loads(p.communicate()[0].strip().splitlines()[-1]) for p in procs)
        for L in ratios:
            ratios[L].append(new[L]["ns_per_particle_step"] / old[L]["ns_per_particle_step"])
        print(f"rep {r + 1} (old on core {cores[0]}): " + " | ".join(
            f"N {old[L]['N']}: {old[L]['ns_per_particle_step']:.0f} -> {new[L]['ns_per_particle_step']:.0f} ns"
            f" ({ratios[L][-1]:.3f})" for L in ratios), flush=True)
    # the geometric mean over an even number of repetitions cancels a steady difference between
    # the two cores (each tree ran on each core equally often)
    print("new/old per particle-step, geometric mean of the paired ratios (range): " + " | ".join(
        f"L {float(L):g}: {statistics.geometric_mean(v):.3f} ({min(v):.3f}-{max(v):.3f})" for L, v in ratios.items()))


if __name__ == "__main__":
    main()
