"""Engine cost per collision against the time step (a script, not a test).

For each (St, phi) at L = 48: init, warm up past the transient, then time ``advance`` (the
kernel, plus its O(N) gather/scatter) over the same strain window from the same warmed state for
several time steps: the paper rule (``dt_factor = 50``), ``tau_p/10`` and ``tau_p/20``. Prints
microseconds per collision (wall and process CPU: the machine may be shared), collisions per
particle per step, global rebuilds and shell events
per step and the temperature ``T = mean of C_i^2`` over particles and axes (as in
``benchmarks/engine.py``). Run it against another checkout with
``PYTHONPATH=/path/to/src python benchmarks/engine_dt.py`` to compare engines in one session.

Usage: python benchmarks/engine_dt.py [--cases 5:0.15 10:0.30 1:0.05] [--L 48] [--strain 2]
       [--warm-strain 10] [--repeat 1] [--T-strain 0]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

from sheardiff import settings
from sheardiff.params import SimParams
from sheardiff.sim import engine


def _rule_dt(p):
    return float(settings.time_step(St=p.St, tau_p=p.tau_p, phi=p.phi, e=p.e, shear_rate=p.shear_rate, T0=p.T0, rule="paper"))  # the paper rule


def _restep(s, dt):
    """The state going on with time step ``dt``: ``engine.restep`` (dt stretched so that the time
    stays a whole number of steps); engines before 0.5.0 lack it and only get ``dt`` set (their
    time then jumps to ``step * dt``, moving the Lees-Edwards offset once)."""
    if hasattr(engine, "restep"):
        return engine.restep(s, dt)
    s = s.copy()
    s.dt = dt
    return s


def _temperature(s, shear_rate=1.0):
    C = s.peculiar_velocity(shear_rate)
    return float((C**2).mean())


def bench_case(St, phi, L, warm_strain, strain, repeat, T_strain):
    p = SimParams(phi=phi, St=St, L=L, seed=0)
    s = engine.init(p)
    dts = {"rule": _rule_dt(p), "tau_p/20": p.tau_p / 20.0, "tau_p/10": p.tau_p / 10.0}
    s.dt = dts["tau_p/20"]
    engine.advance(s, p, 1)  # load compiled kernels
    s = engine.advance(s, p, int(round(warm_strain / (p.shear_rate * s.dt))))
    rows = []
    for name, dt in dts.items():
        s0 = _restep(s, dt)
        dt = s0.dt
        n = max(1, int(round(strain / (p.shear_rate * dt))))
        wall = cpu = math.inf
        for _ in range(max(1, repeat)):
            t0 = time.perf_counter()
            c0 = time.process_time()
            s1 = engine.advance(s0, p, n)
            cpu = min(cpu, time.process_time() - c0)
            wall = min(wall, time.perf_counter() - t0)
        nc = s1.n_collisions - s0.n_collisions
        row = dict(St=St, phi=phi, N=p.N, dt_name=name, dt=dt, steps=n, wall_s=wall,
                   us_per_coll=wall / max(nc, 1) * 1e6, cpu_us_per_coll=cpu / max(nc, 1) * 1e6,
                   ns_per_particle_step=wall / (n * p.N) * 1e9,
                   coll_per_particle_per_step=2.0 * nc / (p.N * n),
                   rebuilds_per_step=(s1.n_rebuilds - s0.n_rebuilds) / n,
                   shell_per_step=(getattr(s1, "n_shell", 0) - getattr(s0, "n_shell", 0)) / n,
                   T=_temperature(s1), max_overlap=s1.max_overlap)
        rows.append(row)
        print(json.dumps(row), flush=True)
    if T_strain > 0:
        s = _restep(s, dts["rule"])
        every = max(1, int(round(0.5 / (p.shear_rate * s.dt))))
        Ts = []
        t0 = time.perf_counter()
        for _ in range(int(round(T_strain / 0.5))):
            s = engine.advance(s, p, every)
            Ts.append(_temperature(s))
        nb = 10
        m = len(Ts) // nb * nb
        blocks = [sum(Ts[k * m // nb:(k + 1) * m // nb]) / (m // nb) for k in range(nb)]
        mean = sum(blocks) / nb
        err = math.sqrt(sum((b - mean) ** 2 for b in blocks) / (nb - 1) / nb)
        print(json.dumps(dict(St=St, phi=phi, steady_T=mean, steady_T_err=err, T_strain=T_strain,
                              dt=s.dt, wall_s=time.perf_counter() - t0)), flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", nargs="+", default=["5:0.15", "10:0.30", "1:0.05"])
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--warm-strain", type=float, default=10.0)
    ap.add_argument("--strain", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--T-strain", type=float, default=0.0, help="also average steady T over this strain")
    a = ap.parse_args(argv)
    print(f"engine: {engine.__file__}", flush=True)
    for case in a.cases:
        St, phi = (float(v) for v in case.split(":"))
        bench_case(St, phi, a.L, a.warm_strain, a.strain, a.repeat, a.T_strain)


if __name__ == "__main__":
    sys.exit(main())
