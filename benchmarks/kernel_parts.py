"""Where the kernel's time goes: per-step passes, global rebuilds and events (a script, not a test).

For each ``St:phi`` point at L = 48 (seed 0): ``engine.init``, ``--warm`` time units at the
accuracy-rule dt, then ``engine.advance`` over ``--window`` time units from that state (best of
``--repeat``). The same warmed state's kernel records are then used to time, in isolation,

- one per-step pass (one per step and one per sub-drift of a cut step): a drift of zero length (``collide.drift`` with ``h = 1e-12``: every
  particle's shell time, every listed pair once, the calendar built, every particle flown to the
  end) plus the step's closing pass (``engine._close_step``: wrap, half kicks);
- one global rebuild (``engine._global_rebuild``: spatial sort, gathers, every row afresh).

Printed per point: CPU milliseconds per unit time of the whole advance, collisions per unit time,
microseconds per collision, and the shares of the per-step passes (steps per unit time x one
pass) and of the rebuilds (rebuilds per unit time x one rebuild); the rest is the event loop
(collisions, shell events, stale events). The isolated timings run on warm caches, so the
shares are estimates (they can add up to more than 100 % at points with few events).

To compare two trees run it with ``PYTHONPATH=<tree>/src`` for each, alternately.

Usage: python benchmarks/kernel_parts.py [--cases 1:0.05 1:0.2 5:0.15 10:0.3] [--warm 30]
       [--window 10] [--repeat 3]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

DEFAULT_CASES = ["1:0.05", "1:0.2", "3.5:0.15", "5:0.15", "10:0.05", "10:0.3"]


def _rebuild_of(engine):
    """``engine._global_rebuild`` of this tree as ``f(p, nl, cfg, acc, t)`` (0.6.6 added the choice
    of a new strain horizon as a sixth argument: True, as at a step start)."""
    import inspect

    f = engine._global_rebuild
    if len(inspect.signature(f.py_func).parameters) > 5:
        return lambda p, nl, cfg, acc, t: f(p, nl, cfg, acc, t, True)
    return f


def _records(s, p):
    from sheardiff.sim import engine
    from sheardiff.sim.records import Accumulators, Particles

    N = s.N
    perm = s.perm
    parts = Particles(x=s.x[perm], v=s.v[perm], disp=s.disp[perm], perm=perm.copy(),
                      count=np.zeros(N, dtype=np.int64), collisions=s.collisions[perm], tl=np.zeros(N),
                      last_collision=s.last_collision[perm], last_partner=s.last_partner[perm])
    one = lambda dtype=np.int64: np.zeros(1, dtype=dtype)  # noqa: E731
    acc = Accumulators(virial=np.zeros((3, 3)), energy_loss=np.zeros(1), max_overlap=np.zeros(1),
                       n_collisions=one(), n_rebuilds=one(), n_shell=one(), n_subdrifts=one(), n_overflows=one(),
                       n_tc_elastic=one(), n_encounters=one())
    return engine.kernel_config(s, p), parts, acc


def _best(f, repeat, inner):
    f()
    best = np.inf
    for _ in range(repeat):
        c0 = time.process_time()
        for _ in range(inner):
            f()
        best = min(best, (time.process_time() - c0) / inner)
    return best


def bench_case(St, phi, L, warm, window, repeat):
    from sheardiff.params import SimParams
    from sheardiff.sim import collide, engine
    from sheardiff.sim.records import new_log

    p = SimParams(phi=phi, St=St, L=L, seed=0)
    s = engine.init(p)
    s = engine.advance(s, p, max(1, int(round(warm / p.dt))))
    n = max(1, int(round(window / p.dt)))
    cpu = np.inf
    for _ in range(max(1, repeat)):
        c0 = time.process_time()
        s1 = engine.advance(s, p, n)
        cpu = min(cpu, time.process_time() - c0)
    T = n * p.dt
    n_coll = s1.n_collisions - s.n_collisions
    rebuilds = (s1.n_rebuilds - s.n_rebuilds) / T
    cfg, parts, acc = _records(s, p)
    nl = _rebuild_of(engine)(parts, s.nlist, cfg, acc, s.time)
    t_rebuild = _best(lambda: _rebuild_of(engine)(parts, nl, cfg, acc, s.time), repeat, 10)
    cal = collide.new_calendar(s.N)
    cand = np.empty(s.N, dtype=np.int64)
    log = new_log(0)
    t_pass = _best(lambda: collide.drift(parts, nl, cfg, acc, log, 1e-12, s.time, 0.5 * p.dt, cal, cand), repeat, 50)
    t_close = _best(lambda: engine._close_step(parts.x, parts.v, 0.0, cfg.L, cfg.gamma, cfg.decay_half, True),
                    repeat, 50)
    per_time = cpu / T
    return dict(St=St, phi=phi, N=s.N, dt=p.dt, nn=float(nl.nn.mean()), ms_per_time=per_time * 1e3,
                coll_per_time=n_coll / T, us_per_coll=cpu / max(n_coll, 1) * 1e6,
                pass_us=(t_pass + t_close) * 1e6,
                # one pass per step and one per cut drift (a horizon shorter than a step, 0.6.6)
                pass_share=(t_pass + t_close) * (n + s1.n_subdrifts - s.n_subdrifts) / T / per_time,
                rebuild_us=t_rebuild * 1e6, rebuilds_per_time=rebuilds, rebuild_share=t_rebuild * rebuilds / per_time,
                shell_per_coll=(s1.n_shell - s.n_shell) / max(n_coll, 1))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=DEFAULT_CASES, help="St:phi points")
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--warm", type=float, default=30.0, help="warm-up, time units")
    ap.add_argument("--window", type=float, default=10.0, help="timed window, time units")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    print("| St | phi | N | nn | ms/time | coll/time | us/coll | per-step pass (us) | passes | rebuild (us) "
          "| rebuilds/time | rebuilds | shell/coll |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for case in a.cases:
        St, phi = (float(v) for v in case.split(":"))
        r = bench_case(St, phi, a.L, a.warm, a.window, a.repeat)
        print(f"| {St:g} | {phi:g} | {r['N']} | {r['nn']:.1f} | {r['ms_per_time']:.1f} | {r['coll_per_time']:.0f} "
              f"| {r['us_per_coll']:.2f} | {r['pass_us']:.0f} | {100 * r['pass_share']:.0f} % | {r['rebuild_us']:.0f} "
              f"| {r['rebuilds_per_time']:.1f} | {100 * r['rebuild_share']:.0f} % | {r['shell_per_coll']:.2f} |",
              flush=True)


if __name__ == "__main__":
    main()
