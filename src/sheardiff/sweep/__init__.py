"""Parameter sweeps on Dask distributed into a results store (see :mod:`sheardiff.store`)."""
from __future__ import annotations

from .grid import PAPER_PHI, PAPER_ST, grid_points, parse_values
from .claims import DEFAULT_CLAIM_TIMEOUT_S, Claims
from .cost import order_by_cost, predicted_cost
from .runner import SweepReport, connect, execute_point, plan, run_sweep, simulate_point

__all__ = ["parse_values", "grid_points", "run_sweep", "plan", "connect", "execute_point", "simulate_point",
           "SweepReport", "PAPER_ST", "PAPER_PHI", "Claims", "DEFAULT_CLAIM_TIMEOUT_S", "predicted_cost",
           "order_by_cost"]
