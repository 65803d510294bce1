"""The paper's settings and the time-step rules (paper section II)."""
import math

import pytest

from sheardiff import settings
from sheardiff.params import ParameterError, SimParams
from sheardiff.theory import a_priori_tau_c


def test_paper_rule_is_min_of_tau_p_and_a_priori_tau_c_over_50():
    for St, phi in ((10.0, 0.3), (1.0, 0.05), (3.5, 0.15)):  # points where the move cap is slack
        p = SimParams(St=St, phi=phi, dt_rule="paper")
        assert p.dt == pytest.approx(min(St, a_priori_tau_c(St, phi)) / 50.0, rel=1e-12)


def test_paper_rule_caps_the_move_per_step_in_a_dilute_agitated_gas():
    """Section II: dt << a/sqrt(T); sqrt(T) from the Enskog tau_c = a sqrt(pi)/(12 phi g0 sqrt(T))."""
    St, phi = 10.0, 0.05
    tau_c = a_priori_tau_c(St, phi)
    g0 = (1 - phi / 2) / (1 - phi) ** 3  # Carnahan-Starling, written out
    sqrt_T = math.sqrt(math.pi) / (12 * phi * g0 * tau_c)
    cap = settings.MAX_MOVE_PER_STEP / sqrt_T
    assert cap < min(St, tau_c) / 50.0  # the cap binds here
    assert SimParams(St=St, phi=phi, dt_rule="paper").dt == pytest.approx(cap, rel=1e-12)


def test_accuracy_rule_resolves_the_drag_time_and_caps_the_strain():
    p = SimParams(St=1.0, phi=0.1)
    assert p.dt == pytest.approx(1.0 / settings.DRAG_STEPS_PER_TAU_P)
    p = SimParams(St=10.0, phi=0.1)  # tau_p/20 = 0.5 > the strain cap
    assert p.dt == pytest.approx(settings.MAX_STRAIN_PER_STEP)
    p = SimParams(St=1.0, phi=0.1, shear_rate=4.0)  # tau_p = 0.25: dt = tau_p/40 inside the strain cap
    assert p.dt == pytest.approx(0.25 / settings.DRAG_STEPS_PER_TAU_P)


def test_without_drag_the_step_follows_the_collision_time():
    p = SimParams(tau_p=math.inf, shear_rate=0.0, T0=1.0, phi=0.3)
    assert p.dt == pytest.approx(settings.NO_DRAG_STEP_TAU_C * a_priori_tau_c(math.inf, 0.3, 1.0, 0.0, 1.0))


def test_an_explicit_dt_wins_and_an_unknown_rule_is_refused():
    assert SimParams(St=5.0, phi=0.1, dt=0.01).dt == 0.01
    with pytest.raises(ParameterError, match="dt_rule"):
        SimParams(St=5.0, phi=0.1, dt_rule="fast")


def test_the_study_grids_are_the_papers():
    assert settings.PAPER.L == 48.0 and settings.PAPER.collisions_per_particle == 600.0
    assert settings.PAPER_ST == (10.0, 5.0, 3.5, 1.0)
    assert settings.PAPER_PHI == (0.05, 0.10, 0.15, 0.20, 0.25, 0.30)


def test_a_box_beyond_the_machines_memory_is_refused_early():
    with pytest.raises(ParameterError, match="GiB"):
        SimParams(St=5.0, phi=0.15, L=1e9)
