"""Figures and report from a tiny store: all nine PNG+PDF, Eq. (9) a priori wiring, regime
rule, variant marking, report rows, CLI."""
from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import cloudpickle
import matplotlib.image as mpimg
import numpy as np
import pytest
from click.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parents[1] / "sweep"))
import sheardiff_synthetic_runs as synth  # noqa: E402

from sheardiff import theory  # noqa: E402
from sheardiff.cli import main  # noqa: E402
from sheardiff.figures import FIGURE_MODULES, draw_all, figure_module  # noqa: E402
from sheardiff.figures.data import load_study, pick_regime, theory_tables  # noqa: E402
from sheardiff.figures.report import render  # noqa: E402
from sheardiff.store import Store, run_key  # noqa: E402

cloudpickle.register_pickle_by_value(synth)

HAVE_ENGINE = importlib.util.find_spec("sheardiff.api") is not None
TINY_ST = (10.0, 3.5, 1.0)
TINY_PHI = (0.05, 0.15, 0.30)


def _tiny_run(**inputs):
    """A real tiny simulation when the engine exists, else the synthetic stand-in."""
    if HAVE_ENGINE:
        from sheardiff.sweep import simulate_point

        return simulate_point(**inputs)
    return synth.synthetic_dataset(**inputs)


@pytest.fixture(scope="module")
def tiny_store(tmp_path_factory):
    path = tmp_path_factory.mktemp("store")
    st = Store(path)
    for St in TINY_ST:
        for phi in TINY_PHI:
            p = {"St": St, "phi": phi, "L": 10.0, "collisions_per_particle": 20.0}
            out = _tiny_run(**p)
            st.write_result(run_key(p), p, out)
    return path


@pytest.fixture(scope="module")
def study(tiny_store):
    return load_study(tiny_store)


def test_all_nine_figures_exist_as_non_trivial_png_and_pdf(study, tmp_path):
    paths = draw_all(study, tmp_path)
    names = {p.name for p in paths}
    for mod in FIGURE_MODULES:
        name = figure_module(mod).SETTINGS["name"]
        assert {f"{name}.png", f"{name}.pdf"} <= names
        png, pdf = tmp_path / f"{name}.png", tmp_path / f"{name}.pdf"
        img = mpimg.imread(png)
        assert img.shape[0] > 300 and img.shape[1] > 300
        rgb = img[..., :3].reshape(-1, 3)
        assert rgb.std() > 0.05, name  # not a blank canvas
        colours = {tuple(c) for c in np.round(rgb[:: max(1, len(rgb) // 20000)], 1)}
        assert len(colours) > 5, name  # lines/symbols of several colours
        head = pdf.read_bytes()[:5]
        assert head == b"%PDF-" and pdf.stat().st_size > 5000


def test_every_figure_of_a_reduced_study_says_it_is_the_quick_variant(study):
    assert study.variant and "quick variant" in study.variant and "L = 10" in study.variant
    for mod in FIGURE_MODULES:
        m = figure_module(mod)
        fig = m.plot(m.run(study), study.variant)
        assert "quick variant" in fig._suptitle.get_text()


def _eq9_d22_d33_by_hand(T_ij, tau_c, tau_p, phi, e, gamma=1.0):
    """Eq. (9) of the paper written out for D22 and D33, with the paper's g0 (ref. [22]):
    independent of sheardiff.theory."""
    g0 = (1.0 - phi / 0.64) ** (-2.5 * 0.64)
    fa = 1.0 / tau_p + (1.0 + e) / 3.0 / tau_c
    fb = -(8.0 / 5.0) * phi * g0 * (1.0 + e) / 2.0 * gamma
    fc = (1.0 - (8.0 / 5.0) * phi * g0 * (1.0 + e) / 2.0) * gamma
    d22 = (-fb * T_ij[0, 1] + fa * T_ij[1, 1]) / (fa * fa - fb * fc)
    return d22, T_ij[2, 2] / fa


def test_a_priori_lines_are_eq9_of_the_simulated_stress_and_collision_time(study):
    runs = study.runs
    for _, r in runs.iterrows():
        T_ij = np.array([[r[f"T_ij_{i}{j}"] for j in (1, 2, 3)] for i in (1, 2, 3)])
        d22, d33 = _eq9_d22_d33_by_hand(T_ij, r["tau_c"], r["St"], r["phi_realised"], r["e"])
        p = study.points[(study.points.St == r["St"]) & (study.points.phi == r["phi"])].iloc[0]
        assert p["apriori_D22"] == pytest.approx(d22, rel=1e-10)
        assert p["apriori_D33"] == pytest.approx(d33, rel=1e-10)
        assert p["D22"] == pytest.approx(r["D_22"]) and p["ratio"] == pytest.approx(r["St"] / r["tau_c"])
    prep = figure_module("fig4_d22_apriori").run(study)
    for s in prep["series"]:
        p = study.points[study.points.St == s["St"]].sort_values("phi")
        np.testing.assert_allclose(s["apriori"], p["apriori_D22"].to_numpy())


def test_corrected_lines_are_eq9_with_the_screened_speedy_factor_on_tau_c(study):
    from sheardiff.theory import correlated_motion_factor

    for _, r in study.runs.iterrows():
        T_ij = np.array([[r[f"T_ij_{i}{j}"] for j in (1, 2, 3)] for i in (1, 2, 3)])
        tau_c, tau_p, phi = r["tau_c"], r["St"], r["phi_realised"]
        c_eff = 1.0 + (float(correlated_motion_factor(phi)) - 1.0) / (1.0 + tau_c / tau_p + tau_c)
        d22, d33 = _eq9_d22_d33_by_hand(T_ij, c_eff * tau_c, tau_p, phi, r["e"])
        p = study.points[(study.points.St == r["St"]) & (study.points.phi == r["phi"])].iloc[0]
        assert p["corrected_D22"] == pytest.approx(d22, rel=1e-10)
        assert p["corrected_D33"] == pytest.approx(d33, rel=1e-10)
    for name, key in (("fig4_d22_apriori", "corrected_D22"), ("fig5_d33_apriori", "corrected_D33")):
        for s in figure_module(name).run(study)["series"]:
            p = study.points[study.points.St == s["St"]].sort_values("phi")
            np.testing.assert_allclose(s["corrected"], p[key].to_numpy())
    prep = figure_module("fig7_d22_theory").run(study)
    assert all(s["corrected"] is not None and np.isfinite(s["corrected"]).any() for s in prep["series"])


def test_regime_rule_matches_theory_a_priori_tau_c():
    St = np.array([1.0, 3.5, 5.0, 10.0])
    phi = np.array([0.02, 0.05, 0.1, 0.15, 0.2, 0.3])
    tab = theory_tables(St, phi, 1.0)
    seen = set()
    for a, s in enumerate(St):
        for b, f in enumerate(phi):
            regime, br = pick_regime(tab["ignited_ratio"][a, b], tab["ignited_T"][a, b])
            seen.add(regime)
            # the collision times of section II written out: Enskog at the branch's T, or shear
            if regime == "ignited":
                g0 = (1.0 - f / 0.64) ** (-2.5 * 0.64)
                expect = np.sqrt(np.pi) / (12.0 * f * g0 * np.sqrt(tab["ignited_T"][a, b, br]))
            else:
                expect = np.pi / (16.0 * f)
            assert theory.a_priori_tau_c(s, f, 1.0) == pytest.approx(float(expect), rel=1e-9), (s, f, regime)
    assert seen == {"ignited", "quenched"}


def test_fig3_draws_the_stored_msd_curves(study):
    prep = figure_module("fig3_msd").run(study)
    assert prep["St"] == 1.0
    assert [c["phi"] for c in prep["curves"]] == list(TINY_PHI)
    for c in prep["curves"]:
        key = study.runs[(study.runs.St == 1.0) & np.isclose(study.runs.phi, c["phi"])]["key"].iloc[0]
        ds = study.store.load(key)
        np.testing.assert_array_equal(c["msd22"], ds["msd"].sel(i=2, j=2).values)


def test_fig8_brady_morris_line_has_slope_0006(study):
    prep = figure_module("fig8_low_stokes").run(study)
    np.testing.assert_allclose(prep["brady_morris"], 0.006 * prep["phi_line"])
    assert prep["St"] == 1.0 and len(prep["D"]) == len(TINY_PHI)


def test_report_has_a_row_per_point_with_theory_and_a_priori_values(study):
    text = render(study)
    assert "quick variant" in text
    for section in ("Agitation", "D22", "D33"):
        assert section in text
    paper_part = re.split(r"^## (?:Self-diffusion tensor|Off-diagonal|Second theory)", text, flags=re.M)[0]
    rows = [ln for ln in paper_part.splitlines() if re.match(r"^\| (10|3\.5|1) \| 0\.\d+ \|", ln)]
    assert len(rows) == 3 * len(TINY_ST) * len(TINY_PHI)
    off = text.split("## Off-diagonal")[1].split("## Box size")[0]
    assert len([ln for ln in off.splitlines() if re.match(r"^\| (10|3\.5|1) \| 0\.\d+ \|", ln)]) == 9
    for ln in rows:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        assert cells[3] in ("ignited", "quenched")
        assert "±" in cells[4]  # simulated value with its error
    d22 = [ln for ln in text.split("## Self-diffusion D22")[1].splitlines() if ln.startswith("| 10 | 0.05")][0]
    cells = [c.strip() for c in d22.strip("|").split("|")]
    p = study.points[(study.points.St == 10.0) & (study.points.phi == 0.05)].iloc[0]
    assert float(cells[5]) == pytest.approx(p["apriori_D22"], rel=1e-3)


def test_report_compares_collisions_with_encounters_per_point(study):
    text = render(study)
    if not HAVE_ENGINE:
        pytest.skip("synthetic runs have no encounter counts")
    part = text.split("## Collisions and encounters")[1].split("\n## ")[0]
    rows = [ln for ln in part.splitlines() if re.match(r"^\| (10|3\.5|1) \| 0\.\d+ \|", ln)]
    assert len(rows) == len(TINY_ST) * len(TINY_PHI)
    for ln in rows:
        tau_c, tau_e, ratio = (float(c) for c in ln.strip("|").split("|")[2:5])
        assert tau_e >= tau_c * (1 - 1e-9) and ratio >= 1.0


def test_report_gives_the_whole_run_cost_per_collision(study):
    """The cost table's microseconds per collision are the runs' wall time over their collisions,
    transient included (which are at least the window's)."""
    if not HAVE_ENGINE:
        pytest.skip("synthetic runs have no collision totals")
    part = render(study).split("## Cost of the runs")[1].split("\n## ")[0]
    rows = [ln for ln in part.splitlines() if re.match(r"^\| (10|3\.5|1) \| 0\.\d+ \|", ln)]
    assert len(rows) == len(study.runs)
    for ln in rows:
        cells = [float(c) for c in ln.strip("|").split("|")]
        collisions, wall, us = cells[4], cells[5], cells[6]
        assert us == pytest.approx(1e6 * wall / collisions, rel=1e-2)  # (printed to 3-4 digits)
    runs = study.runs
    assert (runs.total_collisions.astype(float) >= runs.n_collisions.astype(float)).all()


def test_figures_cli_writes_eighteen_files_and_report(tiny_store, tmp_path):
    res = CliRunner().invoke(main, ["figures", "--store", str(tiny_store), "--out", str(tmp_path / "f")])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output.strip().splitlines()[-1])
    n_homogeneity = 2 if HAVE_ENGINE else 0  # homogeneity.png/.pdf from the runs' profiles (real runs)
    assert out["figures"] == 18 + n_homogeneity and out["points"] == len(TINY_ST) * len(TINY_PHI)
    assert len(list((tmp_path / "f").glob("fig*.png"))) == 9 and len(list((tmp_path / "f").glob("fig*.pdf"))) == 9
    assert (tmp_path / "f" / "homogeneity.png").exists() == bool(n_homogeneity)
    assert (tmp_path / "f" / "report.md").read_text().startswith("# sheardiff")


def test_reproduce_quick_is_sweep_plus_figures_plus_report(tmp_path):
    """Storage/figure plumbing of ``reproduce`` (synthetic task body; the real one is timed in
    benchmarks)."""
    res = CliRunner().invoke(main, ["reproduce", "--quick", "--store", str(tmp_path / "s"), "--out",
                                    str(tmp_path / "f"), "--workers", "1", "--no-progress",
                                    "--run-fn", "sheardiff_synthetic_runs:synthetic_run"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output.strip().splitlines()[-1])
    assert out["points"] == 24 and out["complete"] == 24 and out["figures"] == 18
    assert "quick variant" in (tmp_path / "f" / "report.md").read_text()
    again = CliRunner().invoke(main, ["reproduce", "--quick", "--store", str(tmp_path / "s"), "--out",
                                      str(tmp_path / "f"), "--workers", "1", "--no-progress",
                                      "--run-fn", "sheardiff_synthetic_runs:synthetic_run"])
    assert json.loads(again.output.strip().splitlines()[-1])["skipped"] == 24


def test_diffusion_section_uses_the_points_of_the_paper_tables_and_its_rms_is_theirs(study):
    from sheardiff.figures.report_diffusion import apriori_points, diffusion_section, rms_table

    pts = apriori_points(study.points)
    p = study.points.sort_values(["St", "phi"]).reset_index(drop=True)
    np.testing.assert_allclose(pts["eq9_22"], p["apriori_D22"])  # the D22 table's a-priori column
    np.testing.assert_allclose(pts["corr_33"], p["corrected_D33"])
    np.testing.assert_allclose(pts["sim_11"], p["D11"])
    tab = rms_table(pts)
    rel = (p["apriori_D22"] - p["D22"]) / p["D22"]
    assert tab["all"]["eq9"]["22"] == pytest.approx(float(np.sqrt(np.nanmean(rel**2))))
    text = diffusion_section(study)
    assert f"{100 * tab['all']['corr']['33']:.1f} %" in text


def test_report_says_how_the_runs_started(study):
    import pandas as pd

    from sheardiff.figures.report import _starts

    n = len(study.runs)
    assert f"starts: cold ({n})." in render(study)  # the tiny store's runs are cold starts
    mixed = pd.DataFrame({"start": ["theory", "cold", None, "theory"]})
    assert _starts(mixed) == "cold (2), theory (2)"  # a run without the label was cold
    assert _starts(pd.DataFrame({"St": [1.0]})) == "cold (1)"


def test_the_pdf_keeps_the_layout_of_the_png(tmp_path):
    import matplotlib.pyplot as plt

    from sheardiff.figures import style

    fig, ax = plt.subplots(figsize=(4, 3), constrained_layout=True)
    ax.plot([1e-2, 1e2], [1e-3, 1e1])
    ax.set(xscale="log", yscale="log", xlabel=r"$t \gamma$", ylabel=r"$\langle \Delta x_2^2 \rangle / a^2$")
    fig.savefig(tmp_path / "ref.png", dpi=150)
    drawn = ax.get_position().bounds
    paths = style.save(fig, tmp_path, "f")
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    assert paths[1].read_bytes()[:5] == b"%PDF-" and paths[0].stat().st_size > 1000
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    # the PDF was drawn without a second layout pass (a placeholder engine lays nothing out)
    assert not isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)
    np.testing.assert_allclose(ax.get_position().bounds, drawn, atol=1e-12)
