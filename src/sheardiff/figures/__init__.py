"""The paper's Fig. 1-8, Fig. 9 (off-diagonal D), the homogeneity figure and report.md from a results store.

One module per figure (``SETTINGS``, ``run(study) -> prepared``, ``plot(prepared, variant)
-> Figure``); shared styling in :mod:`.style`; data preparation in :mod:`.data`.
"""
from __future__ import annotations

import importlib
from pathlib import Path

FIGURE_MODULES = ("fig1_temperature", "fig2_anisotropy", "fig3_msd", "fig4_d22_apriori", "fig5_d33_apriori",
                  "fig6_timescale_ratio", "fig7_d22_theory", "fig8_low_stokes", "fig9_offdiagonal")
#: Extra studies drawn by ``sheardiff study NAME`` from their own stores (never by ``reproduce``):
#: name -> (figure module, report-section module).
EXTRA_MODULES = {"restitution": ("fig10_restitution", "report_restitution"),
                 "phase-map": ("fig11_phase_map", "report_phase_map")}


def figure_module(name: str):
    return importlib.import_module(f"{__name__}.{name}")


def draw_all(study, out_dir) -> list[Path]:
    """Draw every figure of ``study`` into ``out_dir`` as PNG and PDF; return the paths."""
    from . import style

    paths = []
    for name in FIGURE_MODULES:
        mod = figure_module(name)
        fig = mod.plot(mod.run(study), study.variant)
        paths += style.save(fig, out_dir, mod.SETTINGS["name"])
    return paths


def draw_homogeneity(study, out_dir) -> list[Path]:
    """The homogeneity figure (profiles across x2 of every run, :mod:`.homogeneity`); returns
    its paths (none when no run has profiles)."""
    from . import homogeneity, style

    prep = homogeneity.run(study)
    if not prep["runs"]:
        return []
    return style.save(homogeneity.plot(prep, study.variant), out_dir, homogeneity.SETTINGS["name"])


def draw_box_size(study, out_dir) -> list[Path]:
    """The box-size figure (:mod:`.fig_box_size`) when the study's store holds several box
    sides at one (St, phi); returns its paths (none otherwise)."""
    from . import fig_box_size, style

    prep = fig_box_size.run(study)
    if not prep["series"]:
        return []
    return style.save(fig_box_size.plot(prep, study.variant), out_dir, fig_box_size.SETTINGS["name"])


#: ``make_all(parallel=None)`` renders the report beside the figures from this many complete runs
#: on (measured on the full study's 24 runs: figures 10.4 s with the homogeneity figure, report
#: 5.3 s, loading the study 1.5 s; the second process costs ~3 s of imports and loading, which
#: small stores do not win back). [-]
PARALLEL_MIN_RUNS = 12


def _draw_every_figure(study, out_dir) -> list[Path]:
    """Fig. 1-9, then the homogeneity and box-size figures (those the study has); their paths."""
    return draw_all(study, out_dir) + draw_homogeneity(study, out_dir) + draw_box_size(study, out_dir)


def _report_body(store, quick, L, collisions_per_particle) -> str:
    """The second process of :func:`make_all`: load the study and render the report's text."""
    from .data import load_study
    from .report import render_body

    return render_body(load_study(store, L=L, collisions_per_particle=collisions_per_particle, force_quick=quick))


def make_all(store, out_dir, quick: bool = False, L=None, collisions_per_particle=None, *,
             parallel: bool | None = None) -> dict:
    """Load ``store``, draw Fig. 1-9, the homogeneity and box-size figures and write ``report.md``
    into ``out_dir``.

    parallel : render the report's text in a second process while this one draws the figures
        (the same files; ``None``: where two cores are usable and the store holds at least
        :data:`PARALLEL_MIN_RUNS` complete runs).
    """
    from .data import load_study
    from .report import write_report

    study = load_study(store, L=L, collisions_per_particle=collisions_per_particle, force_quick=quick)
    out_dir = Path(out_dir)
    if parallel is None:
        from sheardiff.simulation import usable_cores

        parallel = usable_cores() >= 2 and len(study.runs) >= PARALLEL_MIN_RUNS
    if not parallel:
        figures = _draw_every_figure(study, out_dir)
        report = write_report(study, out_dir / "report.md", figures)
        return {"figures": figures, "report": report, "study": study}
    import multiprocessing
    import warnings
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    out_dir.mkdir(parents=True, exist_ok=True)
    # spawn: a fresh interpreter (no fork of this process's threads, e.g. a closed Dask cluster's)
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        other = pool.submit(_report_body, study.store.path, quick, L, collisions_per_particle)
        figures = _draw_every_figure(study, out_dir)
        try:
            body = other.result()
        except BrokenProcessPool as exc:  # no second interpreter here (e.g. a __main__ read from stdin)
            warnings.warn(f"the report's second process failed ({exc}); rendering it here", RuntimeWarning,
                          stacklevel=2)
            body = None
    report = write_report(study, out_dir / "report.md", figures, body=body)
    return {"figures": figures, "report": report, "study": study}


__all__ = ["FIGURE_MODULES", "EXTRA_MODULES", "draw_all", "draw_homogeneity", "draw_box_size", "make_all",
           "figure_module"]
