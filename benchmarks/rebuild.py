"""Cost of the global neighbour-list rebuild, piece by piece (a script, not a test).

For each (St, phi) point the engine is brought to a steady state (L 48, ``--steps`` steps from
the standard start), then each numba function of the rebuild is timed on that configuration in
the kernel's (sorted) order: the spatial sort (:func:`sheardiff.sim.nlist.sort_order`), the pair
scan into the rows (:func:`sheardiff.sim.cells.pair_rows`; on a tree from before it,
``build_pair_list``), :func:`sheardiff.sim.nlist.rebuild` and the engine's whole
``_global_rebuild`` (sort, gathers, rebuild). Printed: ns per particle, median and range of
``--repeats`` timings of ``--inner`` calls each.

To compare two trees run this script with ``PYTHONPATH=<tree>/src`` for each, alternately.

Usage: python benchmarks/rebuild.py [--points 5,0.15 1,0.3 10,0.3] [--steps 300] [--L 48]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from kernel_parts import _rebuild_of  # (this folder: the scripts run from it)

DEFAULT_POINTS = ["5,0.15", "1,0.3", "10,0.3"]


def _timed(f, repeats, inner):
    f()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            f()
        ts.append((time.perf_counter() - t0) / inner)
    return np.array(ts)


def time_point(St, phi, L, seed, steps, repeats, inner):
    """Bring (St, phi) to a steady state and print the timings of the rebuild's pieces."""
    from sheardiff.params import SimParams
    from sheardiff.sim import cells, engine, nlist
    from sheardiff.sim.box import le_offset
    from sheardiff.sim.records import Accumulators, Particles

    p = SimParams(St=St, phi=phi, L=L, seed=seed)
    s = engine.advance(engine.init(p), p, steps)
    cfg = engine.kernel_config(s, p)
    N = p.N
    x = np.ascontiguousarray(s.x[s.perm])
    disp = np.ascontiguousarray(s.disp[s.perm])
    delta = le_offset(cfg.gamma * s.time, cfg.L)
    nl = s.nlist
    part = Particles(x=x.copy(), v=s.v[s.perm], disp=disp.copy(), perm=s.perm.copy(),
                     count=np.zeros(N, dtype=np.int64), collisions=np.zeros(N, dtype=np.int64), tl=np.zeros(N),
                     last_collision=np.full(N, -np.inf), last_partner=np.full(N, -1, dtype=np.int64))
    acc = Accumulators(virial=np.zeros((3, 3)), energy_loss=np.zeros(1), max_overlap=np.zeros(1),
                       **{k: np.zeros(1, dtype=np.int64) for k in ("n_collisions", "n_rebuilds", "n_shell",
                                                                   "n_subdrifts", "n_overflows", "n_tc_elastic",
                                                                   "n_encounters")})
    # 0.6.6: the swept criterion's reach and strain window in pair_rows and rebuild, and the list's
    # own horizon and cells (the adaptive horizon)
    swept = getattr(cfg, "reach", None) is not None
    R, nc = (float(nl.radius[0]), int(nl.n_cells[0])) if hasattr(nl, "radius") else (cfg.radius, cfg.n_cells)
    window = (cfg.reach, 0.0, nlist.list_strain_of(float(nl.horizon[0]), cfg.gamma)) if swept else ()
    pieces = {"sort_order": lambda: nlist.sort_order(x, cfg.L, nc)}
    if hasattr(cells, "pair_rows"):
        nbr, nn = nl.nbr.copy(), nl.nn.copy()
        pieces["cells.pair_rows"] = lambda: cells.pair_rows(x, cfg.L, delta, R, nbr, nn, *window)
    else:
        pieces["cells.build_pair_list"] = lambda: cells.build_pair_list(x, cfg.L, delta, R)
    pieces["nlist.rebuild"] = lambda: nlist.rebuild(nl, x, disp, s.time, delta, cfg.L, R, nc, *window[::2])
    pieces["engine._global_rebuild"] = lambda: _rebuild_of(engine)(part, nl, cfg, acc, s.time)
    print(f"St {St:g}, phi {phi:g}: N {N}, R {R:.3f} a, {nc} cells per side, "
          f"{nl.nn.mean():.2f} neighbours per particle")
    for name, f in pieces.items():
        t = _timed(f, repeats, inner) / N * 1e9
        print(f"  {name:24s} {np.median(t):7.1f} ns/particle  [{t.min():.1f}, {t.max():.1f}]")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", nargs="+", default=DEFAULT_POINTS, help="St,phi pairs")
    ap.add_argument("--steps", type=int, default=300, help="steps to the steady state")
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--inner", type=int, default=20)
    args = ap.parse_args(argv)
    for point in args.points:
        St, phi = (float(v) for v in point.split(","))
        time_point(St, phi, args.L, args.seed, args.steps, args.repeats, args.inner)


if __name__ == "__main__":
    main()
