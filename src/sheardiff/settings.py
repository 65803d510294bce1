"""The paper's settings and the rules that choose a run's numbers: one place for all of them.

Every value cites its source: the paper ("Shear-induced self-diffusion of inertial particles in a
viscous fluid", section II "Simulation method") or ``docs/theory.md``. The engine (``sim/``) never
imports this module: it is handed the time step in :class:`sheardiff.params.SimParams`; the CLI,
the sweeps, the figures and :func:`sheardiff.simulate` read their defaults from here.

Time-step rules (:func:`time_step`):

- ``"accuracy"`` (default): collisions are exact inside a step (event-driven drift), so the step
  only controls the Strang splitting of the drag, whose error is ``O((dt/tau_p)^2)``:
  ``dt = tau_p / DRAG_STEPS_PER_TAU_P``. Without drag (``tau_p = inf``) nothing is split and
  ``dt = NO_DRAG_STEP_TAU_C * tau_c`` (a-priori ``tau_c``) sets only the sampling granularity.
  In shear the step is also capped at ``MAX_STRAIN_PER_STEP / gamma`` (the engine's
  neighbour-list frame is refreshed between steps). The convergence study that fixes
  ``DRAG_STEPS_PER_TAU_P`` is ``benchmarks/dt_convergence.py``.
- ``"paper"``: section II, ``dt = min(tau_p, tau_c)/50`` with the a-priori ``tau_c`` (ignited
  kinetic theory where it ignites, the shear-encounter estimate ``pi/(16 phi gamma)`` otherwise),
  and, for dilute agitated suspensions, ``dt << a/sqrt(T)``: a particle moves at most
  ``MAX_MOVE_PER_STEP`` per step.

Shell width (:func:`shell_width`), chosen the same way from the a-priori state: the engine's
neighbour-list shells are thin where the suspension is quenched and follow the mean free path
where it is dense and hot (a numerical choice; the collisions do not depend on it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["StudySettings", "PAPER", "QUICK", "PAPER_ST", "PAPER_PHI", "DT_RULES", "DEFAULT_DT_RULE",
           "PAPER_DT_FACTOR", "DRAG_STEPS_PER_TAU_P", "MAX_MOVE_PER_STEP", "time_step", "shell_width", "a_priori_tau_c",
           "IGNITION_RATIO", "regime", "START_RULES", "initial_temperature"]

#: Stokes numbers of the paper's study (section II, Figs. 1-7). [-]
PAPER_ST = (10.0, 5.0, 3.5, 1.0)
#: Volume fractions of the paper's study (section II, Figs. 1-7). [-]
PAPER_PHI = (0.05, 0.10, 0.15, 0.20, 0.25, 0.30)


@dataclass(frozen=True)
class StudySettings:
    """Sizes of one variant of the paper's study.

    L : box side (section II: ``L/a ~ 48``). [a]
    collisions_per_particle : collisions per particle in the averaging window (section II: 600). [-]
    seeds : independent runs per point. [-]
    St, phi : the grid. [-]
    name : label used by the figures and the report.
    """

    name: str
    L: float
    collisions_per_particle: float
    seeds: int = 1
    St: tuple = PAPER_ST
    phi: tuple = PAPER_PHI


#: The paper's own sizes (section II).
PAPER = StudySettings(name="full", L=48.0, collisions_per_particle=600.0)
#: The quick variant: the same grid at a smaller box and a shorter window (under 15 min on 2 cores).
#: Its bias against L = 48 at six measured points: T -3.0 to +2.1 %, D22 -4.8 to +3.1 %
#: (figures/tables/box_size.csv; report section "Box size", docs/theory.md section 6c).
QUICK = StudySettings(name="quick", L=32.0, collisions_per_particle=200.0)

#: The time-step rules :func:`time_step` knows.
DT_RULES = ("accuracy", "paper")
#: Rule used unless the caller names one.
DEFAULT_DT_RULE = "accuracy"
#: Section II: ``dt = min(tau_p, tau_c) / 50``. [-]
PAPER_DT_FACTOR = 50.0
#: Accuracy rule: steps per drag relaxation time. Measured at St 5, phi 0.15, L 48 (same seed):
#: dt = tau_p/20 moved T by +1.2 % and D22 by +2.4 % (1.5-2 error bars) against the paper's rule,
#: tau_p/40 and tau_p/80 did not (benchmarks/dt_convergence.py). [-]
DRAG_STEPS_PER_TAU_P = 40.0
#: Accuracy rule without drag: step as a fraction of the a-priori collision time. [-]
NO_DRAG_STEP_TAU_C = 0.5
#: Accuracy rule in shear: largest strain per step. At St 10, phi 0.30, L 48 a strain of 0.25 per
#: step moved T by +1.1 % (2.5 error bars) against the paper's rule, 0.125 did not; the splitting
#: error of the drag in shear grows with (dt/tau_p)(gamma dt), not with (dt/tau_p)^2 alone. [-]
MAX_STRAIN_PER_STEP = 0.125
#: Shell-width rule (:func:`shell_width`): ``delta = clip(min(SHELL_EXCURSION_FACTOR * xi, a + b
#: lambda), *SHELL_WIDTH_BOUNDS)``, ``xi = sqrt(3 T) s_max / gamma`` the a-priori peculiar excursion
#: of a particle between two global rebuilds (``T`` the theory's steady temperature, ``s_max``
#: the engine's strain horizon) and ``lambda`` the Enskog mean free path. A thin shell costs shell
#: events (re-listings) once excursions reach it, a thick one costs neighbours (``R^3``) in every
#: prediction pass. Measured at the 12 points St 1, 3.5, 5, 10 x phi 0.05, 0.15, 0.30 (L 48,
#: widths 0.1-1.8; benchmarks/shell_width.py): the best width is 0.2 at St 1 (quenched; 1.4-2.6x
#: faster per collision than 0.9), 0.5 at phi 0.30, ~0.9 at phi 0.15 and 1.3-1.8 at St 5-10,
#: phi 0.05. Without shear (no strain horizon) the free-path term alone: in equilibrium at N 4000
#: (engine.advance, CPU us per collision, this width against the engine's own 0.8-0.9) 6.37
#: against 7.64 at phi 0.05 (width 1.5), 2.17 against 2.29 at phi 0.30 (0.52), 1.86 against 2.54
#: at phi 0.45 (0.41), engine.advance from edmd_peer.py's seeded states, 2026-12-16. [-, a]
SHELL_EXCURSION_FACTOR = 3.0
SHELL_FREE_PATH = (0.35, 0.55)
SHELL_WIDTH_BOUNDS = (0.2, 1.5)
#: Integrators of the engine (``SimParams.integrator``): kick-drift-kick splitting, or exact flights.
INTEGRATORS = ("split", "exact")
#: Accuracy rule with exact flights: dt only paces the samples and the transient's record, so it
#: is the sampling interval ``tau_p / EXACT_STEPS_PER_TAU_P`` (the run's samples_per_tau = 10),
#: capped at the strain per step :data:`MAX_STRAIN_PER_STEP`. [-]
EXACT_STEPS_PER_TAU_P = 10.0
#: Paper rule, dilute agitated limit (section II, "dt << a/sqrt(T)"): largest move per step. [a]
MAX_MOVE_PER_STEP = 0.05


#: Regime rule (section II): a point is "ignited" if kinetic theory has a branch with
#: ``tau_p/tau_c`` above this ratio (the hottest such branch), else "quenched". [-]
IGNITION_RATIO = 1.0


def regime(ignited_ratio, ignited_T) -> tuple[str, int | None]:
    """The paper's a-priori regime rule at one (St, phi) (section II, the two ``tau_c`` estimates).

    ignited_ratio : ``tau_p/tau_c`` of each ignited branch (nan where a branch is absent). [-]
    ignited_T : ``T`` of each ignited branch. [(gamma a)^2]

    Returns ``("ignited", branch index)`` for the hottest branch with ``tau_p/tau_c >
    IGNITION_RATIO``, else ``("quenched", None)``.
    """
    import numpy as np

    ratio = np.atleast_1d(np.asarray(ignited_ratio, float))
    T = np.atleast_1d(np.asarray(ignited_T, float))
    ok = np.isfinite(ratio) & np.isfinite(T) & (ratio > IGNITION_RATIO)
    if not ok.any():
        return "quenched", None
    idx = np.flatnonzero(ok)
    return "ignited", int(idx[np.argmax(T[idx])])


#: How a run may start (``SimParams.start``): ``"cold"`` = ``T0 = 0`` (every run of the paper),
#: ``"hot"`` = ``T0`` on the ignited branch of the kinetic theory, ``"theory"`` = ``T0`` at the
#: theory's a-priori steady state (the state whose ``tau_c`` sets the time step: ignited or quenched
#: by the paper's regime rule), ``"given"`` = an explicit ``T0``.
START_RULES = ("cold", "hot", "theory", "given")
#: Start of the runs of ``sheardiff reproduce`` (``--start``). The paper starts every run cold, and
#: the heating from ``T = 0`` took 38 % of the full study's collisions (53-65 % at its densest St 5
#: and 10 points); started at the theory's steady ``T`` a run reaches the same state after the
#: transient's minimum (at the study's 24 points ``T``, ``D22``, ``D33`` within the scatter between
#: seeds of cold starts: benchmarks/README.md, 0.6.4; docs/theory.md section 10). Not a start for
#: points with two steady states (section 12 there); ``reproduce --start cold`` is the paper's protocol.
STUDY_START = "theory"


def initial_temperature(start: str, *, St: float, phi: float, e: float = 1.0, shear_rate: float = 1.0) -> float:
    """``T0`` of a cold (0), hot or theory start. [(gamma a)^2]

    Hot: the hottest steady root of the ignited closure (docs/theory.md section 3), never below
    the marginal ignited state ``omega tau_p = 5/2`` at which the dilute ignited pair is born
    (:func:`sheardiff.theory.bistability.hot_start_temperature`). Used to look for a second,
    ignited steady state where a cold start stays quenched (Tsao & Koch 1995; docs/theory.md
    section 10).

    Theory: the a-priori steady ``T`` of the paper's section II (:func:`sheardiff.theory.a_priori_temperature`:
    the hottest ignited root with ``tau_p/tau_c > IGNITION_RATIO``, else the quenched ``T``), so
    that a run starts near the state a cold start would heat up to, not above a quenched one.

    start : ``"cold"``, ``"hot"`` or ``"theory"``. St : Stokes number, finite. [-]
    phi : volume fraction. [-] e : restitution coefficient. [-] shear_rate : gamma ``> 0``. [1/time]
    """
    if start == "cold":
        return 0.0
    if start == "theory":
        from sheardiff import theory

        return float(theory.a_priori_temperature(St, phi, e, shear_rate))
    if start != "hot":
        from sheardiff.params import ParameterError

        raise ParameterError(f"initial_temperature knows start 'cold', 'hot' or 'theory'; got {start!r}")
    from sheardiff.theory.bistability import hot_start_temperature

    return float(hot_start_temperature(St, phi, e, shear_rate))


def a_priori_tau_c(St: float, phi: float, e: float = 1.0, shear_rate: float = 1.0, T0: float = 0.0) -> float:
    """The a-priori collision time of section II (see :func:`sheardiff.theory.a_priori_tau_c`). [1/gamma]"""
    from sheardiff import theory

    return float(theory.a_priori_tau_c(St, phi, e, shear_rate, T0))


def shell_width(*, St: float, phi: float, e: float, shear_rate: float, T0: float) -> float:
    """Width ``delta_shell`` of the engine's neighbour-list shells by the rule of
    :data:`SHELL_EXCURSION_FACTOR` (a numerical choice: any width gives the same collisions). [a]

    St : Stokes number (inf without drag). [-] phi : volume fraction. [-] e : restitution. [-]
    shear_rate : gamma. [1/time] T0 : initial granular temperature. [(gamma a)^2]
    """
    from sheardiff.sim import nlist

    a, b = SHELL_FREE_PATH
    delta = a + b * nlist.mean_free_path(phi)
    if shear_rate > 0:
        from sheardiff import theory

        T = float(theory.a_priori_temperature(St, phi, e, shear_rate, T0))
        excursion = math.sqrt(3.0 * max(T, 0.0)) * nlist.strain_horizon(phi, shear_rate) / shear_rate
        delta = min(SHELL_EXCURSION_FACTOR * excursion, delta)
    # (without shear there is no strain horizon, so no excursion bound: the free-path term alone)
    lo, hi = SHELL_WIDTH_BOUNDS
    return float(min(max(delta, lo), hi))


def time_step(*, St: float, tau_p: float, phi: float, e: float, shear_rate: float, T0: float,
              rule: str = DEFAULT_DT_RULE, dt_factor: float = PAPER_DT_FACTOR, integrator: str = "split") -> float:
    """The time step of a run by the named rule (module docstring). [1/gamma]

    St : Stokes number (inf without drag). [-]
    tau_p : particle relaxation time (inf without drag). [1/gamma]
    phi : solid volume fraction. [-]
    e : restitution coefficient. [-]
    shear_rate : gamma. [1/time]
    T0 : initial granular temperature. [(gamma a)^2]
    rule : ``"accuracy"`` or ``"paper"``.
    dt_factor : the paper rule's divisor (section II: 50). [-]
    integrator : ``"split"`` or ``"exact"`` (:data:`INTEGRATORS`); with exact flights the accuracy
        rule is the sampling pace :data:`EXACT_STEPS_PER_TAU_P`. [-]
    """
    from sheardiff.params import ParameterError

    if rule not in DT_RULES:
        raise ParameterError(f"dt_rule must be one of {', '.join(DT_RULES)}; got {rule!r}")
    if integrator not in INTEGRATORS:
        raise ParameterError(f"integrator must be one of {', '.join(INTEGRATORS)}; got {integrator!r}")
    tau_c = a_priori_tau_c(St, phi, e, shear_rate, T0)
    if rule == "paper":
        from sheardiff import theory

        base = min(tau_p, tau_c) if math.isfinite(tau_p) else tau_c
        dt = base / dt_factor
        g0 = float(theory.g0(phi, "carnahan-starling"))
        sqrtT_implied = math.sqrt(math.pi) / (12.0 * phi * g0 * tau_c)
        v_scale = max(math.sqrt(T0), shear_rate * 1.0, sqrtT_implied)
        return float(min(dt, MAX_MOVE_PER_STEP / v_scale))
    per_tau_p = EXACT_STEPS_PER_TAU_P if integrator == "exact" else DRAG_STEPS_PER_TAU_P
    dt = tau_p / per_tau_p if math.isfinite(tau_p) else NO_DRAG_STEP_TAU_C * tau_c
    if shear_rate > 0:
        dt = min(dt, MAX_STRAIN_PER_STEP / shear_rate)
    if not math.isfinite(dt):  # no drag and no collision time (St = inf, T0 = 0 without shear)
        dt = MAX_STRAIN_PER_STEP / shear_rate if shear_rate > 0 else 1.0
    return float(dt)
