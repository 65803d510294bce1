"""The run loop: checkpoints resume a killed run to the same summary; foreign checkpoints are refused."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from sheardiff.params import ParameterError
from sheardiff.result import from_json
from sheardiff.simulation import Simulation, _Progress
from sheardiff.spec import RunSpec

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

RUN = ["--St", "5", "--phi", "0.15", "--L", "16", "--collisions-per-particle", "1000", "--dt-rule", "paper",
       "--seed", "4", "-q"]
VOLATILE = ("wall_time_s", "resumed_from_time")


def _cli(args, **kw):
    return subprocess.Popen([sys.executable, "-m", "sheardiff.cli", "simulate", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def test_a_run_killed_with_sigkill_resumes_to_the_uninterrupted_summary(tmp_path):
    ckpt, resumed, fresh = tmp_path / "run.ckpt", tmp_path / "resumed.json", tmp_path / "fresh.json"
    p = _cli(RUN + ["--checkpoint", str(ckpt), "--checkpoint-every", "0.2", "--json", str(resumed)])
    t0 = time.monotonic()
    while not ckpt.exists() and time.monotonic() - t0 < 120 and p.poll() is None:
        time.sleep(0.05)
    time.sleep(0.5)
    assert p.poll() is None and ckpt.exists(), "the run ended before it could be killed: make it longer"
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    assert ckpt.exists() and not resumed.exists()
    again = _cli(RUN + ["--checkpoint", str(ckpt), "--json", str(resumed)])
    assert again.wait() == 0, again.stderr.read()
    assert not ckpt.exists()  # removed once the run completed
    plain = _cli(RUN + ["--json", str(fresh)])
    assert plain.wait() == 0, plain.stderr.read()
    a, b = (from_json(f.read_text()) for f in (resumed, fresh))
    assert a["resumed_from_time"] is not None and a["resumed_from_time"] > 0 and b["resumed_from_time"] is None
    for k in VOLATILE:
        a.pop(k), b.pop(k)
    assert a == b  # bit-identical: the same floats, not approximately equal


def test_a_checkpoint_of_another_run_is_refused(tmp_path):
    spec = RunSpec.from_inputs({"St": 5.0, "phi": 0.15, "L": 12, "dt_rule": "paper"})
    sim = Simulation(spec)
    sim._setup()
    path = tmp_path / "a.ckpt"
    sim.save(path)
    assert Simulation.load(path, spec).state.time == sim.state.time
    other = RunSpec.from_inputs({"St": 5.0, "phi": 0.15, "L": 12, "dt_rule": "paper", "seed": 1})
    with pytest.raises(ParameterError, match="another run"):
        Simulation.load(path, other)
    path.write_bytes(b"not a checkpoint")
    with pytest.raises(ParameterError, match="unreadable"):
        Simulation.load(path, spec)


def test_strict_json_summary_parses_with_a_strict_parser(tmp_path):
    out = tmp_path / "s.json"
    p = _cli(["--tau-p", "inf", "--shear-rate", "0", "--T0", "1", "--phi", "0.2", "--L", "10",
              "--collisions-per-particle", "20", "-q", "--json", str(out)])
    assert p.wait() == 0, p.stderr.read()

    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")

    d = json.loads(out.read_text(), parse_constant=refuse)
    assert d["inputs"]["St"] == "inf" and from_json(out.read_text())["inputs"]["St"] == float("inf")


def test_the_result_does_not_depend_on_how_many_samples_one_kernel_call_records(monkeypatch):
    import sheardiff.simulation as simulation

    spec = RunSpec.from_inputs({"St": 3.0, "phi": 0.2, "L": 10.0, "collisions_per_particle": 40.0, "seed": 2})
    big = Simulation(spec).run().summary()
    monkeypatch.setattr(simulation, "SNAPSHOT_BUDGET_BYTES", 1)  # one sample per kernel call
    small = Simulation(spec).run().summary()
    for k in VOLATILE:
        big.pop(k), small.pop(k)
    assert big == small


def test_an_early_window_is_kept_on_the_plateau_and_resumes_from_a_checkpoint(tmp_path):
    """The averaging window opens before the plateau is confirmed and is kept when the confirmed
    plateau starts at or before it (t_steady <= window_start < the confirmation); a checkpoint
    taken while that window is open resumes to the uninterrupted summary."""
    spec = RunSpec.from_inputs(dict(St=3.5, phi=0.2, L=12, collisions_per_particle=50, seed=0, dt_rule="paper"))
    sim = Simulation(spec)
    sim._setup()
    bar = _Progress(False, 50.0)
    path = tmp_path / "window.ckpt"
    saved = False
    while sim.phase == "transient":
        sim._transient_step(bar)
        if sim.phase == "transient" and sim.window_step is not None and not saved:
            sim.save(path)
            saved = True
    confirmed = sim.state.time
    assert saved, "the window did not open before the confirmation: choose a longer transient"
    res = sim.run()
    plain = res.summary()
    resumed = Simulation.load(path, spec).run().summary()
    assert plain["t_steady"] <= plain["window_start"] < confirmed
    assert res.diagnostics["averaging_time"] == pytest.approx(plain["time"] - plain["window_start"], abs=1e-9)
    # the kept window's samples are equally spaced from its start, across the confirmation
    t = np.asarray(res.values["time"])
    assert t[0] == pytest.approx(plain["window_start"], abs=1e-12) and t[0] < confirmed < t[-1]
    np.testing.assert_allclose(np.diff(t), res.diagnostics["sample_interval"], rtol=1e-9)
    for k in plain:
        if k not in VOLATILE:
            assert resumed[k] == plain[k], k


def _volatile_free(summary):
    return {k: v for k, v in summary.items() if k not in VOLATILE}


def test_the_samplers_in_a_second_thread_give_the_result_of_one_thread_to_the_bit(tmp_path, monkeypatch):
    """The samplers take the samples of one kernel call while the engine computes the next: the
    same samples in the same order, so the same summary, series and trajectory (an early window
    that is kept, many kernel calls, a trajectory with its transient); and they did run beside
    the engine, in the second thread."""
    import threading

    import sheardiff.simulation as simulation
    from sheardiff.samplers import default_samplers
    from sheardiff.trajectory import Trajectory

    gsd_hoomd = pytest.importorskip("gsd.hoomd")
    spec = RunSpec.from_inputs(dict(St=3.5, phi=0.2, L=12, collisions_per_particle=50, seed=0, dt_rule="paper"))
    monkeypatch.setattr(simulation, "SNAPSHOT_BUDGET_BYTES", 200_000)  # several kernel calls per batch
    runs, threads = {}, set()
    for threaded in (False, True):
        samplers = default_samplers(spec.control)
        first = type(samplers[0])
        take = first.sample_batch

        def noting(self, frames, take=take):
            threads.add((threaded, threading.current_thread().name))
            return take(self, frames)

        monkeypatch.setattr(first, "sample_batch", noting)
        path = tmp_path / f"{threaded}.gsd"
        res = Simulation(spec, samplers).run(analysis_thread=threaded,
                                             trajectory=Trajectory(path, every=0.1, transient=True))
        with gsd_hoomd.open(path, "r") as f:
            frames = [(f[i].log["sheardiff/time"][0], f[i].particles.position.copy()) for i in range(len(f))]
        runs[threaded] = (res, frames)
        monkeypatch.setattr(first, "sample_batch", take)
    (a, fa), (b, fb) = runs[False], runs[True]
    assert a.summary()["t_steady"] <= a.summary()["window_start"]
    assert _volatile_free(a.summary()) == _volatile_free(b.summary())
    for name, values in a.values.items():
        if name in VOLATILE:
            continue
        np.testing.assert_array_equal(np.asarray(values), np.asarray(b.values[name]), err_msg=name)
    assert len(fa) == len(fb) > 10
    for (ta, xa), (tb, xb) in zip(fa, fb):
        assert ta == tb
        np.testing.assert_array_equal(xa, xb)
    names = {name for threaded, name in threads if threaded}
    assert names and all(n.startswith("sheardiff-samplers") for n in names)
    assert {name for threaded, name in threads if not threaded} == {threading.main_thread().name}


def test_a_samplers_error_in_the_second_thread_is_raised_by_the_run(monkeypatch):
    from sheardiff.samplers import default_samplers

    spec = RunSpec.from_inputs(dict(St=3.0, phi=0.2, L=10.0, collisions_per_particle=40.0, seed=2))
    samplers = default_samplers(spec.control)
    calls = []

    def failing(frames):
        calls.append(len(frames))
        if len(calls) == 3:
            raise ValueError("sampler failed on its third batch")

    monkeypatch.setattr(samplers[-1], "sample_batch", failing)
    with pytest.raises(ValueError, match="third batch"):
        Simulation(spec, samplers).run(analysis_thread=True)
    assert len(calls) == 3


def test_the_progress_bar_says_so_while_the_kernels_compile(monkeypatch):
    """A cold numba cache costs about a minute before the first collision: the bar names it."""
    from sheardiff import simulation
    from sheardiff.sim import engine

    for compiled, desc in ((False, "compiling the kernels (once)"), (True, "transient")):
        monkeypatch.setattr(engine, "kernels_compiled", lambda c=compiled: c)
        bar = simulation._Progress(True, 10.0)
        try:
            assert bar.bar.desc == desc
        finally:
            bar.close()
