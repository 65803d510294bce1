"""report.md: for every simulated (St, phi) the simulated T, tau_p/tau_c, D22, D33 (with
errors) beside the ignited/quenched theory and the a priori Eq. (9) values, the relative
differences and the regime the theory picks (ignited if a branch exists with
tau_p/tau_c > 1, else quenched; rule of ``theory.a_priori_tau_c``)."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from sheardiff.store import atomic_write_bytes, code_version


def _f(x, digits=4):
    try:
        x = float(x)
    except (TypeError, ValueError):
        return "-"
    if not math.isfinite(x):
        return "-"
    return f"{x:.{digits}g}"


def _pm(v, e):
    if not np.isfinite(v):
        return "-"
    return f"{_f(v)} ± {_f(e, 2)}" if np.isfinite(e) else _f(v)


def _notes(notes) -> list[str]:
    """Markdown lines of a section's notes (each in italics), then a blank line; none if none."""
    return [f"*{n}*" for n in notes] + ([""] if notes else [])


def _rel(theory, sim):
    """Relative difference (theory - simulation)/simulation, in percent."""
    try:
        theory, sim = float(theory), float(sim)
    except (TypeError, ValueError):
        return "-"
    if not (math.isfinite(theory) and math.isfinite(sim)) or sim == 0:
        return "-"
    return f"{100 * (theory - sim) / sim:+.0f} %"


def _table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def tau_c_followed(points) -> dict:
    """Which quenched tau_c the simulated one follows where the theory is quenched:
    rms of ln(tau_c,sim / tau_c,model) for the paper's pi/(16 phi gamma) and the derived one."""
    from sheardiff import theory

    q = points[points.regime == "quenched"] if "regime" in points else points.iloc[0:0]
    if q.empty:
        return {}
    phi = q.phi_realised.to_numpy(float)
    sim = q.tau_c.to_numpy(float)
    out = {"paper": float(np.sqrt(np.nanmean(np.log(sim / theory.tau_c_quenched(phi)) ** 2)))}
    try:
        out["derived"] = float(np.sqrt(np.nanmean(np.log(sim / theory.tau_c_quenched_derived(phi)) ** 2)))
    except Exception:  # noqa: BLE001
        pass
    return out


def encounter_section(pts) -> list[str]:
    """Collisions against encounters per point (docs/theory.md section 6a): where pairs chatter
    (quenched, dilute) ``tau_c`` depends on how the integrator resolves the repeats, the encounter
    time does not; compared with the shear-encounter (Smoluchowski) time ``1/((8/pi) phi g0 gamma)``."""
    if "tau_encounter" not in pts or not np.isfinite(pts["tau_encounter"].astype(float)).any():
        return []
    from sheardiff.theory.collisions import shear_encounter_frequency

    rows = []
    for _, r in pts.sort_values(["St", "phi"], ascending=[False, True]).iterrows():
        rows.append([_f(r.St), _f(r.phi, 3), _f(r.tau_c), _f(r.tau_encounter), _f(r.collisions_per_encounter, 3),
                     _f(1.0 / float(shear_encounter_frequency(float(r.phi_realised))))])
    return ["## Collisions and encounters", "",
            "An encounter is a collision that is not the repeat of a pair whose latest collisions were with "
            "each other. Where pairs held together by the shear chatter (quenched, dilute), the collision "
            "count and tau_c depend on how finely the integrator resolves the repeats, the encounter time "
            "does not (docs/theory.md, section 6a); the shear-encounter time is that of particles following "
            "the flow, 1/((8/pi) phi g0 gamma).", "",
            _table(["St", "phi", "tau_c", "tau_encounter", "collisions per encounter", "shear-encounter time"],
                   rows), ""]


def cost_section(runs) -> list[str]:
    """Wall time of every run against the collisions it simulated (transient included): the
    whole-run cost per collision of the speed target (benchmarks/README.md). Runs stored before
    the ``total_collisions`` key are left out."""
    if "total_collisions" not in runs or "wall_time_s" not in runs:
        return []
    q = runs[np.isfinite(runs["total_collisions"].astype(float)) & (runs["total_collisions"].astype(float) > 0)]
    if q.empty:
        return []
    rows = []
    for _, r in q.sort_values(["St", "phi"], ascending=[False, True]).iterrows():
        wall, n = float(r.wall_time_s), float(r.total_collisions)
        rows.append([_f(r.St), _f(r.phi, 3), _f(r.N, 6), _f(r.time), f"{n:.4g}", _f(wall, 3), _f(1e6 * wall / n, 3)])
    wall, n = float(q.wall_time_s.astype(float).sum()), float(q.total_collisions.astype(float).sum())
    return ["## Cost of the runs", "",
            "Wall time of each run (drag, shear and sampling included) against every collision it "
            f"simulated, transient included. All {len(q)} runs: {wall:.4g} s for {n:.4g} collisions, "
            f"{1e6 * wall / n:.3g} us per collision (runs of a sweep share the machine's cores).", "",
            _table(["St", "phi", "N", "simulated time", "collisions", "wall (s)", "us per collision"], rows), ""]


def homogeneity_section(runs) -> list[str]:
    """Report lines on the profiles across x2: every run whose density or velocity profile left
    the homogeneous state (``homogeneous = 0``, :class:`sheardiff.samplers.Profiles`) is named."""
    lines = ["## Homogeneity of the runs (profiles across x2)", ""]
    if "homogeneous" not in runs or runs.empty:
        return lines + ["No run in this study has profiles (stored before the profiles sampler).", ""]
    flag = runs["homogeneous"].astype(float)
    bad = runs[flag == 0.0]
    undecided = int(flag.isna().sum())
    lines.append(f"{int((flag == 1.0).sum())} of {len(runs)} runs homogeneous (density and u1 - gamma x2 "
                 "within 4 standard errors in every slab)"
                 + (f"; {undecided} too short to decide" if undecided else "") + ".")
    if not bad.empty:
        lines += ["", "**Runs that left the homogeneous state** (their averages are not those of uniform "
                  "shear; see homogeneity.png):", ""]
        for _, r in bad.sort_values(["St", "phi"]).iterrows():
            z = r.get("homogeneity_z", float("nan"))
            lines.append(f"- **INHOMOGENEOUS** St = {_f(r.St)}, phi = {_f(r.phi, 3)}, seed {r.get('seed', '-')}: "
                         f"largest deviation {_f(z, 3)} standard errors (`{r['key']}`)")
    return lines + [""]


def render(study, figures=(), body: str | None = None) -> str:
    """report.md's text: :func:`render_body` (``body``, when it was rendered already) and the list
    of ``figures`` (paths; the PNGs linked)."""
    return (render_body(study) if body is None else body) + "".join(line + "\n" for line in figure_lines(figures))


def figure_lines(figures) -> list[str]:
    """The report's closing section, links to the PNG files among ``figures`` (none: no section)."""
    if not figures:
        return []
    return ["## Figures", ""] + [f"- [{Path(p).name}]({Path(p).name})" for p in figures
                                 if str(p).endswith(".png")] + [""]


def _starts(runs) -> str:
    """``"theory (24)"``, ``"cold (20), theory (4)"``: how the runs started (a run from before the
    start option, without the column, was cold; docs/theory.md section 10)."""
    if "start" in runs:
        starts = runs["start"].fillna("cold").astype(str)
    else:
        starts = pd.Series(["cold"] * len(runs), dtype=str)
    counts = starts.value_counts().sort_index()
    return ", ".join(f"{name} ({n})" for name, n in counts.items()) if len(counts) else "none"


def render_body(study) -> str:
    """report.md's text before the list of figures (it needs only the study, so it can be
    rendered beside the figures: :func:`sheardiff.figures.make_all`)."""
    from sheardiff import theory

    pts = study.points
    lines = ["# sheardiff: reproduction report", ""]
    lines.append(f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} by sheardiff {code_version()} "
                 f"from store `{study.store.path}`.")
    lines.append("")
    if study.variant:
        lines += [f"**{study.variant}.** Numbers below are from this reduced study, not the paper's sizes.", ""]
    n_runs = len(study.runs)
    lines.append(f"Runs used: {n_runs} complete; (St, phi) points: {len(pts)}; e = {study.e:g}; "
                 f"failed runs in the store: {len(study.failed)}; starts: {_starts(study.runs)}.")
    for note in study.notes:
        lines.append(f"- note: {note}")
    if len(study.failed):
        lines += ["", "Failed runs (error, last line):", ""]
        for _, r in study.failed.iterrows():
            err = str(r.get("error", "")).strip().splitlines()
            lines.append(f"- `{r['key']}`: {err[-1] if err else ''}")
    lines += ["", "Regime: the theory picks *ignited* if an ignited branch exists with tau_p/tau_c > 1 "
              "(the hottest such branch), else *quenched* (Tsao & Koch x 2 g0). "
              "Relative differences are (theory - simulation)/simulation. Errors are one standard error "
              "(block averages, seeds combined).", ""]
    if pts.empty:
        lines.append("No complete runs in the store.")
        return "\n".join(lines) + "\n"

    derived = np.asarray(theory.tau_c_quenched_derived(pts.phi_realised.to_numpy(float)), float) \
        if hasattr(theory, "tau_c_quenched_derived") else np.full(len(pts), np.nan)
    paper_q = np.asarray(theory.tau_c_quenched(pts.phi_realised.to_numpy(float)), float)

    rows_T, rows_D22, rows_D33 = [], [], []
    for n, (_, r) in enumerate(pts.sort_values(["St", "phi"], ascending=[False, True]).iterrows()):
        idx = pts.index.get_loc(r.name)
        head = [_f(r.St), _f(r.phi, 3), str(r.N), r.regime]
        rows_T.append(head + [
            _pm(r["T"], r.T_err), _f(r.ignited_T), _f(r.quenched_T), _rel(r.theory_T, r["T"]),
            _pm(r.aniso, r.aniso_err), _f(r.theory_aniso),
            _pm(r.ratio, r.ratio_err), _f(r.ignited_ratio), _f(r.tau_p / paper_q[idx]),
            _f(r.tau_p / derived[idx]), _rel(r.theory_ratio, r.ratio)])
        for rows, c in ((rows_D22, "D22"), (rows_D33, "D33")):
            rows.append(head + [
                _pm(r[c], r[f"{c}_err"]), _f(r[f"apriori_{c}"]), _rel(r[f"apriori_{c}"], r[c]),
                _f(r[f"ignited_{c}"]), _f(r[f"quenched_{c}"]), _rel(r[f"theory_{c}"], r[c]),
                _f(r.theory_D_iso), _rel(r.theory_D_iso, r[c])])
    lines += ["## Agitation and collision time (Fig. 1, 2, 6)", "",
              _table(["St", "phi", "N", "regime", "T sim", "T ignited", "T quenched", "T rel. diff",
                      "(T11-T)/T sim", "(T11-T)/T theory", "tau_p/tau_c sim", "ignited", "quenched (paper)",
                      "quenched (derived)", "tau_p/tau_c rel. diff"], rows_T), ""]
    follow = tau_c_followed(pts)
    if follow:
        lines.append("In the quenched regime the simulated tau_c differs from the paper's pi/(16 phi gamma) "
                     f"by {100 * (math.exp(follow['paper']) - 1):.0f} % (rms of the log ratio)"
                     + (f" and from the derived shear-encounter estimate by "
                        f"{100 * (math.exp(follow['derived']) - 1):.0f} %" if "derived" in follow else "")
                     + ": the simulation follows the "
                     + ("derived" if follow.get("derived", np.inf) < follow["paper"] else "paper's")
                     + " estimate more closely.")
        lines.append("")
    for title, rows, c in (("Self-diffusion D22 (Fig. 4, 7, 8)", rows_D22, "D22"),
                           ("Self-diffusion D33 (Fig. 5)", rows_D33, "D33")):
        lines += [f"## {title}", "",
                  _table(["St", "phi", "N", "regime", f"{c} sim", "a priori Eq. (9)", "a priori rel. diff",
                          "ignited Eq. (9)", "quenched Eq. (9)", "theory rel. diff", "D_iso", "D_iso rel. diff"],
                         rows), ""]
    from .report_diffusion import diffusion_section
    lines += [diffusion_section(study)]
    st1 = pts[pts.St == 1.0]
    if not st1.empty:
        ratio = st1.D22 / (st1.phi_realised)
        lines += ["## St = 1 against Brady & Morris (Fig. 8)", "",
                  "D22/(gamma a^2 phi) simulated: " + ", ".join(
                      f"phi = {p:g}: {_f(v, 3)}" for p, v in zip(st1.phi, ratio)) + " (Brady & Morris: 0.006).", ""]
    from .report_theory2 import theory2_section
    lines += [theory2_section(study)]
    from .report_box_size import box_size_section
    from .report_offdiagonal import offdiagonal_section
    lines += [offdiagonal_section(study), box_size_section(study)]
    lines += encounter_section(pts)
    lines += cost_section(study.runs)
    lines += homogeneity_section(study.runs)
    return "\n".join(lines) + "\n"


def write_report(study, path, figures=(), body: str | None = None) -> Path:
    """Write report.md atomically (``body``: the text of :func:`render_body` when it was rendered
    already, else rendered here from ``study``); returns its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, render(study, figures, body).encode())
    return path
