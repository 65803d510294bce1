"""Bias of the split integrator at its accuracy-rule dt, measured against exact flights (a script).

Exact flights under drag (``integrator="exact"``) have no time-step error, so they are the
reference the kick-drift-kick splitting can be checked against without the paper's tiny steps.
For each ``St:phi`` and seed at L = 48: a warmed state (``--warm`` time units with the split
engine), then ``--window`` time units from that same state with each integrator; the granular
temperature ``T = <C^2>/3`` (all particles, every 0.125 time units) is averaged in 10 blocks.
Prints T and its block error for both, their relative difference, and the collision rate.

Usage: python benchmarks/split_bias.py [--cases 10:0.30 5:0.30 3.5:0.30] [--seeds 0 1] [--window 150] [--warm 80]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np

from sheardiff.params import SimParams
from sheardiff.sim import engine


def _window(s, p, window):
    s = engine.restep(s, p.dt)  # the integrator's dt, stretched to whole steps of the warmed time
    p = dataclasses.replace(p, tau_p=None, dt=s.dt)
    every = max(1, int(round(0.125 / p.dt)))
    n = int(round(window / (every * p.dt))) // 10 * 10
    T, n0 = [], s.n_collisions
    for _ in range(n):
        s = engine.advance(s, p, every)
        T.append(float((s.peculiar_velocity(p.shear_rate) ** 2).mean()))
    blocks = np.array(T).reshape(10, -1).mean(axis=1)
    rate = 2.0 * (s.n_collisions - n0) / (p.N * n * every * p.dt)
    return float(blocks.mean()), float(blocks.std(ddof=1) / math.sqrt(10)), rate


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["10:0.30", "5:0.30", "3.5:0.30", "10:0.15", "5:0.15"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--warm", type=float, default=80.0)
    ap.add_argument("--window", type=float, default=150.0)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    rows = []
    for case in a.cases:
        St, phi = (float(v) for v in case.split(":"))
        for seed in a.seeds:
            p = SimParams(St=St, phi=phi, L=a.L, seed=seed)
            s = engine.advance(engine.init(p), p, int(round(a.warm / p.dt)))
            s.nlist = None
            out = {}
            for integrator in ("split", "exact"):
                q = dataclasses.replace(p, tau_p=None, dt=None, integrator=integrator)
                out[integrator] = _window(s, q, a.window)
            (Ts, es, rs), (Te, ee, re) = out["split"], out["exact"]
            row = dict(St=St, phi=phi, seed=seed, T_split=Ts, err_split=es, T_exact=Te, err_exact=ee,
                       rel=Ts / Te - 1, sigma=(Ts - Te) / math.hypot(es, ee), rate_split=rs, rate_exact=re)
            rows.append(row)
            print(f"St {St:g} phi {phi:g} seed {seed}: split {Ts:.4g} +- {es:.2g}, exact {Te:.4g} +- {ee:.2g}: "
                  f"{100 * row['rel']:+.2f} % ({row['sigma']:+.1f} sigma); collisions/particle/time "
                  f"{rs:.4g} vs {re:.4g}", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
