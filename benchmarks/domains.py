"""Two slabs with halos: how far the missing outside reaches, and what two threads would gain (a
script, not a test; an exploration of an exact parallel step, not a feature of the engine).

An exact parallel event loop needs a decomposition whose boundary does not serialise it. This
script measures the simplest exact one, with the serial kernel unchanged:

* split the box at the start of a step into two slabs across the vorticity axis 3 (no
  Lees-Edwards shift across their faces, and the smallest peculiar speeds);
* give each slab a halo: the particles of the other slab within ``h`` of its faces;
* advance each slab with its halo by one whole step in its own thread (``engine.advance`` on a
  sub-state; the kernel releases the GIL);
* keep each slab's own particles if the particles that could have touched them agree: every
  particle of the other slab within ``2a + 2 dz`` of the slab (``dz`` the largest excursion
  along 3 in the step) must come out of the slab's halo the same to the bit as out of its own
  slab's run, and ``h > 2a + 2 dz``; otherwise the step is redone serially.

Caveat: ``dz`` here is the largest *net* displacement along 3 over the step, read from the end
states; a particle that turned back inside the step may have gone farther. A straight-piece path
reaches its largest excursion at a collision or at its end, so a kernel that recorded each
particle's excursion at its collisions would make the bound exact; this script instead compares
its end state with the serial run's.

Why that is exact: the halo's outer layer lacks its outer neighbours, so its trajectories are
wrong wherever it would have met them, and the error spreads inward by collisions; a slab's own
particles are right as long as the error has not reached the particles they could touch. If
those agree with their owner's run, the two runs' own particles form one trajectory in which
every particle moves as a hard sphere among the trajectories of all the particles it could touch:
the trajectory of the whole box, unique. (The check is by comparison, so it needs no bound on
how far the error spreads: a too-thin halo only costs redone steps.)

Part 1 (``--depth``): from one steady state, one slab with a wide halo ``--h-depth`` against the whole box,
for windows of 1, 1/2, 1/4, 1/8 step (``engine.restep``): how many of the slab's particles come
out wrong, against their distance from the halo's outer face; the particles that are right come
out the same to the bit (printed). That fixes the halo a window needs.

Part 2 (``--speed``): ``--steps`` steps of the two-slab scheme (two threads) against the serial
kernel from the same state, wall time; the end state's ``x, v`` compared with the serial run's to the bit.
The collisions' virial and energy loss are not attributed to the slabs (the kernel has no
per-particle weight for them): this measures speed and exactness of the trajectory only.

Usage: python benchmarks/domains.py [--St 10] [--phi 0.15] [--T0 40] [--depth L ...] [--speed L ...]
       [--h 20 24] [--steps 4] [--rounds 2]
"""
from __future__ import annotations

import argparse
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from sheardiff.sim import engine
from sheardiff.spec import RunSpec
from sheardiff.state import State

CONTACT = 2.0  # two radii [a]


def steady(St, phi, L, T0, warm):
    """A state after ``warm`` steps from a Maxwellian at ``T0``, with per-particle counts. [-]"""
    p = RunSpec.from_inputs(dict(St=St, phi=phi, L=L, T0=T0)).params
    s = engine.advance(engine.init(p), p, warm)
    return p, s


def outside(x3, L, k):
    """Distance of each particle outside slab ``k`` (``[k L/2, (k+1) L/2)`` along 3, periodic);
    negative inside. [a]"""
    centred = (x3 - L / 4 - k * L / 2 + L / 2) % L - L / 2
    return np.abs(centred) - L / 4


def depth_study(p, s, h, factors, trials, depths):
    L = float(p.L)
    for f in factors:
        wrong = np.zeros(len(depths), dtype=np.int64)
        per_window, deepest, n_right, n_right_same, dz = [], 0.0, 0, 0, 0.0
        for trial in range(trials):
            st = engine.advance(s, p, 3 * trial) if trial else s
            st = engine.restep(st, st.dt * f) if f != 1 else st
            pf = replace(p, dt=st.dt, tau_p=None)
            ref = engine.advance(st, pf, 1)
            dz = max(dz, float(np.max(np.abs(ref.disp[:, 2] - st.disp[:, 2]))))
            per_window.append(2 * (ref.n_collisions - st.n_collisions) / st.N)
            out = outside(st.x[:, 2], L, 0)
            idx = np.nonzero(out < h)[0]
            sb = engine.advance(st.subset(idx), pf, 1)
            same = np.all(sb.x == ref.x[idx], axis=1) & np.all(sb.v == ref.v[idx], axis=1)
            err = np.max(np.abs(sb.x - ref.x[idx]), axis=1) + np.max(np.abs(sb.v - ref.v[idx]), axis=1)
            bad = err > 1e-7
            n_right += int(np.sum(~bad))
            n_right_same += int(np.sum(~bad & same))
            depth_in = h - out[idx]  # distance in from the halo's outer faces
            if bad.any():
                deepest = max(deepest, float(np.max(depth_in[bad])))
            wrong += [int(np.sum(bad & (depth_in >= d))) for d in depths]
        area = 2 * L * L * trials
        print(f"window {f:g} step (dt {s.dt * f:.4g}): {np.mean(per_window):.3f} collisions per particle; "
              f"largest dz {dz:.2f} a; deepest wrong particle {deepest:.1f} a in; right ones the same to the bit: "
              f"{n_right_same}/{n_right}")
        print("   depth in [a]    " + " ".join(f"{d:>8.0f}" for d in depths))
        print("   wrong per a^2   " + " ".join(f"{c / area:8.1e}" for c in wrong))


def two_slab_step(s, p, h, pool, stats):
    """One step of the two-slab scheme (module docstring); a redone step is the serial one."""
    L = float(p.L)
    x3 = s.x[:, 2]
    out = [outside(x3, L, k) for k in range(2)]
    own = [o < 0 for o in out]
    idx = [np.nonzero(o < h)[0] for o in out]
    t0 = time.perf_counter()
    res = list(pool.map(lambda k: engine.advance(s.subset(idx[k]), p, 1, copy=False), range(2)))
    stats["kernels"] += time.perf_counter() - t0
    N = s.N
    where = []
    dz = 0.0
    for k in range(2):
        w = np.full(N, -1, dtype=np.int64)
        w[idx[k]] = np.arange(idx[k].size)
        where.append(w)
        dz = max(dz, float(np.max(np.abs(res[k].disp[:, 2] - s.disp[idx[k], 2]))))
    reach = CONTACT + 2 * dz
    ok = h > reach
    x, v, disp = np.empty_like(s.x), np.empty_like(s.v), np.empty_like(s.disp)
    col = np.empty(N, dtype=np.int64)
    for k in range(2):
        o = 1 - k
        check = np.nonzero(own[o] & (out[k] < reach))[0]  # the other slab's particles k's could touch
        ik, io = where[k][check], where[o][check]
        ok = ok and (np.array_equal(res[k].x[ik], res[o].x[io]) and np.array_equal(res[k].v[ik], res[o].v[io])
                     and np.array_equal(res[k].collisions[ik], res[o].collisions[io]))
        mine = np.nonzero(own[k])[0]
        r = where[k][mine]
        x[mine], v[mine], disp[mine], col[mine] = res[k].x[r], res[k].v[r], res[k].disp[r], res[k].collisions[r]
    stats["dz"] = max(stats["dz"], dz)
    if not ok:
        stats["redone"] += 1
        return engine.advance(s, p, 1)
    return State(x=x, v=v, disp=disp, time=s.time + s.dt, step=s.step + 1,
                 n_collisions=s.n_collisions + int((col.sum() - s.collisions.sum()) // 2), virial=s.virial,
                 energy_loss=s.energy_loss, max_overlap=s.max_overlap, dt=s.dt, collisions=col)


def speed_study(p, s, halos, steps, rounds):
    """Serial and two-slab runs of ``steps`` steps from ``s``, alternating ``rounds`` times (the
    machine's speed drifts: each ratio compares neighbouring runs)."""
    print(f"N {s.N}, {steps} steps per run")
    with ThreadPoolExecutor(2) as pool:
        for rnd in range(rounds):
            t0 = time.perf_counter()
            ref = engine.advance(s, p, steps)
            serial = time.perf_counter() - t0
            print(f"   round {rnd}: serial {serial:.2f} s ({serial / steps / s.N * 1e9:.0f} ns per particle-step)")
            for h in halos:
                stats = dict(kernels=0.0, redone=0, dz=0.0)
                st = s
                t0 = time.perf_counter()
                for _ in range(steps):
                    st = two_slab_step(st, p, h, pool, stats)
                wall = time.perf_counter() - t0
                work = sum(np.sum(outside(s.x[:, 2], float(p.L), k) < h) for k in range(2)) / s.N
                same = np.array_equal(st.x, ref.x) and np.array_equal(st.v, ref.v)
                print(f"      halo {h:g} a: {wall:.2f} s, {serial / wall:.2f}x the serial (kernels "
                      f"{stats['kernels']:.2f} s, {serial / stats['kernels']:.2f}x); particles simulated {work:.2f} N; "
                      f"steps redone {stats['redone']}/{steps}; largest dz {stats['dz']:.2f} a; x, v the serial's "
                      f"to the bit: {same}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--St", type=float, default=10.0)
    ap.add_argument("--phi", type=float, default=0.15)
    ap.add_argument("--T0", type=float, default=40.0, help="Maxwellian start (near the steady T: a short warm-up)")
    ap.add_argument("--warm", type=int, default=30, help="steps before the measurement")
    ap.add_argument("--depth", type=float, nargs="*", default=[128.0], help="box sides of the depth study [a]")
    ap.add_argument("--h-depth", type=float, default=28.0, help="halo of the depth study [a]")
    ap.add_argument("--factors", type=float, nargs="+", default=[1, 0.5, 0.25, 0.125])
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--speed", type=float, nargs="*", default=[192.0], help="box sides of the speed study [a]")
    ap.add_argument("--h", type=float, nargs="+", default=[20.0, 24.0], help="halos of the speed study [a]")
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--rounds", type=int, default=2, help="serial and two-slab runs alternated")
    a = ap.parse_args()
    for L in a.depth:
        if L / 4 + a.h_depth >= L / 2:
            raise SystemExit(f"--h-depth must be < L/4 = {L / 4:g} at L {L:g}")
        p, s = steady(a.St, a.phi, L, a.T0, a.warm)
        print(f"# depth: St {a.St:g}, phi {a.phi:g}, L {L:g}, N {s.N}, halo {a.h_depth:g} a")
        depth_study(p, s, a.h_depth, a.factors, a.trials, [0, 2, 4, 6, 8, 10, 12, 16, 20])
    for L in a.speed:
        p, s = steady(a.St, a.phi, L, a.T0, a.warm)
        print(f"# speed: St {a.St:g}, phi {a.phi:g}, L {L:g}")
        speed_study(p, s, a.h, a.steps, a.rounds)


if __name__ == "__main__":
    main()
