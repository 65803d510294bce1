"""Time-step convergence study (a script, not a test): the accuracy rule against the paper's rule.

Collisions are exact inside a step, so the time step only controls the Strang splitting of the
drag. For each (St, phi) point the same run (same seed, same sizes) is made with
``dt_rule="paper"`` (section II: ``dt = min(tau_p, tau_c)/50``) and ``dt_rule="accuracy"``
(``dt = tau_p/40``, capped at a strain of 0.125 per step), and optionally at ``tau_p/20`` and
``tau_p/80`` (``--extra``). Printed per point: T, tau_c, D22, D33 with their errors for each rule,
the difference in combined standard errors, the wall time and the wall time per collision.

Usage: python benchmarks/dt_convergence.py [--St 1 3.5 10] [--phi 0.05 0.30 0.45] [--L 32]
       [--collisions-per-particle 300] [--extra] [--json benchmarks/dt_convergence_results.json]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings


def run(St, phi, L, cpp, seed, **rule):
    import sheardiff

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = sheardiff.simulate(St=St, phi=phi, L=L, collisions_per_particle=cpp, seed=seed, **rule)
    wall = time.perf_counter() - t0
    s = r.summary()
    total_coll = s["collision_frequency"] * s["N"] / 2.0 * s["time"]  # transient included (estimate)
    return {"dt": s["dt"], "T": s["T"], "T_err": math.sqrt(sum(s["T_ij_err"][i][i] ** 2 for i in range(3))) / 3,
            "tau_c": s["tau_c"], "D22": s["D"][1][1], "D22_err": s["D_err"][1][1], "D33": s["D"][2][2],
            "D33_err": s["D_err"][2][2], "wall_s": wall, "us_per_collision": 1e6 * wall / max(total_coll, 1.0),
            "steps": s["steps"], "diffusive": s["diffusive"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--St", type=float, nargs="+", default=[1.0, 3.5, 10.0])
    ap.add_argument("--phi", type=float, nargs="+", default=[0.05, 0.30, 0.45])
    ap.add_argument("--L", type=float, default=32.0)
    ap.add_argument("--collisions-per-particle", type=float, default=300.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--extra", action="store_true", help="also dt = tau_p/20 and tau_p/80")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    a = ap.parse_args(argv)
    import sheardiff

    sheardiff.simulate(St=5, phi=0.15, L=16, collisions_per_particle=5)  # compile / load the kernels
    rows = []
    for St in a.St:
        for phi in a.phi:
            rules = {"paper": {"dt_rule": "paper"}, "accuracy": {"dt_rule": "accuracy"}}
            if a.extra:
                rules["tau_p/20"] = {"dt": min(St / 20.0, 0.125)}
                rules["tau_p/80"] = {"dt": St / 80.0}
            res = {name: run(St, phi, a.L, a.collisions_per_particle, a.seed, **kw) for name, kw in rules.items()}
            ref = res["paper"]
            for name, r in res.items():
                dev = {}
                for q in ("T", "D22", "D33"):
                    err = math.hypot(ref[f"{q}_err"], r[f"{q}_err"])
                    dev[q] = (r[q] - ref[q]) / err if err > 0 else math.nan
                dev["tau_c"] = r["tau_c"] / ref["tau_c"] - 1.0
                row = {"St": St, "phi": phi, "rule": name, **r, "dev_sigma": dev}
                rows.append(row)
                print(f"St {St:4g} phi {phi:4.2f} {name:9s} dt {r['dt']:.3g}  T {r['T']:.4g}+-{r['T_err']:.2g} "
                      f"({dev['T']:+.1f} sig)  tau_c {r['tau_c']:.4g} ({100 * dev['tau_c']:+.2f} %)  "
                      f"D22 {r['D22']:.4g}+-{r['D22_err']:.2g} ({dev['D22']:+.1f} sig)  "
                      f"D33 {r['D33']:.4g}+-{r['D33_err']:.2g} ({dev['D33']:+.1f} sig)  "
                      f"wall {r['wall_s']:.1f} s  {r['us_per_collision']:.2f} us/coll", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
