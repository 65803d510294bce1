"""Where a whole run's time goes beside the kernel, for one or more source trees (a script, not a test).

For each ``St:phi`` point, ``sheardiff.simulate(St, phi, start="theory", analysis_thread=False)``
(L 48, 600 collisions per particle) runs in a fresh process per tree (``PYTHONPATH=<tree>/src``; the
trees alternate ``--rounds`` times), after a small warm-up run that loads the numba caches. Timers
wrapped around ``engine.run_steps`` (the kernel), ``engine.advance`` (minus the kernel: the
gathers, scatters and records around it), ``Simulation._frames`` and every sampler's
``sample_batch`` split the run's wall time; "other" is the rest (the transient record, the stopping
rules, the final analysis). T, D22 and the collisions are printed so that a change that moves the
results shows. ``--correlator`` also times the multi-tau correlator's inner kernel alone
(``_accumulate_level``, 16 lags, ns per lag and particle) at M = 1320, 3960 and 7921.

Usage: python benchmarks/samplers.py [--trees OLD_TREE .] [--cases 1:0.05 1:0.3 5:0.15] [--rounds 2]
       [--correlator]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

_CHILD = r"""
import collections, json, sys, time, warnings
warnings.simplefilter("ignore")
import sheardiff
from sheardiff import simulation as S
from sheardiff.sim import engine as E
import sheardiff.samplers as SM
acc = collections.defaultdict(float)
def wrap(obj, name, key):
    f = getattr(obj, name)
    def timed(*a, **k):
        t = time.perf_counter(); r = f(*a, **k); acc[key] += time.perf_counter() - t; return r
    setattr(obj, name, timed)
wrap(E, "run_steps", "kernel"); wrap(E, "advance", "advance"); wrap(S.Simulation, "_frames", "frames")
for cls in (SM.KineticStress, SM.Collisions, SM.Agitation, SM.Diffusion, SM.VelocityPDF, SM.Profiles):
    wrap(cls, "sample_batch", cls.__name__)
St, phi = float(sys.argv[1]), float(sys.argv[2])
sheardiff.simulate(St=St, phi=phi, L=16, collisions_per_particle=5, start="theory")
acc.clear()
w = time.perf_counter()
r = sheardiff.simulate(St=St, phi=phi, start="theory", analysis_thread=False)
total = time.perf_counter() - w
acc["advance"] -= acc["kernel"]
s = r.summary()
out = dict(acc, total=total, other=total - sum(acc.values()), T=s["T"], D22=s["D"][1][1],
           collisions=s["total_collisions"])
print(json.dumps(out))
"""

_CORRELATOR = r"""
import time, numpy as np
from sheardiff.analysis.multitau import _accumulate_level
B, G = 16, 8
for M in (1320, 3960, 7921):
    rng = np.random.default_rng(0)
    rp, rc = rng.normal(size=(B, 3, M)), rng.normal(size=(B, 3, M))
    spp, spc, scc = np.zeros((B, G, 3, 3)), np.zeros((B, G, 3, 3)), np.zeros((B, G, 3, 3))
    _accumulate_level(rp, rc, 3, 0, 15, G, spp, spc, scc)
    best = []
    for rep in range(7):
        t = time.perf_counter()
        for i in range(100):
            _accumulate_level(rp, rc, i % B, 0, 15, G, spp, spc, scc)
        best.append((time.perf_counter() - t) / 100 / (16 * M) * 1e9)
    print(f"  M = {M}: {np.median(best):.2f} ns per lag and particle (median of 7)")
"""

KEYS = ("kernel", "advance", "frames", "KineticStress", "Diffusion", "VelocityPDF", "Profiles", "other")


def _env(tree):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.join(os.path.abspath(tree), "src")
    return env


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trees", nargs="+", default=["."], help="source trees (each with src/sheardiff)")
    ap.add_argument("--cases", nargs="+", default=["1:0.05", "1:0.3", "5:0.15"], help="St:phi points")
    ap.add_argument("--rounds", type=int, default=1, help="alternating rounds over the trees")
    ap.add_argument("--correlator", action="store_true", help="also time the correlator's kernel alone")
    a = ap.parse_args(argv)
    for case in a.cases:
        St, phi = case.split(":")
        print(f"St {St}, phi {phi}: wall seconds of one run, split")
        print("  tree  " + "  ".join(f"{k:>13s}" for k in ("total",) + KEYS) + "   T, D22, collisions")
        for _ in range(a.rounds):
            for tree in a.trees:
                res = subprocess.run([sys.executable, "-c", _CHILD, St, phi], env=_env(tree), capture_output=True,
                                     text=True, check=True)
                d = json.loads(res.stdout.strip().splitlines()[-1])
                print(f"  {tree:5s} " + "  ".join(f"{d.get(k, 0.0):13.2f}" for k in ("total",) + KEYS)
                      + f"   {d['T']:.6g}, {d['D22']:.6g}, {d['collisions']}")
    if a.correlator:
        for tree in a.trees:
            print(f"correlator kernel, tree {tree}:")
            res = subprocess.run([sys.executable, "-c", _CORRELATOR], env=_env(tree), capture_output=True, text=True,
                                 check=True)
            print(res.stdout.rstrip())


if __name__ == "__main__":
    main()
