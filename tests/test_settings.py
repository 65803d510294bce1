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


def test_with_exact_flights_the_step_is_the_sampling_pace():
    """No splitting to resolve: tau_p / EXACT_STEPS_PER_TAU_P, capped by the strain per step."""
    assert SimParams(St=1.0, phi=0.1, integrator="exact").dt == pytest.approx(1.0 / settings.EXACT_STEPS_PER_TAU_P)
    assert SimParams(St=5.0, phi=0.1, integrator="exact").dt == pytest.approx(settings.MAX_STRAIN_PER_STEP)
    kw = dict(St=1.0, tau_p=1.0, phi=0.1, e=1.0, shear_rate=1.0, T0=0.0)
    assert settings.time_step(**kw, integrator="exact") > settings.time_step(**kw)
    with pytest.raises(ParameterError, match="integrator"):
        settings.time_step(**kw, integrator="verlet")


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


def _width(St, phi, **kw):
    return settings.shell_width(St=St, phi=phi, e=kw.get("e", 1.0), shear_rate=kw.get("shear_rate", 1.0),
                                T0=kw.get("T0", 0.0))


def test_shell_width_is_thin_where_the_suspension_is_quenched_and_thick_where_it_is_hot_and_dilute():
    lo, hi = settings.SHELL_WIDTH_BOUNDS
    assert _width(1.0, 0.05) == lo  # quenched: the excursion between rebuilds is tiny
    assert _width(10.0, 0.05) == hi  # hot and dilute: long flights, bounded above
    # in between it follows the excursion sqrt(3 T) s_max / gamma of the a-priori T
    from sheardiff import theory
    from sheardiff.sim import nlist

    T = theory.a_priori_temperature(3.5, 0.05, 1.0, 1.0, 0.0)
    xi = math.sqrt(3.0 * T) * nlist.strain_horizon(0.05, 1.0)
    assert _width(3.5, 0.05) == pytest.approx(settings.SHELL_EXCURSION_FACTOR * xi, rel=1e-12)


def test_shell_width_of_a_dense_hot_suspension_follows_the_mean_free_path():
    from sheardiff.sim import nlist

    a, b = settings.SHELL_FREE_PATH
    for phi in (0.3, 0.45):
        assert _width(10.0, phi) == pytest.approx(a + b * nlist.mean_free_path(phi), rel=1e-12)
    widths = [_width(10.0, phi) for phi in (0.2, 0.25, 0.3, 0.35, 0.45)]
    assert widths == sorted(widths, reverse=True)  # thinner as the free path shortens


def test_shell_width_scales_with_the_shear_rate_as_a_length():
    """Doubling gamma at fixed St doubles T (units (gamma a)^2) and halves the time between
    rebuilds: the width, a length, does not change."""
    for St, phi in ((1.0, 0.3), (3.5, 0.05), (5.0, 0.15)):
        assert _width(St, phi, shear_rate=2.0) == pytest.approx(_width(St, phi), rel=1e-9)


def test_without_shear_the_shell_width_is_the_free_path_term_alone():
    """No strain horizon, so no excursion bound: ``clip(a + b lambda)`` at any T0 and St, the
    same width as the sheared rule gives where the free path is the smaller term."""
    from sheardiff.sim import nlist

    a, b = settings.SHELL_FREE_PATH
    lo, hi = settings.SHELL_WIDTH_BOUNDS
    for phi in (0.05, 0.15, 0.3, 0.45):
        want = min(max(a + b * nlist.mean_free_path(phi), lo), hi)
        for St, T0 in ((math.inf, 1.0), (math.inf, 100.0), (2.0, 1.0)):
            assert _width(St, phi, shear_rate=0.0, T0=T0) == pytest.approx(want, rel=1e-12)
    assert _width(math.inf, 0.05, shear_rate=0.0, T0=1.0) == hi  # a dilute gas: long free paths
    assert _width(math.inf, 0.45, shear_rate=0.0, T0=1.0) == pytest.approx(_width(10.0, 0.45), rel=1e-12)


def test_shell_width_is_filled_by_the_rule_and_an_explicit_one_is_checked():
    p = SimParams(St=1.0, phi=0.3)
    assert p.shell_width == _width(1.0, 0.3)
    assert SimParams(St=1.0, phi=0.3, shell_width=0.7).shell_width == 0.7
    for bad in (0.0, 0.01, 5.0, math.nan, math.inf):
        with pytest.raises(ParameterError, match="shell_width"):
            SimParams(St=1.0, phi=0.3, shell_width=bad)
