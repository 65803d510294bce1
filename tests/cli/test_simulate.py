"""`sheardiff simulate`: a tiny run end to end, and every error path (exit 2, one line, no files)."""
import math

import pytest
import xarray as xr
from click.testing import CliRunner

from sheardiff.cli import main
from sheardiff.result import SUMMARY_KEYS, Result, from_json

pytestmark = pytest.mark.filterwarnings("ignore:nopython is set for njit:RuntimeWarning")

TINY = ["simulate", "--St", "5", "--phi", "0.15", "--L", "12", "--collisions-per-particle", "20", "--seed", "1"]


def test_tiny_run_writes_netcdf_and_json_and_prints_the_table(tmp_path):
    out, js = tmp_path / "run.nc", tmp_path / "summary.json"
    res = CliRunner().invoke(main, TINY + ["--out", str(out), "--json", str(js)])
    assert res.exit_code == 0, res.output
    for word in ("kinetic stress", "tau_c", "tau_p/tau_c", "Green-Kubo", "energy balance residual",
                 "pressure", "wall time"):
        assert word in res.stdout
    summary = from_json(js.read_text())
    assert list(summary)[: len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)
    assert summary["inputs"]["St"] == 5.0 and summary["N"] == 62
    with xr.open_dataset(out) as ds:
        assert Result.from_xarray(ds.load()).summary() == summary
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc", "summary.json"]  # no temp files left


def test_one_thread_and_two_give_the_same_summary(tmp_path, monkeypatch):
    """``--threads`` reaches the run as ``analysis_thread`` (unset: the run's own default), and the
    summary does not depend on it."""
    from sheardiff import api

    asked, simulate = [], api.simulate

    def recording(**kw):
        asked.append(kw.get("analysis_thread", "missing"))
        return simulate(**kw)

    monkeypatch.setattr(api, "simulate", recording)
    got = {}
    for threads in ("1", "2", None):
        js = tmp_path / f"{threads}.json"
        extra = [] if threads is None else ["--threads", threads]
        res = CliRunner().invoke(main, TINY + extra + ["--quiet", "--json", str(js)])
        assert res.exit_code == 0, res.output
        got[threads] = from_json(js.read_text())
        got[threads].pop("wall_time_s")
    assert asked == [False, True, None]
    assert got["1"] == got["2"] == got[None]


def test_tau_p_inf_replaces_St_and_quiet_prints_nothing(tmp_path):
    js = tmp_path / "s.json"
    res = CliRunner().invoke(main, ["simulate", "--tau-p", "inf", "--shear-rate", "0", "--T0", "1", "--phi", "0.2",
                                    "--L", "10", "--collisions-per-particle", "10", "--quiet", "--json", str(js)])
    assert res.exit_code == 0, res.output
    assert res.stdout == ""
    summary = from_json(js.read_text())
    assert summary["inputs"]["tau_p"] == math.inf and summary["inputs"]["St"] == math.inf


@pytest.mark.parametrize("args, word", [
    (["--St", "5", "--phi", "0.5"], "phi"),
    (["--St", "5", "--phi", "0"], "phi"),
    (["--St", "0", "--phi", "0.1"], "St"),
    (["--St", "-2", "--phi", "0.1"], "St"),
    (["--St", "abc", "--phi", "0.1"], "St"),
    (["--St", "5", "--phi", "0.1", "--e", "1.2"], "e"),
    (["--St", "5", "--phi", "0.1", "--e", "0"], "e"),
    (["--St", "5", "--phi", "0.1", "--L", "3"], "L"),
    (["--St", "5", "--phi", "0.1", "--bogus", "1"], "bogus"),
    (["--St", "5", "--phi", "0.1", "--seed", "x"], "seed"),
    (["--phi", "0.1"], "St"),
    (["--St", "5"], "phi"),
    (["--St", "5", "--tau-p", "2", "--phi", "0.1"], "tau_p"),
    (["--St", "5", "--phi", "0.1", "--threads", "3"], "threads"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, args, word):
    out, js = tmp_path / "run.nc", tmp_path / "s.json"
    res = CliRunner().invoke(main, ["simulate"] + args + ["--out", str(out), "--json", str(js)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, res.stderr
    assert word in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_missing_output_directory_fails_before_running(tmp_path):
    res = CliRunner().invoke(main, TINY + ["--out", str(tmp_path / "nope" / "run.nc")])
    assert res.exit_code == 2
    assert "--out" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
