"""The canonical run specification: equal runs give equal inputs and equal store keys."""
import math

import pytest

from sheardiff.params import ParameterError
from sheardiff.spec import RunControl, RunSpec
from sheardiff.store import run_key

SPELLINGS = [{"St": 1, "phi": 0.1}, {"St": 1.0, "phi": 0.1}, {"St": 1, "phi": 0.1, "L": 48},
             {"St": 1, "phi": 0.1, "L": 48.0, "transient_collisions": 20.0},
             {"St": 1, "phi": 0.1, "progress": True, "checkpoint": "x.ckpt", "checkpoint_every": 5}]


def test_four_spellings_of_one_run_give_one_key():
    keys = {run_key(d) for d in SPELLINGS}
    assert len(keys) == 1


def test_a_different_input_gives_a_different_key():
    base = run_key({"St": 1, "phi": 0.1})
    for change in ({"seed": 1}, {"L": 32}, {"dt_rule": "paper"}, {"samples_per_tau": 5}, {"e": 0.9},
                   {"integrator": "exact"}):
        assert run_key({"St": 1, "phi": 0.1, **change}) != base, change


def test_the_default_integrator_keeps_the_keys_of_runs_from_before_the_option():
    spec = RunSpec.from_inputs({"St": 1, "phi": 0.1, "integrator": "split"})
    assert "integrator" not in spec.key_inputs() and spec.inputs()["integrator"] == "split"
    assert run_key(spec.key_inputs()) == run_key({"St": 1, "phi": 0.1})
    exact = RunSpec.from_inputs({"St": 1, "phi": 0.1, "integrator": "exact"})
    assert exact.key_inputs()["integrator"] == "exact"
    assert exact.params.dt == pytest.approx(0.1)  # exact flights: dt paces the samples (tau_p / 10)


def test_tau_p_and_st_spell_the_same_sheared_run():
    a = RunSpec.from_inputs({"tau_p": 5, "phi": 0.1, "shear_rate": 1.0})
    b = RunSpec.from_inputs({"St": 5.0, "phi": 0.1})
    assert a.key_inputs() == b.key_inputs() and run_key(a.inputs()) == run_key(b.inputs())


def test_inputs_of_a_summary_fed_back_give_the_same_spec():
    spec = RunSpec.from_inputs({"St": 3.5, "phi": 0.2, "L": 24, "dt_rule": "paper"})
    again = RunSpec.from_inputs(spec.inputs())
    assert again == spec
    eq = RunSpec.from_inputs({"tau_p": math.inf, "shear_rate": 0.0, "T0": 1.0, "phi": 0.3})
    assert RunSpec.from_inputs(eq.inputs()) == eq and eq.inputs()["St"] == math.inf


def test_types_are_normalised():
    spec = RunSpec.from_inputs({"St": 2, "phi": 0.1, "seed": 3.0, "block_length": 16.0})
    assert type(spec.params.St) is float and type(spec.params.seed) is int
    assert type(spec.control.block_length) is int


@pytest.mark.parametrize("inputs, word", [
    ({"St": 1, "phi": 0.1, "colisions_per_particle": 3}, "colisions_per_particle"),
    ({"St": "five", "phi": 0.1}, "St"), ({"St": 1, "phi": 0.1, "seed": 1.5}, "seed"),
    ({"St": 1, "phi": 0.1, "block_length": 2}, "block_length"), ({"St": 1}, "phi"),
    ({"St": 1, "phi": 0.1, "dt_rule": "fast"}, "dt_rule"), ({"St": 1, "phi": 0.1, "dt": -1.0}, "dt"),
    ({"St": 1, "phi": 0.1, "tau_p": 3.0}, "St or tau_p"),
    ({"St": 1, "phi": 0.1, "integrator": "verlet"}, "integrator"),
])
def test_bad_inputs_name_the_parameter(inputs, word):
    with pytest.raises(ParameterError, match=word):
        RunSpec.from_inputs(inputs)


def test_run_control_defaults_are_the_documented_ones():
    c = RunControl()
    assert (c.transient_collisions, c.samples_per_tau, c.block_length, c.n_groups) == (20.0, 10.0, 16, 8)
