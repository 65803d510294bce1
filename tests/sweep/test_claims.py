"""Concurrent sweeps on one store: claims, heartbeats, expiry, each point computed once."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import cloudpickle
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import sheardiff_synthetic_runs as synth  # noqa: E402

import sheardiff.store as store_mod  # noqa: E402
from sheardiff.store import Store  # noqa: E402
from sheardiff.sweep import Claims, grid_points, plan, run_sweep  # noqa: E402

cloudpickle.register_pickle_by_value(synth)

TINY = {"L": 10.0, "collisions_per_particle": 10.0}
KEY = "St1_phi0.1_e1_L10_s0_0123456789abcdef"


@pytest.fixture(scope="module")
def thread_client():
    from distributed import Client

    client = Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None)
    yield client
    client.close()


def _calls(directory: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in directory.glob("call-*")]


def test_a_live_claim_is_refused_to_a_second_sweep_and_released_by_its_owner(tmp_path):
    st = Store(tmp_path).create()
    a, b = Claims(st, sweep_id="a"), Claims(st, sweep_id="b")
    assert a.try_claim(KEY)
    owner = json.loads(st.claim_path(KEY).read_text())
    assert owner["sweep_id"] == "a" and owner["pid"] == os.getpid() and owner["key"] == KEY and owner["host"]
    assert not b.try_claim(KEY)
    assert b.inspect(KEY)[0] == "live"
    b.release(KEY)  # not b's claim: kept
    assert st.claim_path(KEY).exists()
    a.release(KEY)
    assert not st.claim_path(KEY).exists()
    assert b.try_claim(KEY)


def test_a_claim_whose_heartbeat_is_older_than_the_timeout_is_taken_over(tmp_path):
    st = Store(tmp_path).create()
    a, b = Claims(st, sweep_id="a", timeout_s=60.0), Claims(st, sweep_id="b", timeout_s=60.0)
    assert a.try_claim(KEY)
    old = time.time() - 61.0
    os.utime(st.claim_path(KEY), (old, old))
    state, _, why = b.inspect(KEY)
    assert state == "expired" and "heartbeat" in why
    assert b.try_claim(KEY)
    assert json.loads(st.claim_path(KEY).read_text())["sweep_id"] == "b"
    a.heartbeat()  # the old owner notices it lost the claim and does not renew b's
    assert KEY not in a.held
    a.release(KEY)
    assert st.claim_path(KEY).exists()
    assert [p.name for p in st.claims_dir.iterdir()] == [f"{KEY}.json"]  # no leftovers of the takeover


def test_a_claim_of_a_dead_process_on_this_host_is_taken_over_at_once(tmp_path):
    st = Store(tmp_path).create()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    a = Claims(st, sweep_id="a")
    a.pid = dead.pid  # as if that process had claimed the point and then been killed
    assert a.try_claim(KEY)
    b = Claims(st, sweep_id="b", timeout_s=3600.0)
    state, _, why = b.inspect(KEY)
    assert state == "expired" and str(dead.pid) in why
    assert b.try_claim(KEY)


def test_the_heartbeat_thread_keeps_a_claim_alive_past_the_timeout(tmp_path):
    st = Store(tmp_path).create()
    other = Claims(st, sweep_id="other", timeout_s=1.5)
    with Claims(st, sweep_id="a", timeout_s=1.5, heartbeat_s=0.1) as a:
        assert a.try_claim(KEY)
        time.sleep(2.5)
        assert other.inspect(KEY)[0] == "live" and not other.try_claim(KEY)
    assert not st.claim_path(KEY).exists()  # leaving the context releases every claim
    with Claims(st, sweep_id="c", timeout_s=1.5, heartbeat_s=100.0) as c:  # no heartbeat in time
        assert c.try_claim(KEY)
        time.sleep(2.0)
        assert other.inspect(KEY)[0] == "expired" and other.try_claim(KEY)


def test_two_simultaneous_sweeps_over_the_same_points_compute_each_point_once(tmp_path, thread_client,
                                                                              monkeypatch):
    calls = tmp_path / "calls"
    calls.mkdir()
    monkeypatch.setenv("SHEARDIFF_TEST_CALLS", str(calls))
    pts = grid_points([1.0, 3.5], [0.05, 0.10, 0.15], **TINY)
    reports, errors = {}, []
    start = threading.Barrier(2)

    def sweep(name):
        try:
            start.wait()
            reports[name] = run_sweep(pts, tmp_path / "s", client=thread_client, run_fn=synth.counting_sleepy_run,
                                      progress=False, poll_s=0.05)
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=sweep, args=(n,)) for n in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not errors, errors
    a, b = reports["a"], reports["b"]
    assert len(_calls(calls)) == 6  # every point once
    assert a.n_submitted + b.n_submitted == 6 and a.n_complete + b.n_complete == 6
    assert a.n_submitted + a.n_elsewhere == 6 and b.n_submitted + b.n_elsewhere == 6  # each waited for the rest
    assert a.n_failed == b.n_failed == 0
    df = store_mod.open(tmp_path / "s")
    assert len(df) == 6 and set(df["status"]) == {"complete"}
    assert list((tmp_path / "s" / "claims").iterdir()) == []


def test_no_wait_sweep_leaves_a_point_claimed_by_a_live_sweep_and_reports_it_in_progress(tmp_path, thread_client,
                                                                                          monkeypatch):
    calls = tmp_path / "calls"
    calls.mkdir()
    monkeypatch.setenv("SHEARDIFF_TEST_CALLS", str(calls))
    pts = grid_points([3.5], [0.05, 0.10, 0.15], **TINY)
    st = Store(tmp_path / "s").create()
    todo, _, _ = plan(pts, st)
    busy_key = todo[1][0]
    other = Claims(st, sweep_id="other-sweep")
    assert other.try_claim(busy_key)
    rep = run_sweep(pts, st, client=thread_client, run_fn=synth.counting_run, progress=False, wait=False)
    assert (rep.n_submitted, rep.n_complete, rep.n_in_progress, rep.n_elsewhere) == (2, 2, 1, 0)
    assert busy_key not in rep.submitted and not st.is_complete(busy_key)
    assert len(_calls(calls)) == 2
    assert st.claim_path(busy_key).exists()  # the other sweep's claim is untouched


def test_waiting_sweep_runs_a_point_whose_owner_let_go_without_a_result(tmp_path, thread_client, monkeypatch):
    calls = tmp_path / "calls"
    calls.mkdir()
    monkeypatch.setenv("SHEARDIFF_TEST_CALLS", str(calls))
    pts = grid_points([3.5], [0.05, 0.10], **TINY)
    st = Store(tmp_path / "s").create()
    busy_key = plan(pts, st)[0][0][0]
    other = Claims(st, sweep_id="other-sweep")
    assert other.try_claim(busy_key)
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("rep", run_sweep(
        pts, st, client=thread_client, run_fn=synth.counting_run, progress=False, poll_s=0.05)))
    t.start()
    deadline = time.time() + 30
    while time.time() < deadline and len(_calls(calls)) < 1:
        time.sleep(0.02)
    time.sleep(0.3)
    assert t.is_alive() and not st.is_complete(busy_key)  # waiting for the other sweep
    other.release(busy_key)  # it went away without a result (e.g. interrupted)
    t.join(60)
    rep = out["rep"]
    assert (rep.n_submitted, rep.n_complete, rep.n_elsewhere) == (2, 2, 0)
    assert st.is_complete(busy_key) and len(_calls(calls)) == 2


def test_waiting_sweep_counts_a_point_finished_by_its_owner_without_computing_it(tmp_path, thread_client,
                                                                                monkeypatch):
    calls = tmp_path / "calls"
    calls.mkdir()
    monkeypatch.setenv("SHEARDIFF_TEST_CALLS", str(calls))
    pts = grid_points([3.5], [0.05, 0.10], **TINY)
    st = Store(tmp_path / "s").create()
    (busy_key, busy_inputs), = [kv for kv in plan(pts, st)[0][:1]]
    other = Claims(st, sweep_id="other-sweep")
    assert other.try_claim(busy_key)
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("rep", run_sweep(
        pts, st, client=thread_client, run_fn=synth.counting_run, progress=False, poll_s=0.05)))
    t.start()
    time.sleep(1.0)
    st.write_result(busy_key, busy_inputs, synth.synthetic_dataset(**busy_inputs))
    other.release(busy_key)
    t.join(60)
    rep = out["rep"]
    assert (rep.n_submitted, rep.n_complete, rep.n_elsewhere) == (1, 1, 1)
    assert busy_key not in rep.submitted and len(_calls(calls)) == 1


_SWEEP_PROCESS = textwrap.dedent("""
    import sys
    sys.path.insert(0, {here!r})
    from distributed import Client
    import sheardiff_synthetic_runs as synth
    from sheardiff.sweep import grid_points, run_sweep
    client = Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None)
    pts = grid_points([1.0, 3.5], [0.05, 0.10, 0.15], L=10.0, collisions_per_particle=10.0)
    print("READY", flush=True)
    sys.stdin.readline()
    rep = run_sweep(pts, {store!r}, client=client, run_fn=synth.counting_sleepy_run, progress=False, poll_s=0.05)
    print("REPORT", rep.n_submitted, rep.n_complete, rep.n_elsewhere, rep.n_failed, flush=True)
    client.close()
""")


def test_two_sweep_processes_started_together_compute_each_point_once(tmp_path):
    calls = tmp_path / "calls"
    calls.mkdir()
    env = dict(os.environ, SHEARDIFF_TEST_CALLS=str(calls), SHEARDIFF_TEST_SLEEP="0.2")
    code = _SWEEP_PROCESS.format(here=str(Path(__file__).parent), store=str(tmp_path / "s"))
    procs = [subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              text=True, env=env) for _ in range(2)]
    try:
        for p in procs:
            assert p.stdout.readline().strip() == "READY"
        for p in procs:  # both start their sweep now
            p.stdin.write("go\n")
            p.stdin.flush()
        outs = [p.communicate(timeout=120)[0] for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    reports = [[int(x) for x in next(ln for ln in o.splitlines() if ln.startswith("REPORT")).split()[1:]]
               for o in outs]
    assert len(_calls(calls)) == 6
    assert sum(r[0] for r in reports) == 6 and sum(r[1] for r in reports) == 6
    assert all(r[0] + r[2] == 6 and r[3] == 0 for r in reports)
    assert len(store_mod.open(tmp_path / "s")) == 6
