#!/usr/bin/env python
"""The samplers in a second thread beside the engine, against one thread, on whole runs.

``Simulation.run(analysis_thread=True)`` lets the samplers take the samples of one kernel call
while the engine (its kernel releases the GIL) computes the next. For each ``St:phi`` point the
script runs ``sheardiff.simulate`` at its defaults (L = 48, 600 collisions per particle) in one
thread and in two, alternating ``--repeat`` times, and prints the wall and CPU times, the best
wall-time ratio, the kernel's share of the one-thread run (``engine.run_steps`` timed by
wrapping it) and whether the summaries are identical (they must be: same samples, same order).

    python benchmarks/analysis_thread.py                        # St 5 phi 0.15, St 1 phi 0.05, St 10 phi 0.30
    python benchmarks/analysis_thread.py --cases 5:0.15 --repeat 3
    python benchmarks/analysis_thread.py --cases 5:0.15 --L 16 --collisions-per-particle 50 --repeat 1  # smoke

On a machine where another process uses the second core the two-thread run gains nothing (the
same work, one core); read the CPU column too.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))


def _run(inputs, threaded):
    import sheardiff

    w0, c0 = time.perf_counter(), time.process_time()
    res = sheardiff.simulate(analysis_thread=threaded, **inputs)
    return res, time.perf_counter() - w0, time.process_time() - c0


def _kernel_share(inputs):
    """Wall time inside ``engine.run_steps`` over the one-thread run's wall time. [-]"""
    from sheardiff.sim import engine

    inner, spent = engine.run_steps, [0.0]

    def timed(*a, **k):
        t = time.perf_counter()
        try:
            return inner(*a, **k)
        finally:
            spent[0] += time.perf_counter() - t

    engine.run_steps = timed
    try:
        _, wall, _ = _run(inputs, False)
    finally:
        engine.run_steps = inner
    return spent[0] / wall, wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="+", default=["5:0.15", "1:0.05", "10:0.30"], metavar="ST:PHI")
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--collisions-per-particle", type=float, default=600.0)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--json", default=None, help="write the rows to this file")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    from sheardiff.result import to_json
    from sheardiff.simulation import usable_cores

    print(f"usable cores {usable_cores()}, load average {os.getloadavg()[0]:.2f}")
    _run(dict(St=5.0, phi=0.15, L=12.0, collisions_per_particle=20.0), True)  # compile / cache load
    rows = []
    for case in args.cases:
        St, phi = (float(v) for v in case.split(":"))
        inputs = dict(St=St, phi=phi, L=args.L, collisions_per_particle=args.collisions_per_particle)
        share, wall_k = _kernel_share(inputs)
        walls = {False: [], True: []}
        cpus = {False: [], True: []}
        keys = set()
        for _ in range(args.repeat):
            for threaded in (False, True):
                res, w, c = _run(inputs, threaded)
                walls[threaded].append(w)
                cpus[threaded].append(c)
                s = res.summary()
                for k in ("wall_time_s", "resumed_from_time"):
                    s.pop(k, None)
                keys.add(to_json(s))
        row = dict(St=St, phi=phi, L=args.L, N=res.summary()["N"], kernel_share_one_thread=share,
                   one_thread_wall_s=walls[False], two_threads_wall_s=walls[True],
                   one_thread_cpu_s=cpus[False], two_threads_cpu_s=cpus[True],
                   speedup_best_wall=min(walls[False]) / min(walls[True]), identical=len(keys) == 1)
        rows.append(row)
        print(f"St {St:g} phi {phi:g} (N {row['N']}): kernel {100 * share:.0f} % of one thread's {wall_k:.2f} s; "
              f"wall one thread {' '.join(f'{w:.2f}' for w in walls[False])} s, two "
              f"{' '.join(f'{w:.2f}' for w in walls[True])} s -> {row['speedup_best_wall']:.2f}x; "
              f"CPU {min(cpus[False]):.2f} / {min(cpus[True]):.2f} s; identical summaries: {row['identical']}",
              flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0 if all(r["identical"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
