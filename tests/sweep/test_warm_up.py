"""The kernels' warm-up before a LocalCluster starts (``sweep.runner.compile_kernels_once``): one
small run in the sweep's own process when numba's cache is cold, so that the workers load the
kernels instead of each compiling them inside its first run."""
import warnings

import pytest

import sheardiff.api
from sheardiff.sim import engine
from sheardiff.sweep import runner


def test_warm_caches_cost_no_run(monkeypatch):
    monkeypatch.setattr(engine, "kernels_compiled", lambda: True)

    def must_not_run(**kw):
        raise AssertionError("a warm cache needs no warm-up run")

    monkeypatch.setattr(sheardiff.api, "simulate", must_not_run)
    assert runner.compile_kernels_once({"St": 1.0, "phi": 0.3}, progress=False) == 0.0


def test_a_cold_cache_is_warmed_by_one_small_run_on_the_first_points_code_paths(monkeypatch, capsys):
    monkeypatch.setattr(engine, "kernels_compiled", lambda: False)
    calls = []
    monkeypatch.setattr(sheardiff.api, "simulate", lambda **kw: calls.append(kw))
    point = {"St": 1.0, "phi": 0.30, "L": 48.0, "seed": 3, "integrator": "exact", "dt_rule": "paper",
             "start": "cold", "e": 0.9, "collisions_per_particle": 600.0}
    seconds = runner.compile_kernels_once(point, progress=True)
    assert seconds >= 0.0 and len(calls) == 1
    kw = calls[0]
    # the first point's code paths, the warm-up's small box and short window
    assert {k: kw[k] for k in runner.WARM_UP_KEEPS} == {k: point[k] for k in runner.WARM_UP_KEEPS}
    assert kw["L"] == runner.WARM_UP_INPUTS["L"] < point["L"]
    assert kw["collisions_per_particle"] < point["collisions_per_particle"] and kw["max_time"] > 0
    assert "compiling the kernels once" in capsys.readouterr().err


def test_a_failing_warm_up_only_warns(monkeypatch):
    monkeypatch.setattr(engine, "kernels_compiled", lambda: False)

    def broken(**kw):
        raise RuntimeError("no compiler today")

    monkeypatch.setattr(sheardiff.api, "simulate", broken)
    with pytest.warns(RuntimeWarning, match="no compiler today"):
        runner.compile_kernels_once({"St": 5.0, "phi": 0.15}, progress=False)


def test_the_warm_up_runs_for_real_on_a_cached_engine(monkeypatch):
    """Told the cache is cold (this process has the kernels), the warm-up's small run completes
    (the run it chose is valid for every study point's integrator)."""
    monkeypatch.setattr(engine, "kernels_compiled", lambda: False)
    for integrator in ("split", "exact"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # a failed warm-up would only warn
            assert runner.compile_kernels_once({"St": 10.0, "phi": 0.3, "integrator": integrator},
                                               progress=False) > 0.0
