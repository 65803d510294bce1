"""Engine benchmark (a script, not a test): throughput of sheardiff.sim.engine.

For St = 5 and 10 at phi = 0.15, L = 48 (N = 3960): init, a warm-up past the transient, then a
timed window. Prints particle-steps/s, collisions/s, steps and wall seconds per unit strain,
pair-list rebuilds per step, and compares with a planning estimate (LAMMPS: ~1e7 atom-steps/s but
~16000 steps per unit strain, i.e. ~4-7 wall s per unit strain at St = 10, phi = 0.15).

Usage: python benchmarks/engine.py [--warm-strain 15] [--strain 3] [--St 5 10] [--repeat 3] [--cli]
The machine's CPU may be shared; the numbers are a wall-clock snapshot: ``--repeat`` times the same
window (from the same warmed state, so the same work) several times and keeps the fastest.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time


from sheardiff.params import SimParams
from sheardiff.sim import engine


def bench(St, phi=0.15, L=48.0, warm_strain=15.0, strain=3.0, seed=0, repeat=1, dt=None):
    p = SimParams(phi=phi, St=St, L=L, seed=seed)
    t0 = time.perf_counter()
    s = engine.init(p)
    if dt is not None:
        s.dt = dt
    t_init = time.perf_counter() - t0
    engine.advance(s, p, 1)  # load compiled kernels
    n_warm = int(warm_strain / (p.shear_rate * s.dt))
    t0 = time.perf_counter()
    s = engine.advance(s, p, n_warm)
    t_warm = time.perf_counter() - t0
    n = int(strain / (p.shear_rate * s.dt))
    wall = float("inf")
    for _ in range(max(1, int(repeat))):
        t0 = time.perf_counter()
        s1 = engine.advance(s, p, n)
        wall = min(wall, time.perf_counter() - t0)
    C = s1.peculiar_velocity(p.shear_rate)
    return dict(St=St, N=p.N, dt=s.dt, T=float((C**2).mean()), init_s=t_init, warm_s=t_warm,
                steps=n, wall=wall, us_per_step=wall / n * 1e6, psteps_per_s=p.N * n / wall,
                coll_per_s=(s1.n_collisions - s.n_collisions) / wall,
                coll_per_particle_per_strain=2 * (s1.n_collisions - s.n_collisions) / p.N / strain,
                steps_per_strain=1.0 / (p.shear_rate * s.dt), wall_per_strain=wall / strain,
                rebuilds_per_step=(s1.n_rebuilds - s.n_rebuilds) / n,
                subdrifts_per_step=(s1.n_subdrifts - s.n_subdrifts) / n,
                shell_per_step=(s1.n_shell - s.n_shell) / n,
                pairs_per_particle=float(s1.nlist.nn.mean()) / 2.0, max_overlap=s1.max_overlap)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--St", type=float, nargs="+", default=[5.0, 10.0])
    ap.add_argument("--phi", type=float, default=0.15)
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--warm-strain", type=float, default=15.0)
    ap.add_argument("--strain", type=float, default=3.0)
    ap.add_argument("--repeat", type=int, default=1, help="time the window this many times, keep the fastest")
    ap.add_argument("--cli", action="store_true", help="also time `sheardiff simulate --St 10 --phi 0.15`")
    a = ap.parse_args(argv)
    rows = [bench(St, a.phi, a.L, a.warm_strain, a.strain, repeat=a.repeat) for St in a.St]
    keys = ["St", "N", "dt", "T", "us_per_step", "psteps_per_s", "coll_per_s", "steps_per_strain",
            "wall_per_strain", "rebuilds_per_step", "subdrifts_per_step", "shell_per_step", "pairs_per_particle",
            "coll_per_particle_per_strain", "warm_s", "max_overlap"]
    print(" | ".join(keys))
    for r in rows:
        print(" | ".join(f"{r[k]:.4g}" if isinstance(r[k], float) else str(r[k]) for k in keys))
    print("planning estimate: LAMMPS ~1e7 atom-steps/s x ~16000 steps/strain -> ~4-7 wall s per unit strain "
          "(St = 10, phi = 0.15)")
    if a.cli:
        t0 = time.perf_counter()
        r = subprocess.run(["sheardiff", "simulate", "--St", "10", "--phi", "0.15"], capture_output=True, text=True)
        print(f"`sheardiff simulate --St 10 --phi 0.15`: exit {r.returncode}, {time.perf_counter() - t0:.1f} s wall")
        print(r.stdout[-2000:], r.stderr[-2000:], sep="\n")


if __name__ == "__main__":
    sys.exit(main())
