"""Synthetic stand-ins for ``sheardiff.simulate`` used to test storage and sweep mechanics.

They build a Dataset in the ``Result.to_xarray`` layout (docs/architecture.md) from a
Langevin-like model: T_ij from a smooth function of (St, phi), MSD
``2 D tau (t/tau - 1 + exp(-t/tau))`` with ``D = T tau`` per diagonal component, so that the
diffusive slope of the curves is known exactly. They are NOT physics of the paper; the
figures and report tests use the real theory and, where available, real runs.
"""
from __future__ import annotations

import json
import os
import time

import numpy as np
import xarray as xr

from sheardiff.spec import RunSpec


def synthetic_dataset(**inputs) -> xr.Dataset:
    p = RunSpec.from_inputs(inputs).params
    rng = np.random.default_rng(p.seed + 1000 * int(p.phi * 100) + int(p.St * 10))
    T = 0.05 * p.St * (1 + 2 * p.phi) * (1 + 0.01 * rng.standard_normal())
    T_ij = np.diag([1.4 * T, 0.8 * T, 0.8 * T])
    T_ij[0, 1] = T_ij[1, 0] = -0.3 * T
    tau = p.tau_p / (1 + 4 * p.phi * p.St)
    tau_c = np.pi / (16 * p.phi)
    D = np.diag(np.diag(T_ij)) * tau
    lag = np.geomspace(0.01, 200.0, 60)
    msd = np.zeros((lag.size, 3, 3))
    for k in range(3):
        msd[:, k, k] = 2 * D[k, k] * tau * (lag / tau - 1 + np.exp(-lag / tau))
    t = np.linspace(0, 100, 11)
    summary = {
        "inputs": p.inputs(), "N": p.N, "phi": p.phi_realised, "dt": 0.01, "steps": 10000, "time": 100.0,
        "T": float(np.trace(T_ij) / 3), "T_ij": T_ij.tolist(), "T_ij_err": (0.01 * np.abs(T_ij)).tolist(),
        "tau_c": tau_c, "collision_frequency": 1 / tau_c, "n_collisions": int(600 * p.N),
        "collisional_stress": (0.1 * T_ij).tolist(), "pressure": 1.0, "energy_balance_residual": 1e-3,
        "D": D.tolist(), "D_err": (0.02 * D).tolist(), "D_green_kubo": D.tolist(), "max_overlap": 0.0,
        "wall_time_s": 0.01,
    }
    ds = xr.Dataset(
        {
            "T_ij": (("time", "i", "j"), np.broadcast_to(T_ij, (t.size, 3, 3)).copy()),
            "msd": (("lag", "i", "j"), msd),
            "vacf": (("gk_lag", "i", "j"), np.zeros((5, 3, 3))),
            "velocity_pdf": (("component", "velocity_bin"), np.ones((3, 7)) / 7),
            "T_transient": (("transient_time",), np.linspace(0, T, 4)),
        },
        coords={"i": [1, 2, 3], "j": [1, 2, 3], "time": t, "lag": lag, "gk_lag": np.arange(5.0),
                "component": [1, 2, 3], "velocity_bin": np.linspace(-1, 1, 7), "transient_time": np.arange(4.0)},
    )
    for k, v in p.inputs().items():
        if v is not None:
            ds.attrs[k] = v
    ds.attrs["t_steady"] = 10.0
    ds.attrs["averaging_time"] = 90.0
    ds.attrs["summary_json"] = json.dumps(summary)
    return ds


def synthetic_run(**inputs):
    return synthetic_dataset(**inputs)


def fail_at_phi_010(**inputs):
    """Raises for phi = 0.10 (failure isolation); otherwise a synthetic run."""
    if abs(inputs["phi"] - 0.10) < 1e-12:
        raise RuntimeError("synthetic failure at phi = 0.10")
    return synthetic_dataset(**inputs)


def slow_synthetic_run(**inputs):
    """A synthetic run that takes a little wall time (so kills land mid-sweep)."""
    time.sleep(float(os.environ.get("SHEARDIFF_TEST_SLEEP", "0.3")))
    return synthetic_dataset(**inputs)


def counting_run(**inputs):
    """A synthetic run that leaves one marker file per call in $SHEARDIFF_TEST_CALLS."""
    import uuid

    calls = os.environ["SHEARDIFF_TEST_CALLS"]
    with open(os.path.join(calls, f"call-{uuid.uuid4().hex}"), "w") as fh:
        fh.write(json.dumps(inputs))
    return synthetic_dataset(**inputs)


def worker_pid_run(**inputs):
    """A synthetic run that records the process it ran in."""
    ds = synthetic_dataset(**inputs)
    ds.attrs["worker_pid"] = os.getpid()
    return ds


def counting_sleepy_run(**inputs):
    """:func:`counting_run` that takes ``$SHEARDIFF_TEST_SLEEP`` seconds (default 0.3)."""
    time.sleep(float(os.environ.get("SHEARDIFF_TEST_SLEEP", "0.3")))
    return counting_run(**inputs)
