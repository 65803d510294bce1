"""The homogeneity figure and the report's homogeneity section: a run whose profiles left the
homogeneous state is drawn in red and named in report.md; homogeneous runs are counted."""
from __future__ import annotations

import json

import matplotlib.image as mpimg
import numpy as np
import pytest

from sheardiff.figures import make_all
from sheardiff.figures.data import load_study
from sheardiff.figures.homogeneity import profiles
from sheardiff.result import from_json, to_json
from sheardiff.store import Store, run_key
from sheardiff.sweep import simulate_point

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """Two real tiny runs; the second one's profiles replaced by a density layer and flagged, the
    first one's flag set to 1 (the figure and report react to the flags; the sampler's test of
    the flag is tests/test_profiles.py)."""
    path = tmp_path_factory.mktemp("hstore")
    st = Store(path)
    for seed, layered in ((0, False), (1, True)):
        p = {"St": 3.5, "phi": 0.2, "L": 10.0, "collisions_per_particle": 20.0, "dt_rule": "paper", "seed": seed}
        ds = simulate_point(**p).to_xarray()
        summary = from_json(ds.attrs["summary_json"])
        summary["homogeneous"], summary["homogeneity_z"] = 1.0, 2.0
        if layered:
            n = ds["density_profile"].values
            ds["density_profile"].values[:] = n.mean() * np.where(np.arange(n.size) < n.size // 2, 1.4, 0.6)
            summary["homogeneous"], summary["homogeneity_z"] = 0.0, 9.5
        ds.attrs["summary_json"] = to_json(summary)
        st.write_result(run_key(p), p, ds)
    return path


def test_the_flagged_run_is_red_and_named_in_the_report(store, tmp_path):
    out = make_all(store, tmp_path)
    png = tmp_path / "homogeneity.png"
    assert png in out["figures"] and (tmp_path / "homogeneity.pdf").exists()
    img = mpimg.imread(png)[..., :3]
    red = (img[..., 0] > 0.75) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)
    assert red.sum() > 50  # the flagged run's curve
    report = (tmp_path / "report.md").read_text()
    assert "## Homogeneity of the runs" in report
    assert "1 of 2 runs homogeneous" in report
    section = report.split("## Homogeneity of the runs")[1]
    assert "INHOMOGENEOUS" in section and "seed 1" in section and "seed 0" not in section


def test_profiles_for_the_figure_are_normalised(store):
    prep = profiles(load_study(store))
    assert prep["skipped"] == 0 and len(prep["runs"]) == 2
    good = next(r for r in prep["runs"] if r["homogeneous"] == 1.0)
    assert np.mean(good["n"]) == pytest.approx(1.0, rel=1e-9)
    assert np.all((good["x"] > 0) & (good["x"] < 1))
    assert json.dumps([r["key"] for r in prep["runs"]])


def test_snapshot_of_a_gsd_frame_is_a_non_trivial_picture(tmp_path):
    gsd_hoomd = pytest.importorskip("gsd.hoomd", reason="gsd is not importable (pip install gsd)")
    import sheardiff
    from sheardiff.figures.snapshot import draw_snapshot, frame_arrays

    traj = tmp_path / "s.gsd"
    sheardiff.simulate(St=3.5, phi=0.2, L=12, collisions_per_particle=10, dt_rule="paper", trajectory=traj,
                       trajectory_every=1.0)
    with gsd_hoomd.open(traj, "r") as f:
        snap = frame_arrays(f[len(f) - 1])
    assert np.all((snap["x"] >= 0) & (snap["x"] < snap["L"] + 1e-5))
    assert 0 <= snap["delta"] < snap["L"]
    fig = draw_snapshot(snap["x"], snap["C"], snap["L"], snap["delta"], time=snap["time"])
    fig.savefig(tmp_path / "snap.png", dpi=60)
    img = mpimg.imread(tmp_path / "snap.png")[..., :3]
    assert img.std() > 0.05 and len({tuple(c) for c in np.round(img.reshape(-1, 3)[::50], 1)}) > 10


def test_the_report_rendered_beside_the_figures_is_the_one_rendered_after_them(store, tmp_path):
    """make_all(parallel=True) renders the report's text in a second process while this one draws
    the figures: the same figures in the same order, the same report (but for its time stamp) and
    the same homogeneity image as one process doing everything in turn."""
    serial = make_all(store, tmp_path / "serial", parallel=False)
    beside = make_all(store, tmp_path / "beside", parallel=True)
    assert [p.name for p in beside["figures"]] == [p.name for p in serial["figures"]]
    assert "homogeneity.png" in [p.name for p in beside["figures"]]

    def text(out):
        return [line for line in out["report"].read_text().splitlines() if not line.startswith("Generated ")]

    assert text(beside) == text(serial) and len(text(serial)) > 20
    a, b = (mpimg.imread(out["report"].parent / "homogeneity.png") for out in (serial, beside))
    np.testing.assert_array_equal(a, b)
