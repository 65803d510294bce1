"""Sweeps on Dask: range syntax, resume does no work, failure isolation, real LocalCluster."""
from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import textwrap
import json
import time
from pathlib import Path

import cloudpickle
import pytest
from click.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parent))
import sheardiff_synthetic_runs as synth  # noqa: E402

import sheardiff.store as store_mod  # noqa: E402
from sheardiff.cli import main  # noqa: E402
from sheardiff.params import ParameterError  # noqa: E402
from sheardiff.sweep import grid_points, parse_values, plan, run_sweep  # noqa: E402

# process workers must receive the synthetic run functions by value (tests/ is not importable there)
cloudpickle.register_pickle_by_value(synth)

TINY = {"L": 12.0, "collisions_per_particle": 10.0}


def test_phi_range_is_inclusive_and_exact():
    assert parse_values("0.05:0.30:0.05", "--phi") == [0.05, 0.1, 0.15, 0.2, 0.25, 0.3]
    assert parse_values("1,3.5,5,10") == [1.0, 3.5, 5.0, 10.0]
    assert parse_values("0.1:0.1:0.05") == [0.1]
    assert parse_values("1, 2:4:1, 2") == [1.0, 2.0, 3.0, 4.0]


@pytest.mark.parametrize("text", ["", "a,b", "0.1:0.2", "0.1:0.3:0", "0.3:0.1:0.1"])
def test_malformed_value_lists_raise_parameter_error(text):
    with pytest.raises(ParameterError, match="--phi"):
        parse_values(text, "--phi")


def test_grid_has_every_st_phi_seed_point():
    pts = grid_points([1.0, 10.0], [0.05, 0.1, 0.15], seeds=2, e=1.0, L=12.0)
    assert len(pts) == 12
    assert {(p["St"], p["phi"], p["seed"]) for p in pts} == {
        (s, f, k) for s in (1.0, 10.0) for f in (0.05, 0.1, 0.15) for k in (0, 1)}
    assert all(p["L"] == 12.0 and p["e"] == 1.0 for p in pts)


def test_grid_axes_e_and_L_form_the_full_product():
    pts = grid_points([5.0], [0.1, 0.2], axes={"e": [1.0, 0.9, 0.8], "L": [32.0, 48.0]})
    assert len(pts) == 2 * 3 * 2
    assert {(p["phi"], p["e"], p["L"]) for p in pts} == {
        (f, e, L) for f in (0.1, 0.2) for e in (1.0, 0.9, 0.8) for L in (32.0, 48.0)}
    with pytest.raises(ParameterError, match="e given both"):
        grid_points([5.0], [0.1], axes={"e": [1.0]}, e=0.9)
    with pytest.raises(ParameterError, match="empty"):
        grid_points([5.0], [0.1], axes={"L": []})


def test_sweep_cli_takes_lists_of_e_and_L(tmp_path):
    from click.testing import CliRunner

    from sheardiff.cli import main

    args = ["sweep", "--St", "3.5", "--phi", "0.1", "--e", "1,0.9", "--L", "10,12", "--collisions-per-particle", "5",
            "--store", str(tmp_path / "s"), "--workers", "1", "--no-progress"]
    out = CliRunner().invoke(main, args)
    assert out.exit_code == 0, out.output
    report = json.loads(out.output.strip().splitlines()[-1])
    assert report["points"] == 4 and report["complete"] == 4


@pytest.fixture(scope="module")
def thread_client():
    from distributed import Client

    client = Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None)
    yield client
    client.close()


def _calls(directory: Path) -> int:
    return len(list(directory.glob("call-*")))


def test_second_sweep_over_the_same_store_does_no_work(tmp_path, thread_client, monkeypatch):
    monkeypatch.setenv("SHEARDIFF_TEST_CALLS", str(tmp_path / "calls"))
    (tmp_path / "calls").mkdir()
    pts = grid_points([1.0, 10.0], [0.05, 0.15], **TINY)
    first = run_sweep(pts, tmp_path / "s", client=thread_client, run_fn=synth.counting_run, progress=False)
    assert (first.n_submitted, first.n_complete, first.n_failed) == (4, 4, 0)
    assert _calls(tmp_path / "calls") == 4
    mtimes = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "s" / "runs").glob("*.nc")}
    second = run_sweep(pts, tmp_path / "s", client=thread_client, run_fn=synth.counting_run, progress=False)
    assert (second.n_skipped, second.n_submitted) == (4, 0)
    assert _calls(tmp_path / "calls") == 4
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "s" / "runs").glob("*.nc")} == mtimes
    # a new point in the same store runs alone
    third = run_sweep(pts + grid_points([1.0], [0.25], **TINY), tmp_path / "s", client=thread_client,
                      run_fn=synth.counting_run, progress=False)
    assert (third.n_skipped, third.n_submitted) == (4, 1)


def test_one_failing_run_is_recorded_and_rerun_on_resume(tmp_path, thread_client):
    pts = grid_points([3.5], [0.05, 0.10, 0.15], **TINY)
    rep = run_sweep(pts, tmp_path, client=thread_client, run_fn=synth.fail_at_phi_010, progress=False)
    assert (rep.n_complete, rep.n_failed) == (2, 1)
    df = store_mod.open(tmp_path)
    assert sorted(df["status"]) == ["complete", "complete", "failed"]
    bad = df[df.status == "failed"].iloc[0]
    assert bad["phi"] == pytest.approx(0.10)
    assert "synthetic failure at phi = 0.10" in bad["error"] and "Traceback" in bad["error"]
    todo, done, _ = plan(pts, tmp_path)
    assert len(todo) == 1 and len(done) == 2
    rep2 = run_sweep(pts, tmp_path, client=thread_client, run_fn=synth.synthetic_run, progress=False)
    assert (rep2.n_skipped, rep2.n_submitted, rep2.n_complete) == (2, 1, 1)
    assert list(store_mod.open(tmp_path)["status"]) == ["complete"] * 3
    assert list((tmp_path / "failed").glob("*.json")) == []


def test_sweep_cli_runs_records_failure_and_resumes(tmp_path):
    runner = CliRunner()
    args = ["sweep", "--St", "3.5", "--phi", "0.05:0.15:0.05", "--L", "12", "--collisions-per-particle", "10",
            "--store", str(tmp_path), "--workers", "1", "--no-progress",
            "--run-fn", "sheardiff_synthetic_runs:fail_at_phi_010"]
    res = runner.invoke(main, args)
    assert res.exit_code == 1, res.output
    assert '"complete": 2' in res.output and '"failed": 1' in res.output
    res = runner.invoke(main, args[:-1] + ["sheardiff_synthetic_runs:synthetic_run"])
    assert res.exit_code == 0, res.output
    assert '"skipped": 2' in res.output and '"submitted": 1' in res.output
    bad = runner.invoke(main, ["sweep", "--phi", "0.05:0.9:0.1", "--store", str(tmp_path)])
    assert bad.exit_code == 2 and "phi" in bad.output


def test_sweep_on_a_real_local_cluster_with_two_process_workers(tmp_path):
    from sheardiff.sweep import connect

    pts = grid_points([1.0, 10.0], [0.05, 0.10, 0.20], **TINY)
    with connect(workers=2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        assert all(w["nthreads"] == 1 for w in client.scheduler_info()["workers"].values())
        rep = run_sweep(pts, tmp_path, client=client, run_fn=synth.worker_pid_run, progress=False)
    assert (rep.n_complete, rep.n_failed) == (6, 0)
    df = store_mod.open(tmp_path)
    assert len(df) == 6 and set(df["status"]) == {"complete"}
    pids = {int(store_mod.Store(tmp_path).load(k).attrs["worker_pid"]) for k in df["key"]}
    assert os.getpid() not in pids  # ran in worker processes, not here


HAVE_ENGINE = importlib.util.find_spec("sheardiff.api") is not None


@pytest.mark.skipif(not HAVE_ENGINE, reason="engine (sheardiff.api) not available")
def test_real_tiny_runs_on_two_process_workers_are_bit_identical_to_a_local_run(tmp_path):
    """The distributed sweep runs the real ``sheardiff.simulate``; same seed, same result."""
    from sheardiff.sweep import connect, simulate_point

    pts = grid_points([10.0, 1.0], [0.10, 0.20], L=10.0, collisions_per_particle=10.0)
    with connect(workers=2) as client:
        rep = run_sweep(pts, tmp_path, progress=False, client=client)
    assert (rep.n_complete, rep.n_failed) == (4, 0), rep.failures
    df = store_mod.open(tmp_path)
    assert set(df["status"]) == {"complete"} and len(df) == 4
    row = df[(df.St == 1.0) & (df.phi == 0.20)].iloc[0]
    local = simulate_point(**pts[3]).summary()
    assert row["T"] == local["T"] and row["n_collisions"] == local["n_collisions"]
    assert row["D_22"] == local["D"][1][1]
    ds = store_mod.Store(tmp_path).load(row["key"])
    assert ds["msd"].sizes["lag"] > 3  # the MSD curve travels with the run


_SWEEP_TO_KILL = textwrap.dedent("""
    import sys
    sys.path.insert(0, {here!r})
    from distributed import Client
    import sheardiff_synthetic_runs as synth
    from sheardiff.sweep import grid_points, run_sweep
    client = Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None)
    pts = grid_points([1.0], [0.05, 0.10, 0.15, 0.20, 0.25, 0.30], L=12.0, collisions_per_particle=10.0)
    run_sweep(pts, {store!r}, client=client, run_fn=synth.slow_synthetic_run, progress=False)
""")


def test_kill_9_mid_sweep_keeps_completed_runs_and_resume_finishes(tmp_path, thread_client):
    store_dir = tmp_path / "s"
    env = dict(os.environ, SHEARDIFF_TEST_SLEEP="0.4")
    proc = subprocess.Popen([sys.executable, "-c", _SWEEP_TO_KILL.format(here=str(Path(__file__).parent),
                                                                          store=str(store_dir))], env=env)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and len(list((store_dir / "runs").glob("*.nc"))) < 2:
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    df = store_mod.open(store_dir, use_cache=False)
    n_done = len(df)
    assert 2 <= n_done < 6 and set(df["status"]) == {"complete"}
    for key in df["key"]:
        store_mod.Store(store_dir).load(key)  # every entry opens
    pts = grid_points([1.0], [0.05, 0.10, 0.15, 0.20, 0.25, 0.30], L=12.0, collisions_per_particle=10.0)
    rep = run_sweep(pts, store_dir, client=thread_client, run_fn=synth.synthetic_run, progress=False)
    assert rep.n_skipped == n_done and rep.n_submitted == 6 - n_done
    assert len(store_mod.open(store_dir)) == 6


def test_default_sweep_runs_checkpoint_inside_the_store_and_clean_up(tmp_path):
    """The default task body checkpoints into <store>/checkpoints/ and removes the file when done."""
    from distributed import Client, LocalCluster

    from sheardiff.sweep import run_sweep

    point = {"St": 5.0, "phi": 0.15, "L": 8.0, "collisions_per_particle": 5.0, "dt_rule": "paper"}
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False) as cluster, Client(cluster) as client:
        report = run_sweep([point], tmp_path / "store", client=client, progress=False)
    assert report.n_complete == 1 and report.n_failed == 0
    ckpt_dir = tmp_path / "store" / "checkpoints"
    assert ckpt_dir.is_dir() and list(ckpt_dir.iterdir()) == []


def test_only_a_sweep_on_its_own_cluster_with_the_default_task_body_is_warmed(tmp_path, thread_client, monkeypatch):
    """The kernels' warm-up (runner.compile_kernels_once) is for the sweep's own LocalCluster and
    the default task body only; it is reported as ``compile_s``. Each condition apart: a given
    client, a task body of the caller's, and neither (``connect`` stands in for the LocalCluster)."""
    import contextlib

    from sheardiff.sweep import runner

    seen = []
    monkeypatch.setattr(runner, "compile_kernels_once", lambda inputs, progress=True: seen.append(inputs) or 1.0)
    pts = grid_points([5.0], [0.15], **TINY)
    rep = run_sweep(pts, tmp_path / "client", client=thread_client, progress=False)  # the default task body
    assert rep.n_complete == 1 and seen == [] and rep.summary()["compile_s"] == 0.0
    monkeypatch.setattr(runner, "connect", lambda *a, **k: contextlib.nullcontext(thread_client))
    rep = run_sweep(pts, tmp_path / "own_body", run_fn=synth.synthetic_run, progress=False)
    assert rep.n_complete == 1 and seen == [] and rep.compile_s == 0.0
    rep = run_sweep(pts, tmp_path / "own_cluster", progress=False)
    assert rep.n_complete == 1 and rep.compile_s == 1.0 and rep.summary()["compile_s"] == 1.0
    assert len(seen) == 1 and seen[0]["St"] == 5.0 and seen[0]["phi"] == 0.15  # the first point's inputs
