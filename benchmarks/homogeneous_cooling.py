"""Homogeneous cooling (no shear, no drag): the engine's cooling against Enskog theory
(theory/cooling.py) over restitution and density.

    PYTHONPATH=src python benchmarks/homogeneous_cooling.py [--N 4000] [--seeds 1]

For each (phi, e): T(t) from T0 = 1 until T0/T = 10 (well before clustering, docs/theory.md
"Homogeneous cooling"); prints the fitted Haff rate over the Enskog rate with Sonine correction,
the measured loss per collision over (1 - e^2)(1 + 3 a2/16)/3 and the collision frequency over
Enskog's (Carnahan-Starling g0), each as mean over seeds.
"""
from __future__ import annotations

import argparse

import numpy as np

from sheardiff.free_cooling import cooling_record, haff_rate
from sheardiff.theory import cooling


def run(phi, e, N, seed, T_ratio=10.0):
    p, t, T, n = cooling_record(phi, e, N=N, T_ratio=T_ratio, seed=seed)
    haff = haff_rate(t, T) / cooling.cooling_rate(p.phi_realised, T[0], e)
    per_coll = -np.polyfit(n, np.log(T), 1)[0] / cooling.cooling_per_collision(e)
    freq = np.mean(np.diff(n) / np.diff(t) / cooling.enskog_collision_frequency(p.phi_realised, np.sqrt(T[1:] * T[:-1])))
    return haff, per_coll, freq


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--N", type=int, default=4000)
    ap.add_argument("--seeds", type=int, default=1)
    args = ap.parse_args()
    print("| phi | e | zeta_fit / zeta_Enskog | loss per collision / Enskog | collision frequency / Enskog |")
    print("|---|---|---|---|---|")
    for phi in (0.1, 0.25):
        for e in (0.9, 0.7, 0.5, 0.3):
            r = np.mean([run(phi, e, args.N, s) for s in range(args.seeds)], axis=0)
            print(f"| {phi} | {e} | {r[0]:.3f} | {r[1]:.3f} | {r[2]:.3f} |")


if __name__ == "__main__":
    main()
