"""Cold and hot starts: the hot start begins at the theory's T0, the summary says the start,
store keys tell the two apart, bad combinations are refused early."""
import numpy as np
import pytest

from sheardiff import settings
from sheardiff.params import ParameterError, SimParams
from sheardiff.spec import RunSpec
from sheardiff.store import run_key
from sheardiff.sweep import grid_points
from sheardiff.theory.bistability import hot_start_temperature


def test_cold_start_is_the_default_and_keeps_the_keys_of_runs_without_start():
    p = SimParams(St=5.0, phi=0.1, L=16.0)
    assert (p.start, p.T0) == ("cold", 0.0)
    assert run_key({"St": 5, "phi": 0.1}) == run_key({"St": 5, "phi": 0.1, "start": "cold"}) \
        == run_key({"St": 5, "phi": 0.1, "T0": 0.0})


def test_hot_start_takes_T0_from_the_ignited_theory_and_changes_the_key():
    p = SimParams(St=5.0, phi=0.02, L=16.0, start="hot")
    assert p.T0 == pytest.approx(hot_start_temperature(5.0, 0.02)) and p.start == "hot"
    assert settings.initial_temperature("hot", St=5.0, phi=0.02) == p.T0
    assert run_key({"St": 5, "phi": 0.02, "start": "hot"}) != run_key({"St": 5, "phi": 0.02})
    spec = RunSpec.from_inputs({"St": 5, "phi": 0.02, "start": "hot"})
    again = RunSpec.from_inputs(spec.inputs())  # a summary's inputs fed back
    assert again == spec and run_key(spec.inputs()) == run_key({"St": 5, "phi": 0.02, "start": "hot"})
    # the key keeps the label: normalised inputs (what a sweep runs) still say "hot"
    from sheardiff.store import normalise_inputs

    assert normalise_inputs({"St": 5, "phi": 0.02, "start": "hot"})["start"] == "hot"
    assert RunSpec.from_inputs(normalise_inputs({"St": 5, "phi": 0.02, "start": "hot"})).params.start == "hot"


@pytest.mark.parametrize("inputs, word", [
    ({"start": "cold", "T0": 2.0}, "start='cold' means T0 = 0"),
    ({"start": "warm"}, "start must be one of"),
    ({"start": "given"}, "needs T0 > 0"),
    ({"start": "hot", "shear_rate": 0.0, "tau_p": 5.0, "St": None}, "needs shear"),
    ({"T0": -1.0}, "T0 must be"),
])
def test_bad_starts_name_the_parameter(inputs, word):
    kw = {"St": 5.0, "phi": 0.1, "L": 16.0} | inputs
    with pytest.raises(ParameterError, match=word):
        SimParams(**kw)


def test_hot_start_velocities_have_the_theory_temperature():
    from sheardiff.sim import engine

    p = SimParams(St=5.0, phi=0.1, L=20.0, start="hot")
    st = engine.init(p)
    C = st.peculiar_velocity(p.shear_rate)
    T = float(np.mean(C**2))
    # the mean of 3N squared normals: relative standard error sqrt(2/(3N))
    assert abs(T / p.T0 - 1.0) < 4.0 * np.sqrt(2.0 / (3 * p.N))
    cold = engine.init(SimParams(St=5.0, phi=0.1, L=20.0))
    assert float(np.abs(cold.peculiar_velocity(1.0)).max()) < 1e-12


def test_summary_states_the_start_and_the_T0_used():
    import sheardiff

    res = sheardiff.simulate(St=5.0, phi=0.05, L=12.0, start="hot", collisions_per_particle=5.0,
                             transient_collisions=2.0)
    s = res.summary()
    assert s["start"] == "hot" and s["inputs"]["start"] == "hot"
    assert s["T0"] == pytest.approx(hot_start_temperature(5.0, s["inputs"]["phi"]))
    assert res.values["T_transient"][0] == pytest.approx(s["T0"], rel=4.0 * np.sqrt(2.0 / (3 * s["N"])))
    assert s["state"] in ("ignited", "quenched") and np.isfinite(s["encounter_ratio"])


def test_start_is_a_sweep_axis():
    pts = grid_points([3.0, 5.0], [0.01], axes={"e": [1.0, 0.9], "start": ["cold", "hot"]})
    assert len(pts) == 8 and {p["start"] for p in pts} == {"cold", "hot"}
    assert len({run_key(p | {"L": 16.0}) for p in pts}) == 8
    from sheardiff.cli.sweep import parse_starts

    assert parse_starts("cold,hot") == ["cold", "hot"]
    with pytest.raises(ParameterError, match="--start"):
        parse_starts("cold,given")


def test_a_dense_box_that_must_be_melted_starts_cold_and_hot():
    from sheardiff.sim import engine

    for start in ("cold", "hot"):
        p = SimParams(St=5.0, phi=0.3, L=12.0, start=start)
        st = engine.init(p)  # the lattice is melted by an equilibrium run at T0 = 1 (start 'given')
        T = float(np.mean(st.peculiar_velocity(1.0) ** 2))
        assert (T < 1e-12) if start == "cold" else abs(T / p.T0 - 1.0) < 4.0 * np.sqrt(2.0 / (3 * p.N))


def test_cli_simulate_start_hot_reports_the_start(tmp_path):
    import json

    from click.testing import CliRunner

    from sheardiff.cli import main

    js = tmp_path / "s.json"
    out = CliRunner().invoke(main, ["simulate", "--St", "5", "--phi", "0.1", "--L", "10", "--start", "hot",
                                    "--collisions-per-particle", "5", "--json", str(js)])
    assert out.exit_code == 0, out.output
    assert "start = hot" in out.output and "state = " in out.output
    s = json.loads(js.read_text())
    assert s["start"] == "hot" and s["T0"] == pytest.approx(hot_start_temperature(5.0, s["inputs"]["phi"]))
    bad = CliRunner().invoke(main, ["simulate", "--St", "5", "--phi", "0.1", "--start", "cold", "--T0", "2"])
    assert bad.exit_code == 2 and "start='cold' means T0 = 0" in bad.output


def test_theory_start_is_the_a_priori_steady_state_ignited_or_quenched():
    from sheardiff import theory
    from sheardiff.settings import regime

    for St, phi, kind in ((10.0, 0.3, "ignited"), (1.0, 0.05, "quenched")):
        p = SimParams(St=St, phi=phi, L=16.0, start="theory")
        assert p.start == "theory" and p.T0 == pytest.approx(theory.a_priori_temperature(St, phi))
        br = theory.ignited(St, phi, 1.0)
        got, k = regime([b.tau_p_over_tau_c for b in br], [b.T for b in br])
        assert got == kind
        if kind == "ignited":  # the branch whose tau_c sets the time step
            assert p.T0 == pytest.approx(br[k].T)
        else:  # the quenched T: far below the ignited closure's hot start
            assert p.T0 == pytest.approx(theory.quenched(St, phi, 1.0).T)
            assert p.T0 < 1e-2 * hot_start_temperature(St, phi)
    assert run_key({"St": 5, "phi": 0.1, "start": "theory"}) not in (
        run_key({"St": 5, "phi": 0.1}), run_key({"St": 5, "phi": 0.1, "start": "hot"}))
    with pytest.raises(ParameterError, match="start='theory' needs shear"):
        SimParams(phi=0.1, L=16.0, shear_rate=0.0, tau_p=5.0, start="theory")


def test_a_theory_start_reaches_the_steady_state_of_a_cold_start_sooner():
    """The same steady T (within the errors of both) with a shorter transient: the heating from
    T = 0 is what a theory start skips (St 5, phi 0.2). The detected end of the transient
    (``t_steady``) is compared, not the window start: in this small box the heating (8-16 time
    units over seeds 1-3) ends before the 3 tau_p minimum of the transient, which both runs then
    wait for; for the same reason the theory start need not take fewer collisions here. (At N = 330
    the steady T of one run scatters by more than its block error: seed 3 gives 8.3 +- 0.2 cold and
    10.7 +- 0.3 from the theory, so one seed is compared.)"""
    import sheardiff

    kw = dict(St=5.0, phi=0.2, L=12.0, collisions_per_particle=100.0, seed=1)
    cold = sheardiff.simulate(**kw).summary()
    warm = sheardiff.simulate(start="theory", **kw).summary()
    err = np.hypot(cold["T_err"], warm["T_err"])
    assert abs(warm["T"] - cold["T"]) < 4.0 * err + 0.02 * cold["T"]
    assert warm["t_steady"] < cold["t_steady"] - 2.0
    assert warm["window_start"] <= cold["window_start"]


def test_reproduce_starts_the_study_at_the_theory_and_cold_keeps_the_papers_keys():
    from sheardiff.cli.reproduce import FULL, study_points

    pts = study_points(FULL)
    assert len(pts) == 24 and {p["start"] for p in pts} == {settings.STUDY_START} == {"theory"}
    cold = study_points(FULL, start="cold")
    assert all("start" not in p for p in cold)
    assert run_key(cold[0]) == run_key({k: v for k, v in pts[0].items() if k != "start"})
