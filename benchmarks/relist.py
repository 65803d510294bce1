"""Cost of a shell event (re-listing inside the drift) and of a collision, on steady states (a script).

For each (St, phi) point (L 48, seed 0) the engine is brought to a steady state (``--steps``
steps from ``engine.init``); then ``engine.advance(s, p, --advance)`` from that state is timed
``--repeats`` times (the same trajectory each time): printed are the microseconds per collision
and per shell event (whole kernel, median and range) and the shell events per collision. The
re-listing alone is timed too: :func:`sheardiff.sim.nlist.relist_into` of every particle of the
steady state in turn at its strain, in one compiled loop (ns per call, median and range).

To compare two trees run this script with ``PYTHONPATH=<tree>/src`` for each, alternately.

Usage: python benchmarks/relist.py [--points 10,0.05 5,0.05 10,0.15] [--steps 300] [--advance 160]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

DEFAULT_POINTS = ["10,0.05", "5,0.05", "10,0.15"]


def _relist_all():
    """A compiled loop re-listing every particle in turn, as the drift does (:func:`relist_into`)."""
    from numba import njit

    import inspect

    from sheardiff.sim.nlist import relist_into

    if len(inspect.signature(relist_into.py_func).parameters) > 19:  # 0.6.6: the swept criterion
        @njit
        def relist_all(nl, x, disp, s, L, R, nc, cand, reach, s_hi):
            tot = 0
            for i in range(x.shape[0]):
                tot += relist_into(nl.yhat, nl.pref, nl.q, nl.nbr, nl.nn, nl.cell_of, nl.head, nl.nxt, nl.prv,
                                   nl.n_relist, nl.delta_b[0], x, disp, i, s, L, R, nc, cand, reach, s_hi)
            return tot
    else:
        @njit
        def relist_all(nl, x, disp, s, L, R, nc, cand):
            tot = 0
            for i in range(x.shape[0]):
                tot += relist_into(nl.yhat, nl.pref, nl.q, nl.nbr, nl.nn, nl.cell_of, nl.head, nl.nxt, nl.prv,
                                   nl.n_relist, nl.delta_b[0], x, disp, i, s, L, R, nc, cand)
            return tot

    return relist_all


def time_point(St, phi, L, seed, steps, n_adv, repeats):
    from sheardiff.params import SimParams
    from sheardiff.sim import engine, nlist

    p = SimParams(St=St, phi=phi, L=L, seed=seed)
    s = engine.init(p)
    s = engine.advance(s, p, steps)
    engine.advance(s, p, 2)  # compile / load
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        s2 = engine.advance(s, p, n_adv)
        ts.append(time.perf_counter() - t0)
    ts = np.array(ts)
    nc = s2.n_collisions - s.n_collisions
    ns = s2.n_shell - s.n_shell
    per_c = ts / nc * 1e6
    # the re-listing alone on the steady state (kernel order, as the engine keeps it)
    cfg = engine.kernel_config(s, p)
    nl0 = s.nlist
    x = s.x[s.perm].copy()
    disp = s.disp[s.perm].copy()
    N = x.shape[0]
    strain = p.shear_rate * (s.time - float(nl0.t_b[0]))
    cand = np.empty(N, dtype=np.int64)

    nl = nlist.grow(nl0, 2 * nl0.nbr.shape[1])  # a copy with room: no overflow while re-listing
    relist_all = _relist_all()
    # 0.6.6: the list's own cells and horizon (the adaptive horizon) and the swept criterion's window
    if hasattr(nl, "horizon"):
        R, cells = float(nl.radius[0]), int(nl.n_cells[0])
        window = (cfg.reach, nlist.list_strain_of(float(nl.horizon[0]), cfg.gamma))
    else:
        R, cells, window = cfg.radius, cfg.n_cells, ()
    relist_all(nl, x, disp, strain, cfg.L, R, cells, cand, *window)
    rl = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        relist_all(nl, x, disp, strain, cfg.L, R, cells, cand, *window)
        rl.append((time.perf_counter() - t0) / N * 1e9)
    rl = np.array(rl)
    print(f"St {St:g} phi {phi:g}: N {N}  collisions {nc}  shell {ns}  shell/coll {ns / nc:.2f}  "
          f"advance {np.median(ts):.3f} s [{ts.min():.3f}, {ts.max():.3f}]  "
          f"us/coll {np.median(per_c):.2f} [{per_c.min():.2f}, {per_c.max():.2f}]  "
          f"us/(coll+shell) {np.median(ts) / (nc + ns) * 1e6:.2f}  "
          f"relist_into ns {np.median(rl):.0f} [{rl.min():.0f}, {rl.max():.0f}]", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", nargs="*", default=DEFAULT_POINTS)
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--advance", type=int, default=160)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    for pt in a.points:
        St, phi = (float(v) for v in pt.split(","))
        time_point(St, phi, a.L, a.seed, a.steps, a.advance, a.repeats)


if __name__ == "__main__":
    main()
