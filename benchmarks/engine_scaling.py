"""Engine cost against N, with and without spatial sorting (a script, not a test).

St = 10, phi = 0.15 (default) in boxes L = 48, 96, 192 (N = 3960, 31.7k, 253k): init, a short
warm-up at dt = tau_p/20, then ``--rule-steps`` steps at the paper's time step (ns per
particle-step) and ``--strain`` of strain at dt = tau_p/10 (us per collision), each with the
particles sorted in cell order at every global rebuild (``engine.SORT = True``, the default) and
without (``False``), from the same warmed state.

Usage: python benchmarks/engine_scaling.py [--L 48 96 192] [--St 10] [--phi 0.15]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

from sheardiff import settings
from sheardiff.params import SimParams
from sheardiff.sim import engine


def _rule_dt(p):
    return float(settings.time_step(St=p.St, tau_p=p.tau_p, phi=p.phi, e=p.e, shear_rate=p.shear_rate, T0=p.T0, rule="paper"))  # the paper rule


def case(L, St, phi, warm_strain, rule_steps, strain):
    p = SimParams(phi=phi, St=St, L=L, seed=0)
    t0 = time.perf_counter()
    s = engine.init(p)
    t_init = time.perf_counter() - t0
    s.dt = p.tau_p / 20.0
    s = engine.advance(s, p, max(1, int(round(warm_strain / (p.shear_rate * s.dt)))))
    out = []
    for sort in (True, False):
        engine.SORT = sort
        a = s.copy()
        if not sort:  # back to the original (random) particle order, kept from now on
            a.perm, a.nlist = None, None
        a = engine.restep(a, _rule_dt(p))
        a = engine.advance(a, p, 2)  # (a global rebuild in this ordering)
        t0 = time.perf_counter()
        b = engine.advance(a, p, rule_steps)
        w_rule = time.perf_counter() - t0
        c = s.copy()
        if not sort:
            c.perm, c.nlist = None, None
        c = engine.restep(c, p.tau_p / 10.0)
        c = engine.advance(c, p, 1)
        n = max(1, int(round(strain / (p.shear_rate * c.dt))))
        t0 = time.perf_counter()
        d = engine.advance(c, p, n)
        w_big = time.perf_counter() - t0
        row = dict(L=L, N=p.N, St=St, phi=phi, sort=sort, init_s=t_init,
                   rule_ns_per_particle_step=w_rule / (rule_steps * p.N) * 1e9,
                   rule_us_per_coll=w_rule / max(1, b.n_collisions - a.n_collisions) * 1e6,
                   tau10_us_per_coll=w_big / max(1, d.n_collisions - c.n_collisions) * 1e6)
        out.append(row)
        print(json.dumps(row), flush=True)
    engine.SORT = True
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--L", type=float, nargs="+", default=[48.0, 96.0, 192.0])
    ap.add_argument("--St", type=float, default=10.0)
    ap.add_argument("--phi", type=float, default=0.15)
    ap.add_argument("--warm-strain", type=float, default=3.0)
    ap.add_argument("--rule-steps", type=int, default=40)
    ap.add_argument("--strain", type=float, default=1.0)
    a = ap.parse_args(argv)
    for L in a.L:
        case(L, a.St, a.phi, a.warm_strain, a.rule_steps, a.strain)


if __name__ == "__main__":
    sys.exit(main())
