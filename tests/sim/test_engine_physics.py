"""Physics of the engine: no overlaps, equilibrium hard-sphere gas (Enskog / Carnahan-Starling),
energy balance in shear, dt convergence."""
import math

import numpy as np
import pytest

from sheardiff.params import SimParams
from sheardiff.sim import engine
from sheardiff.sim.cells import brute_force_pairs
from sheardiff.sim.box import le_offset


def g_cs(phi):
    return (1 - phi / 2) / (1 - phi) ** 3


@pytest.mark.parametrize("phi,St", [(0.3, 10.0), (0.45, 10.0), (0.45, 1.0)])
def test_no_overlap_in_short_sheared_runs(phi, St):
    p = SimParams(phi=phi, St=St, L=12.0, T0=1.0, seed=1)
    s = engine.init(p)
    s.dt = 0.01  # coarser than the rule: more collisions per step, a harder test
    s = engine.advance(s, p, 1500)
    assert s.n_collisions > 10 * p.N
    assert s.max_overlap < 1e-9
    assert brute_force_pairs(s.x, p.L, le_offset(s.time * p.shear_rate, p.L), 2.0 - 1e-9) == set()


def test_no_overlap_with_strong_drag_and_inelastic_grazing_contacts():
    """Regression: the drag correction at an impulse must never leave a pair approaching at
    contact (grazing, e small, St = 1); the plain rule is the fallback."""
    p = SimParams(phi=0.45, St=1.0, e=0.3, L=12.0, T0=1.0, dt_rule="paper")  # 400 short steps
    s = engine.advance(engine.init(p), p, 400)
    assert s.max_overlap < 1e-9
    assert brute_force_pairs(s.x, p.L, le_offset(s.time * p.shear_rate, p.L), 2.0 - 1e-9) == set()


def equilibrium_gas(phi, L, t_run, seed=0, warm_collisions=10.0):
    """Collision frequency and pressure of a hard-sphere gas (no drag, no shear).

    Returns (freq/sqrt(T), its error, Enskog-CS, P/T, its error, CS, final state, initial
    state); errors from 10 blocks. The first ``warm_collisions`` per particle are discarded (RSA
    is not equilibrium).
    """
    p = SimParams(phi=phi, tau_p=math.inf, shear_rate=0.0, T0=1.0, L=L, seed=seed)
    s = engine.init(p)
    s_init = s
    t_warm = warm_collisions * math.sqrt(math.pi) / (12 * phi * g_cs(phi))
    s = engine.advance(s, p, int(t_warm / s.dt))
    n_blocks = 10
    steps = int(t_run / s.dt / n_blocks)
    freq, press = [], []
    N, V = p.N, p.L**3
    for _ in range(n_blocks):
        s1 = engine.advance(s, p, steps)
        dt = s1.time - s.time
        C = s1.peculiar_velocity(p.shear_rate)
        T = (C**2).sum() / (3 * (N - 1))
        nc = s1.n_collisions - s.n_collisions
        vir = np.trace(s1.virial - s.virial) / 3.0
        freq.append(2 * nc / (N * dt) / math.sqrt(T))
        press.append(((C**2).sum() / 3.0 + vir / dt) / (V * T))
        s = s1
    freq, press = np.array(freq), np.array(press)
    n = N / V
    ref_freq = 12 * phi * g_cs(phi) / math.sqrt(math.pi)
    ref_press = n * (1 + 4 * phi * g_cs(phi))
    err = lambda a: a.std(ddof=1) / math.sqrt(len(a))
    return freq.mean(), err(freq), ref_freq, press.mean(), err(press), ref_press, s, s_init


@pytest.mark.parametrize("phi", [0.1, 0.3])
def test_equilibrium_gas_collision_frequency_and_pressure(phi):
    f, fe, fr, P, Pe, Pr, s, s0 = equilibrium_gas(phi, 12.0, t_run=40.0 if phi < 0.2 else 15.0)
    assert s.max_overlap < 1e-9
    # elastic collisions without drag or shear conserve the kinetic energy of the whole gas
    # (to roundoff over thousands of collisions); measured, not the engine's own loss counter
    assert s.n_collisions > 20 * s.N
    ke0 = 0.5 * (s0.peculiar_velocity(0.0) ** 2).sum()
    ke1 = 0.5 * (s.peculiar_velocity(0.0) ** 2).sum()
    assert abs(ke1 - ke0) < 1e-11 * ke0, (ke0, ke1)
    assert abs(f / fr - 1) < max(4 * fe / fr, 0.03), (f, fe, fr)
    assert abs(P / Pr - 1) < max(4 * Pe / Pr, 0.03), (P, Pe, Pr)


@pytest.mark.parametrize("e", [0.9, 0.5])
def test_recorded_collisional_loss_is_the_measured_kinetic_energy_drop(e):
    """Inelastic gas without drag or shear (homogeneous cooling): nothing but collisions changes
    the kinetic energy, so the engine's cumulative ``energy_loss`` must equal the drop of the
    kinetic energy computed from the velocities, and both must be clearly positive."""
    p = SimParams(phi=0.2, tau_p=math.inf, shear_rate=0.0, T0=1.0, e=e, L=12.0, seed=6)
    s0 = engine.init(p)
    s = engine.advance(s0, p, 3000)
    assert s.n_collisions > 5 * p.N and s.max_overlap < 1e-9
    ke0 = 0.5 * (s0.v ** 2).sum()
    ke1 = 0.5 * (s.v ** 2).sum()
    assert ke0 - ke1 > 0.05 * ke0  # the gas has cooled noticeably
    assert s.energy_loss == pytest.approx(ke0 - ke1, rel=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("phi", [0.05, 0.15, 0.3, 0.4, 0.45])
def test_equilibrium_gas_to_one_percent(phi):
    L = 24.0 if phi >= 0.3 else 30.0
    t_run = 1000.0 * math.sqrt(math.pi) / (12 * phi * g_cs(phi))  # 1000 collisions per particle
    f, fe, fr, P, Pe, Pr, s, _ = equilibrium_gas(phi, L, t_run=t_run, warm_collisions=30.0)
    print(f"phi={phi}: freq {f:.4f}+-{fe:.4f} (Enskog-CS {fr:.4f}), P {P:.5f}+-{Pe:.5f} (CS {Pr:.5f})")
    assert abs(f / fr - 1) < 0.01 + 3 * fe / fr
    assert abs(P / Pr - 1) < 0.01 + 3 * Pe / Pr


def shear_energy_balance(St, e, phi=0.15, L=12.0, seed=4, t_warm=20.0, t_avg=40.0, dt_factor=50.0,
                         integrator="split"):
    """Terms of d(KE_pec)/dt = -gamma V (n T12 + Pc12) - 3 N T / tau_p - collisional loss rate."""
    p = SimParams(phi=phi, St=St, e=e, L=L, T0=1.0, seed=seed, dt_factor=dt_factor, dt_rule="paper",
                  integrator=integrator)
    s = engine.init(p)
    s = engine.advance(s, p, int(t_warm / s.dt))
    every = 5
    n_samp = int(t_avg / s.dt / every)
    s0 = s
    ke0 = 0.5 * (s.peculiar_velocity(p.shear_rate) ** 2).sum()
    # trapezoid in time of the kinetic terms, sampled every `every` steps
    samples = []
    def kin(st):
        C = st.peculiar_velocity(p.shear_rate)
        return (C[:, 0] * C[:, 1]).sum(), (C**2).sum()
    samples.append(kin(s))
    for k in range(n_samp):
        s = engine.advance(s, p, every)
        samples.append(kin(s))
    samples = np.array(samples)
    w = np.ones(len(samples)); w[0] = w[-1] = 0.5
    span = s.time - s0.time
    mean = (w[:, None] * samples).sum(0) / w.sum()
    gamma, V = p.shear_rate, p.L**3
    production = -gamma * (mean[0] + (s.virial[1, 0] - s0.virial[1, 0]) / span) / V
    drag = mean[1] / p.tau_p / V
    loss = (s.energy_loss - s0.energy_loss) / span / V
    ke1 = 0.5 * (s.peculiar_velocity(p.shear_rate) ** 2).sum()
    dke = (ke1 - ke0) / span / V
    return production, drag, loss, dke, s


@pytest.mark.parametrize("St,e,integrator", [(5.0, 1.0, "split"), (3.0, 0.7, "split"), (3.0, 0.7, "exact")])
def test_energy_balance_in_shear(St, e, integrator):
    prod, drag, loss, dke, s = shear_energy_balance(St, e, integrator=integrator)
    assert s.max_overlap < 1e-9
    assert prod > 0 and drag > 0
    if e < 1:
        assert loss > 0.05 * prod
    else:
        assert loss < 1e-12 * prod
    # steady state: shear work = drag dissipation + collisional loss, within statistics
    assert abs(prod - drag - loss) < 0.05 * prod, (prod, drag, loss, dke)
    # the same balance integrated over the window, with the change of kinetic energy, is exact
    # up to the time discretisation (KDK, trapezoid sampling of the kinetic terms)
    residual = prod - drag - loss - dke
    assert abs(residual) < 0.005 * prod, (prod, drag, loss, dke)


def _short_run(dt, t_end=0.4):
    p = SimParams(phi=0.25, St=1.0, L=9.0, T0=1.0, seed=8)
    s = engine.init(p)
    s.dt = dt
    return engine.advance(s, p, int(round(t_end / dt)))


def test_sheared_run_with_collisions_converges_at_second_order_in_dt():
    """Same initial state, strong drag (St = 1), ~40 collisions: KDK with the drag correction
    at impulses converges like dt^2 in positions and velocities."""
    dts = np.array([0.02, 0.01, 0.005, 0.0025])
    ref = _short_run(0.0003125)
    runs = [_short_run(dt) for dt in dts]
    assert all(r.n_collisions == ref.n_collisions for r in runs) and ref.n_collisions > 20
    ev = np.array([np.abs(r.v - ref.v).max() for r in runs])
    ex = np.array([np.abs(r.x - ref.x).max() for r in runs])
    order_v = np.polyfit(np.log(dts), np.log(ev), 1)[0]
    order_x = np.polyfit(np.log(dts), np.log(ex), 1)[0]
    assert 1.7 < order_v < 2.5 and 1.7 < order_x < 2.5, (ev, ex)


def _steady_T(dt, t_warm=25.0, t_avg=60.0):
    p = SimParams(phi=0.15, St=5.0, L=24.0, seed=1)
    s = engine.init(p)
    s.dt = dt
    s = engine.advance(s, p, int(t_warm / dt))
    every = max(1, int(0.1 / dt))
    T = []
    for _ in range(int(t_avg / (every * dt))):
        s = engine.advance(s, p, every)
        T.append((s.peculiar_velocity(p.shear_rate) ** 2).mean())
    T = np.array(T[: len(T) // 10 * 10]).reshape(10, -1).mean(axis=1)
    return T.mean(), T.std(ddof=1) / math.sqrt(10)


@pytest.mark.slow
def test_steady_temperature_in_shear_is_converged_in_dt():
    """Steady T at St = 5, phi = 0.15 with the rule's dt and with 4x and 20x longer steps agree
    within statistics (collisions are exact; only the drag splitting depends on dt)."""
    dt_rule = SimParams(phi=0.15, St=5.0, L=24.0, dt_rule="paper").dt
    ref, ref_err = _steady_T(dt_rule)
    for factor in (4.0, 20.0):
        T, err = _steady_T(factor * dt_rule)
        print(f"dt = {factor * dt_rule:.4f}: T = {T:.3f} +- {err:.3f} (rule dt: {ref:.3f} +- {ref_err:.3f})")
        assert abs(T - ref) < 3.5 * math.hypot(err, ref_err) + 0.01 * ref


def test_restep_keeps_the_time_and_the_box_so_a_run_goes_on_without_overlap():
    """Switching dt mid-run (engine.restep): the time stays step * dt to roundoff, dt moves by at
    most dt / (2 t), and the box's Lees-Edwards offset is unchanged, so no pair is put in overlap
    and the run goes on; setting dt alone would jump the time to step * dt_new."""
    p = SimParams(phi=0.3, St=10.0, L=12.0, T0=1.0, seed=2)
    s = engine.advance(engine.init(p), p, 37)  # t = 37 * 0.125
    for dt in (0.03, 0.1, 0.7):
        r = engine.restep(s, dt)
        assert r.step * r.dt == pytest.approx(s.time, rel=1e-14) and r.time == pytest.approx(s.time, rel=1e-14)
        assert abs(r.dt / dt - 1) <= dt / (2 * s.time) + 1e-15
        assert le_offset(r.step * r.dt * p.shear_rate, p.L) == pytest.approx(le_offset(s.time * p.shear_rate, p.L),
                                                                              abs=1e-12)
        r = engine.advance(r, p, 20)
        assert r.max_overlap < 1e-9
        assert brute_force_pairs(r.x, p.L, le_offset(r.time * p.shear_rate, p.L), 2.0 - 1e-9) == set()
    naive = s.copy()
    naive.dt = 0.03
    assert abs(naive.step * naive.dt - s.time) > 1.0  # what restep avoids
    fresh = engine.restep(engine.init(p), 0.05)
    assert fresh.dt == 0.05 and fresh.step == 0
