"""Predicted cost of a run, so that a sweep submits the longest runs first (issue 7).

With the longest runs first, a sweep over many points does not end waiting for one big run
that started last. The model follows the run loop of ``sheardiff.simulate``:

- collision time ``tau_c`` a priori: :func:`sheardiff.theory.a_priori_tau_c` (the engine's
  time-step rule uses the same), relaxation time ``tau_p = St / gamma``;
- a particle has ``t / tau_c`` collisions in a time ``t`` (``tau_c = N t / (2 n_coll)``);
- transient: ``max(transient_collisions tau_c, transient_tau_p tau_p)``;
- averaging: ``collisions_per_particle tau_c`` collisions, and at least
  :data:`DIFFUSIVE_TAU_P` ``tau_p`` for a diffusive MSD window, but no more than
  ``max_collisions_factor collisions_per_particle tau_c``;
- simulated time ``t_run`` = transient + averaging, capped by ``max_time``;
- the engine is time-stepped (the run's ``dt``, from its rule) with exact collisions inside a
  step: a step costs ~ N (kicks, predictions, final flight) and every collision
  :data:`COLLISION_WEIGHT` particle-steps, so

  ``cost = N t_run (1/dt + COLLISION_WEIGHT / (2 tau_c))``  [particle-steps]

Only the order of the costs matters; the absolute value is a rough estimate.
"""
from __future__ import annotations

import functools
import math

from sheardiff.spec import RunSpec

#: Cost of one collision in particle-steps (a collision ~ 1 us, a particle-step ~ 30 ns). [-]
COLLISION_WEIGHT = 30.0
#: Relaxation times of averaging needed for a diffusive MSD window. [-]
DIFFUSIVE_TAU_P = 20.0


@functools.lru_cache(maxsize=4096)
def _tau_c(St: float, phi: float, e: float, shear_rate: float, T0: float) -> float:
    from sheardiff.theory import a_priori_tau_c

    return float(a_priori_tau_c(St, phi, e, shear_rate, T0))


def predicted_cost(inputs: dict) -> float:
    """Predicted work of one run (``N t_run / dt``, see the module docstring). [particle-steps]

    ``inputs``: a point as given to ``sheardiff.simulate`` (normalised by ``RunSpec``).
    Returns ``inf`` when the run has no finite length (no shear, ``T0 = 0``, no ``max_time``).
    """
    spec = RunSpec.from_inputs(inputs)
    p, c = spec.params, spec.control
    tau_p = float(p.tau_p)
    St = tau_p * p.shear_rate if p.shear_rate > 0 else math.inf
    try:
        tau_c = _tau_c(St, float(p.phi), float(p.e), float(p.shear_rate), float(p.T0))
    except Exception:  # theory without a solution here: order by N and collisions alone
        return float(p.N) * float(p.collisions_per_particle)
    if not tau_c > 0:
        return float(p.N) * float(p.collisions_per_particle)
    cpp = float(p.collisions_per_particle)
    finite_tau_p = math.isfinite(tau_p)
    transient = max(c.transient_collisions * tau_c, c.transient_tau_p * tau_p if finite_tau_p else 0.0)
    averaging = max(cpp * tau_c, DIFFUSIVE_TAU_P * tau_p if finite_tau_p else 0.0)
    averaging = min(averaging, c.max_collisions_factor * cpp * tau_c)
    t_run = transient + averaging
    if p.max_time is not None:
        t_run = min(t_run, float(p.max_time))
    cost = p.N * t_run * (1.0 / float(p.dt) + COLLISION_WEIGHT / (2.0 * tau_c))
    return cost if not math.isnan(cost) else math.inf


def order_by_cost(todo: list[tuple[str, dict]]) -> list[tuple[str, dict]]:
    """``(key, inputs)`` pairs in decreasing :func:`predicted_cost` (ties keep their order)."""
    costs = [predicted_cost(inputs) for _, inputs in todo]
    order = sorted(range(len(todo)), key=lambda i: -costs[i])
    return [todo[i] for i in order]


__all__ = ["predicted_cost", "order_by_cost", "DIFFUSIVE_TAU_P", "COLLISION_WEIGHT"]
