"""Verified store: checksums written with every run, corrupt files reported, quarantined and re-run."""
from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parent))
import sheardiff_synthetic_runs as synth  # noqa: E402

import sheardiff.store as store_mod  # noqa: E402
from sheardiff.cli import main  # noqa: E402
from sheardiff.store import CorruptRunError, CorruptRunWarning, Store, run_key  # noqa: E402
from sheardiff.sweep import grid_points, plan, run_sweep  # noqa: E402

TINY = {"L": 10.0, "collisions_per_particle": 10.0}


def _write_runs(store: Store, phis=(0.05, 0.10, 0.15), St=3.5) -> list[str]:
    keys = []
    for phi in phis:
        inputs = store_mod.normalise_inputs(dict(TINY, St=St, phi=phi))
        key = run_key(inputs)
        store.write_result(key, inputs, synth.synthetic_dataset(**inputs))
        keys.append(key)
    return keys


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _no_nan_parameter_rows(df) -> bool:
    return bool(df["phi"].notna().all() and df["St"].notna().all())


@pytest.fixture(scope="module")
def thread_client():
    from distributed import Client

    client = Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None)
    yield client
    client.close()


def test_every_run_file_gets_a_sha256sum_checksum_of_its_bytes(tmp_path):
    st = Store(tmp_path)
    (key,) = _write_runs(st, phis=(0.10,))
    line = st.checksum_path(key).read_text()
    digest, name = line.split()
    assert name == f"{key}.nc"
    assert digest == hashlib.sha256(st.run_path(key).read_bytes()).hexdigest()
    assert st.verify().ok


def test_truncated_and_garbage_runs_are_reported_by_verify_then_rerun_by_the_next_sweep(tmp_path, thread_client,
                                                                                          monkeypatch):
    """The issue's check: `store verify` names both files, the next sweep re-runs both points, and
    the catalog never has rows without parameters."""
    calls = tmp_path / "calls"
    calls.mkdir()
    monkeypatch.setenv("SHEARDIFF_TEST_CALLS", str(calls))
    store_dir = tmp_path / "s"
    pts = grid_points([3.5], [0.05, 0.10, 0.15], **TINY)
    first = run_sweep(pts, store_dir, client=thread_client, run_fn=synth.counting_run, progress=False)
    assert first.n_complete == 3
    st = Store(store_dir)
    keys = sorted(first.keys)
    _truncate(st.run_path(keys[0]))
    st.run_path(keys[1]).write_bytes(b"this is not a netCDF file\n" * 40)

    res = CliRunner().invoke(main, ["store", "verify", str(store_dir)])
    assert res.exit_code == 1, res.output
    lines = res.stdout.strip().splitlines()
    assert len(lines) == 3  # one line per problem and the summary
    assert any(keys[0] in ln and "checksum mismatch" in ln for ln in lines[:2])
    assert any(keys[1] in ln and "checksum mismatch" in ln for ln in lines[:2])
    assert "3 run files" in lines[-1] and "2 problem" in lines[-1]
    assert st.run_path(keys[0]).exists() and st.run_path(keys[1]).exists()  # verify alone changes nothing

    with pytest.warns(CorruptRunWarning) as caught:
        second = run_sweep(pts, store_dir, client=thread_client, run_fn=synth.counting_run, progress=False)
    named = " ".join(str(w.message) for w in caught)
    assert keys[0] in named and keys[1] in named
    assert (second.n_skipped, second.n_submitted, second.n_complete) == (1, 2, 2)
    assert len(list(calls.iterdir())) == 5
    assert sorted(p.suffix for p in st.quarantine_dir.iterdir() if not p.name.endswith(".why.json")) == \
        [".nc", ".nc", ".sha256", ".sha256"]
    notes = [json.loads(p.read_text()) for p in st.quarantine_dir.glob("*.why.json")]
    assert sorted(n["file"] for n in notes) == sorted(f"runs/{k}.nc" for k in keys[:2])
    assert all("checksum mismatch" in n["reason"] for n in notes)

    df = store_mod.open(store_dir)
    assert len(df) == 3 and set(df["status"]) == {"complete"} and _no_nan_parameter_rows(df)
    assert CliRunner().invoke(main, ["store", "verify", str(store_dir)]).exit_code == 0


def test_catalog_quarantines_a_corrupt_run_with_a_warning_and_keeps_no_parameterless_row(tmp_path):
    st = Store(tmp_path)
    keys = _write_runs(st)
    store_mod.open(tmp_path)  # a cached catalog of the good store exists
    _truncate(st.run_path(keys[1]))
    with pytest.warns(CorruptRunWarning, match=keys[1]):
        df = store_mod.open(tmp_path)
    assert sorted(df["key"]) == sorted([keys[0], keys[2]]) and _no_nan_parameter_rows(df)
    assert not st.run_path(keys[1]).exists() and not st.checksum_path(keys[1]).exists()
    todo, done, _ = plan(grid_points([3.5], [0.05, 0.10, 0.15], **TINY), tmp_path)
    assert [k for k, _ in todo] == [keys[1]] and sorted(done) == sorted([keys[0], keys[2]])


def test_unreadable_failure_record_is_quarantined_instead_of_a_nan_row(tmp_path):
    st = Store(tmp_path)
    _write_runs(st, phis=(0.05,))
    st.create()
    (st.failed_dir / "St1_phi0.1_e1_L10_s0_0123456789abcdef.json").write_text("{not json")
    with pytest.warns(CorruptRunWarning, match="St1_phi0.1_e1_L10_s0_0123456789abcdef.json"):
        df = store_mod.open(tmp_path)
    assert len(df) == 1 and _no_nan_parameter_rows(df)
    assert list(st.failed_dir.iterdir()) == []


def test_planning_treats_a_corrupt_run_as_missing(tmp_path):
    st = Store(tmp_path)
    keys = _write_runs(st)
    st.run_path(keys[2]).write_bytes(b"\0" * 100)
    with pytest.warns(CorruptRunWarning, match=keys[2]):
        todo, done, _ = plan(grid_points([3.5], [0.05, 0.10, 0.15], **TINY), tmp_path)
    assert [k for k, _ in todo] == [keys[2]] and len(done) == 2


def test_load_of_a_corrupt_run_raises_naming_the_file_and_quarantines_it(tmp_path):
    st = Store(tmp_path)
    (key,) = _write_runs(st, phis=(0.10,))
    _truncate(st.run_path(key))
    with pytest.warns(CorruptRunWarning), pytest.raises(CorruptRunError, match=key):
        st.load(key)
    assert st.status(key) is None  # the point is missing now: the next sweep runs it


def test_crash_between_run_file_and_checksum_leaves_a_complete_run_that_is_adopted(tmp_path, monkeypatch):
    st = Store(tmp_path)
    inputs = store_mod.normalise_inputs(dict(TINY, St=3.5, phi=0.10))
    key = run_key(inputs)
    real = store_mod.atomic_write_bytes

    def crash_on_checksum(final, data):
        if str(final).endswith(".sha256"):
            raise OSError("simulated crash before the checksum")
        return real(final, data)

    monkeypatch.setattr(store_mod, "atomic_write_bytes", crash_on_checksum)
    with pytest.raises(OSError, match="simulated crash"):
        st.write_result(key, inputs, synth.synthetic_dataset(**inputs))
    monkeypatch.undo()
    assert st.run_path(key).is_file() and not st.checksum_path(key).exists()
    report = st.verify()  # read-only: reports it as complete without checksum, not as a problem
    assert report.ok and report.n_adopted == 1 and not st.checksum_path(key).exists()
    df = store_mod.open(tmp_path)  # reading adopts it: the file reads fully, so it is complete
    assert list(df["key"]) == [key]
    assert st.checksum_path(key).read_text().split()[0] == hashlib.sha256(st.run_path(key).read_bytes()).hexdigest()


def test_run_without_checksum_that_does_not_read_is_quarantined(tmp_path):
    st = Store(tmp_path)
    (key,) = _write_runs(st, phis=(0.10,))
    st.checksum_path(key).unlink()  # e.g. a store from before checksums
    _truncate(st.run_path(key))
    with pytest.warns(CorruptRunWarning, match="cannot be read as a run file"):
        assert not st.is_complete(key)
    assert not st.run_path(key).exists()


def test_store_verify_quarantine_moves_bad_files_and_exit_codes(tmp_path):
    runner = CliRunner()
    st = Store(tmp_path / "s")
    keys = _write_runs(st)
    assert runner.invoke(main, ["store", "verify", str(st.path)]).exit_code == 0
    st.run_path(keys[0]).write_bytes(b"garbage")
    (st.runs_dir / "St9_phi0.2_e1_L10_s0_0000000000000000.sha256").write_text("0" * 64 + "  x.nc\n")
    res = runner.invoke(main, ["store", "verify", "--quarantine", str(st.path)])
    assert res.exit_code == 1
    assert "corrupt run" in res.stdout and "orphan checksum" in res.stdout and "moved to quarantine/" in res.stdout
    assert not st.run_path(keys[0]).exists()
    assert runner.invoke(main, ["store", "verify", str(st.path)]).exit_code == 0
    for bad in (tmp_path / "nowhere", tmp_path / "s" / "STORE.json", tmp_path):
        res = runner.invoke(main, ["store", "verify", str(bad)])
        assert res.exit_code == 2, (bad, res.output)
        assert len(res.stderr.strip().splitlines()) == 1 and "store" in res.stderr


def test_sweep_cli_reports_a_quarantined_run_in_one_warning_line_and_reruns_it(tmp_path):
    import cloudpickle

    cloudpickle.register_pickle_by_value(synth)
    runner = CliRunner()
    args = ["sweep", "--St", "3.5", "--phi", "0.05,0.10", "--L", "10", "--collisions-per-particle", "10",
            "--store", str(tmp_path), "--workers", "1", "--no-progress",
            "--run-fn", "sheardiff_synthetic_runs:synthetic_run"]
    assert runner.invoke(main, args).exit_code == 0
    st = Store(tmp_path)
    key = sorted(st.complete_keys())[0]
    st.run_path(key).write_bytes(b"garbage")
    res = runner.invoke(main, args)
    assert res.exit_code == 0, res.output
    warned = [ln for ln in res.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warned) == 1 and key in warned[0] and "quarantine/" in warned[0]
    assert json.loads(res.stdout)["submitted"] == 1
