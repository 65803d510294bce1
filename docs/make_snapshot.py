"""Render docs/figures/snapshot.png: a sheared box (L = 16 a, phi = 0.2, St = 3.5) at the end of
a short run, particles coloured by |C|, read back from the run's GSD trajectory.

    PYTHONPATH=src python docs/make_snapshot.py [OUT.png]

About half a minute on one core (less once numba's cache is warm).
"""
from __future__ import annotations

import sys
import tempfile
import warnings
from pathlib import Path

import gsd.hoomd

import sheardiff
from sheardiff.figures.snapshot import draw_snapshot, frame_arrays


def main(out: Path) -> Path:
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        traj = Path(tmp) / "run.gsd"
        sheardiff.simulate(St=3.5, phi=0.2, L=16, collisions_per_particle=20, seed=3, dt_rule="paper",
                           trajectory=traj, trajectory_every=2.0)
        with gsd.hoomd.open(traj, "r") as f:
            snap = frame_arrays(f[len(f) - 1])
    fig = draw_snapshot(snap["x"], snap["C"], snap["L"], snap["delta"], time=snap["time"])
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "figures" / "snapshot.png"
    print(main(target))
