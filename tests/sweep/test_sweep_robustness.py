"""Sweeps: a killed Dask worker, longest runs first, clean one-line errors for bad environments."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import cloudpickle
import pytest
from click.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parent))
import sheardiff_synthetic_runs as synth  # noqa: E402

import sheardiff  # noqa: E402
import sheardiff.store as store_mod  # noqa: E402
from sheardiff.cli import main  # noqa: E402
from sheardiff.errors import SchedulerError, StoreError  # noqa: E402
from sheardiff.sweep import grid_points, order_by_cost, plan, predicted_cost, run_sweep  # noqa: E402
from sheardiff.sweep.runner import connect  # noqa: E402

cloudpickle.register_pickle_by_value(synth)

TINY = {"L": 10.0, "collisions_per_particle": 10.0}
SRC = str(Path(sheardiff.__file__).resolve().parents[1])


# --------------------------------------------------------------------------- killed worker
def test_sigkill_of_a_dask_worker_mid_sweep_still_completes_every_point(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEARDIFF_TEST_SLEEP", "0.8")  # inherited by the worker processes
    pts = grid_points([1.0, 3.5], [0.05, 0.10, 0.15, 0.20], **TINY)
    store_dir = tmp_path / "s"
    out = {}
    with connect(workers=2) as client:
        pids = client.run(os.getpid)  # worker address -> pid
        assert len(pids) == 2
        t = threading.Thread(target=lambda: out.setdefault("rep", run_sweep(
            pts, store_dir, client=client, run_fn=synth.slow_synthetic_run, progress=False)))
        t.start()
        deadline = time.time() + 60
        while time.time() < deadline and not list((store_dir / "runs").glob("*.nc")):
            time.sleep(0.05)
        busy = [addr for addr, keys in client.processing().items() if keys and addr in pids]
        assert busy, "no worker was running a task"
        os.kill(pids[busy[0]], signal.SIGKILL)  # mid-task
        t.join(120)
        assert not t.is_alive()
        assert pids[busy[0]] not in client.run(os.getpid).values()  # that process is gone
    rep = out["rep"]
    assert (rep.n_submitted, rep.n_complete, rep.n_failed) == (8, 8, 0), rep.failures
    df = store_mod.open(store_dir)
    assert len(df) == 8 and set(df["status"]) == {"complete"}


# --------------------------------------------------------------------------- longest first
def test_predicted_cost_grows_with_particles_and_collisions_and_respects_max_time():
    base = {"St": 3.5, "phi": 0.15, "L": 10.0, "collisions_per_particle": 10.0}
    c = predicted_cost(base)
    assert 0 < c < float("inf")
    assert predicted_cost(dict(base, L=12.0)) > 1.5 * c  # N ~ phi L^3
    # few collisions: the ~20 tau_p a diffusive MSD needs sets the length; many: the collisions do
    assert predicted_cost(dict(base, collisions_per_particle=100.0)) == pytest.approx(c)
    assert predicted_cost(dict(base, collisions_per_particle=6000.0)) > 9 * predicted_cost(
        dict(base, collisions_per_particle=600.0)) > 9 * c
    assert predicted_cost(dict(base, max_time=1.0)) < c
    # the step count enters through the run's dt: the paper rule's dt_factor 100 halves dt
    paper = predicted_cost(dict(base, dt_rule="paper"))
    assert predicted_cost(dict(base, dt_rule="paper", dt_factor=100.0)) > 1.5 * paper > 1.5 * c


def test_order_by_cost_is_decreasing_and_stable_for_ties():
    pts = grid_points([1.0, 10.0], [0.05, 0.30], **TINY) + grid_points([3.5], [0.15], seeds=2, **TINY)
    todo = [(f"k{i}", p) for i, p in enumerate(pts)]
    ordered = order_by_cost(todo)
    costs = [predicted_cost(p) for _, p in ordered]
    assert costs == sorted(costs, reverse=True)
    assert [k for k, _ in ordered] != [k for k, _ in todo]
    seeds = [k for k, p in ordered if p["St"] == 3.5]
    assert seeds == ["k4", "k5"]  # equal cost: given order kept


class _RecordingClient:
    """A Dask client that records what is submitted, in order, then submits it."""

    def __init__(self, client):
        self._client = client
        self.calls = []

    def submit(self, fn, inputs, *args, **kwargs):
        self.calls.append((dict(inputs), kwargs.get("priority")))
        return self._client.submit(fn, inputs, *args, **kwargs)


def test_sweep_submits_the_longest_predicted_runs_first(tmp_path):
    from distributed import Client

    # given in increasing cost: small boxes and few collisions first
    pts = [dict(St=St, phi=phi, L=L, collisions_per_particle=cpp) for L, cpp in ((8.0, 5.0), (10.0, 10.0), (12.0, 20.0))
           for St, phi in ((1.0, 0.05), (10.0, 0.3))]
    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None) as client:
        rec = _RecordingClient(client)
        rep = run_sweep(pts, tmp_path, client=rec, run_fn=synth.synthetic_run, progress=False)
    assert rep.n_complete == 6
    costs = [predicted_cost(inputs) for inputs, _ in rec.calls]
    assert costs == sorted(costs, reverse=True) and costs[0] > costs[-1]
    priorities = [p for _, p in rec.calls]
    assert priorities == sorted(priorities, reverse=True)  # Dask runs higher priority first
    todo, _, _ = plan(pts, tmp_path / "fresh")
    assert rep.submitted == [k for k, _ in order_by_cost(todo)]


# --------------------------------------------------------------------------- clean errors
def _cli(*args, timeout=60):
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    t0 = time.monotonic()
    res = subprocess.run([sys.executable, "-m", "sheardiff.cli", *args], capture_output=True, text=True,
                         timeout=timeout, env=env)
    return res, time.monotonic() - t0


def test_unreachable_scheduler_is_one_line_and_exit_2_within_seconds(tmp_path):
    res, elapsed = _cli("sweep", "--St", "1", "--phi", "0.1", "--L", "10", "--collisions-per-particle", "10",
                        "--store", str(tmp_path / "s"), "--scheduler", "tcp://127.0.0.1:1", "--no-progress")
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    assert "tcp://127.0.0.1:1" in lines[0] and "scheduler" in lines[0]
    assert elapsed < 15.0  # the default connect timeout is 5 s (distributed's own is 30 s)


def test_connect_raises_scheduler_error_naming_the_address():
    with pytest.raises(SchedulerError, match=r"127\.0\.0\.1:1.*within 1 s"):
        with connect("tcp://127.0.0.1:1", timeout_s=1.0):
            pass


def test_a_file_in_place_of_the_store_is_one_line_and_exit_2(tmp_path):
    blocker = tmp_path / "results"
    blocker.write_text("not a directory")
    for store in (blocker, blocker / "sub"):
        res = CliRunner().invoke(main, ["sweep", "--St", "1", "--phi", "0.1", "--L", "10", "--store", str(store),
                                        "--no-progress"])
        assert res.exit_code == 2, res.output
        assert len(res.stderr.strip().splitlines()) == 1 and str(blocker) in res.stderr
        assert res.exception is None or isinstance(res.exception, SystemExit)
    with pytest.raises(StoreError, match="is a file, not a directory"):
        store_mod.Store(blocker).ensure_writable()


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes into read-only directories")
def test_a_read_only_store_is_one_line_and_exit_2(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o555)
    try:
        for store in (ro / "results", ro):
            res = CliRunner().invoke(main, ["sweep", "--St", "1", "--phi", "0.1", "--L", "10", "--store", str(store),
                                            "--no-progress"])
            assert res.exit_code == 2, res.output
            assert len(res.stderr.strip().splitlines()) == 1 and str(ro) in res.stderr
    finally:
        os.chmod(ro, 0o755)


def test_a_store_whose_run_directory_refuses_writes_is_a_store_error(tmp_path, monkeypatch):
    """What a read-only mount does (root included): the probe write fails, naming the directory."""
    st = store_mod.Store(tmp_path / "s").create()
    real = store_mod._temp_path

    def refuse_in_runs(final):
        if Path(final).parent == st.runs_dir:
            raise PermissionError(13, "Read-only file system")
        return real(final)

    monkeypatch.setattr(store_mod, "_temp_path", refuse_in_runs)
    with pytest.raises(StoreError, match=r"runs is not writable: Read-only file system"):
        st.ensure_writable()
    res = CliRunner().invoke(main, ["sweep", "--St", "1", "--phi", "0.1", "--L", "10", "--store", str(st.path),
                                    "--no-progress"])
    assert res.exit_code == 2 and len(res.stderr.strip().splitlines()) == 1 and "runs" in res.stderr
