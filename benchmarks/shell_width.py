"""Neighbour-list shell width against engine cost (a script, not a test).

For each (St, phi) point the engine is brought to its steady state (L 48, 40 time units), then
the same state is advanced over the same simulated time with several shell widths
(``SimParams.shell_width``; the collisions do not depend on it, only the cost does). Printed per
point: the steady T, the a-priori excursion between rebuilds ``xi = sqrt(3 T_a) s_max / gamma``,
the width of the rule (:func:`sheardiff.settings.shell_width`) and of the engine's own default,
and the kernel wall time per collision for each width, the rule's and the default's included.

Usage: python benchmarks/shell_width.py [--points 1,0.05 5,0.15 ...] [--time 15] [--L 48]
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import time

DEFAULT_POINTS = ["1,0.05", "1,0.15", "1,0.3", "3.5,0.05", "3.5,0.15", "3.5,0.3", "5,0.05", "5,0.15", "5,0.3",
                  "10,0.05", "10,0.15", "10,0.3"]
WIDTHS = (0.1, 0.2, 0.35, 0.5, 0.9, 1.3, 1.8)


def cost_per_collision(state, params, width, sim_time):
    from sheardiff.sim import engine

    p = dataclasses.replace(params, tau_p=None, shell_width=width)
    s1 = engine.advance(state, p, 2)  # rebuild with this geometry (not timed)
    n = max(1, int(round(sim_time / p.dt)))
    t0 = time.perf_counter()
    s2 = engine.advance(s1, p, n)
    wall = time.perf_counter() - t0
    return 1e6 * wall / max(1, s2.n_collisions - s1.n_collisions)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", nargs="+", default=DEFAULT_POINTS, help="St,phi pairs")
    ap.add_argument("--time", type=float, default=15.0, help="timed simulated time per width (x2 at St <= 1)")
    ap.add_argument("--L", type=float, default=48.0)
    a = ap.parse_args(argv)
    from sheardiff import settings, theory
    from sheardiff.params import SimParams
    from sheardiff.sim import engine, nlist

    print("St    phi   T_sim    xi     rule  default | us/collision per width (rule, default, then the grid)")
    for pt in a.points:
        St, phi = (float(v) for v in pt.split(","))
        p = SimParams(St=St, phi=phi, L=a.L, seed=0)
        s = engine.init(p)
        s = engine.advance(s, p, int(40.0 / p.dt))
        T = float((s.peculiar_velocity(p.shear_rate) ** 2).mean())
        Ta = theory.a_priori_temperature(St, phi, 1.0, p.shear_rate, 0.0)
        xi = math.sqrt(3.0 * Ta) * nlist.strain_horizon(phi, p.shear_rate) / p.shear_rate
        rule = settings.shell_width(St=St, phi=phi, e=1.0, shear_rate=p.shear_rate, T0=0.0)
        default = nlist.default_shell_width(phi)
        sim_time = a.time * (2.0 if St <= 1.0 else 1.0)
        cells = [f"rule {cost_per_collision(s, p, rule, sim_time):6.2f}",
                 f"default {cost_per_collision(s, p, default, sim_time):6.2f}"]
        cells += [f"{w}:{cost_per_collision(s, p, w, sim_time):6.2f}" for w in WIDTHS]
        print(f"{St:<5g} {phi:<5g} {T:8.3g} {xi:6.3f} {rule:5.2f} {default:5.2f}  | " + "  ".join(cells), flush=True)


if __name__ == "__main__":
    main()
