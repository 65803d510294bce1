"""Fig. 10 (extra): restitution as an axis. T, the anisotropy T_ij/T, tau_p/tau_c, D22 and D33
against e at a few (St, phi), simulation symbols beside the ignited theory (solid; its hottest
branch, with Eq. (9) for D) and Eq. (9) fed with the simulated T_ij and tau_c (open diamonds).

Input: a store of runs over e (``sheardiff sweep --e 1,0.9,0.8,0.7``), cold starts; one box
size and one averaging length (the largest in the store unless named). Colour per phi, symbol
per St (the paper's: triangle 10, star 5).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from . import style
from .data import number_of as _g, temperature_error

SETTINGS = {
    "name": "fig10_restitution",
    "title": r"Fig. 10: restitution coefficient $e$",
    "xlabel": r"$e$",
    "figsize": (11.0, 9.2),
    "e_line": np.linspace(0.6, 1.0, 41),
}

#: Panels: (quantity, y label, log scale).
PANELS = (("T", r"$T/(\gamma a)^2$", True), ("T11", r"$T_{11}/T$", False), ("T22", r"$T_{22}/T$", False),
          ("T33", r"$T_{33}/T$", False), ("T12", r"$T_{12}/T$", False), ("ratio", r"$\tau_p/\tau_c$", True),
          ("D22", r"$D_{22}/(\gamma a^2)$", True), ("D33", r"$D_{33}/(\gamma a^2)$", True))

PHI_COLORS = ("#1f4e9c", "#c0392b", "#2e8b57", "#7d3c98", "#b8860b")
#: Theory line style per Stokes number.
ST_LINES = {10.0: "-", 5.0: "--"}


def st_line(St: float):
    return ST_LINES.get(float(St), ":")


def points(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per simulated (St, phi, e): the observables of the figure with their errors.

    Anisotropies are ``T_ij/T``; errors: blocking errors of the run (``T_ij_err``; ``T_err``,
    :func:`.data.temperature_error`), ``tau_c``
    by counting (``tau_c/sqrt(n_collisions)``), D from the MSD groups (``D_err``).
    """
    from sheardiff.theory import diffusion_pure_shear

    rows = []
    for _, r in runs.iterrows():
        T = _g(r, "T")
        T_err = temperature_error(r)
        row = {"St": _g(r, "St"), "phi": _g(r, "phi"), "e": _g(r, "e"), "N": int(_g(r, "N")),
               "phi_realised": _g(r, "phi_realised"), "T": T, "T_err": T_err,
               "state": str(r.get("state", "")), "key": str(r.get("key", ""))}
        for name, (i, j) in (("T11", (1, 1)), ("T22", (2, 2)), ("T33", (3, 3)), ("T12", (1, 2))):
            v, ev = _g(r, f"T_ij_{i}{j}"), _g(r, f"T_ij_err_{i}{j}")
            row[name] = v / T
            row[f"{name}_err"] = abs(v / T) * math.hypot(ev / v if v else 0.0, T_err / T)
        tau_c, n = _g(r, "tau_c"), _g(r, "n_collisions")
        tau_p = _g(r, "tau_p")
        row["tau_c"] = tau_c
        row["ratio"] = tau_p / tau_c
        row["ratio_err"] = row["ratio"] / math.sqrt(n) if n > 0 else np.nan
        for q in ("D22", "D33"):
            k = q[1:]
            row[q], row[f"{q}_err"] = _g(r, f"D_{k}"), _g(r, f"D_err_{k}")
        T_ij = np.array([[_g(r, f"T_ij_{i}{j}") for j in (1, 2, 3)] for i in (1, 2, 3)])
        D = diffusion_pure_shear(T_ij, tau_c, tau_p, row["phi_realised"], row["e"], _g(r, "shear_rate"))
        row["apriori_D22"], row["apriori_D33"] = float(D[1, 1]), float(D[2, 2])
        rows.append(row)
    return pd.DataFrame(rows).sort_values(["St", "phi", "e"]).reset_index(drop=True) if rows else pd.DataFrame()


def theory_point(St: float, phi: float, e: float) -> dict:
    """The ignited theory's hottest branch at one point, with Eq. (9) for D22 and D33; nan where
    the closure has no ignited branch (none with ``tau_p/tau_c > 1``, the regime rule of
    ``sheardiff.settings.regime``: its low root is the quenched state, outside the closure)."""
    from sheardiff import theory
    from sheardiff.settings import regime

    br = theory.ignited(St, phi, e)
    if not br or regime([b.tau_p_over_tau_c for b in br], [b.T for b in br])[0] != "ignited":
        return {q: np.nan for q, _, _ in PANELS} | {"n_branches": 0, "stable": False}
    b = br[0]
    T = b.T
    return {"T": T, "T11": b.T_ij[0, 0] / T, "T22": b.T_ij[1, 1] / T, "T33": b.T_ij[2, 2] / T,
            "T12": b.T_ij[0, 1] / T, "ratio": b.tau_p_over_tau_c, "D22": b.D[1, 1], "D33": b.D[2, 2],
            "n_branches": len(br), "stable": bool(b.stable)}


def run(runs: pd.DataFrame) -> dict:
    """Prepared series: per (St, phi) the simulated points and the theory along ``e_line``."""
    pts = points(runs)
    e_line = SETTINGS["e_line"]
    series = []
    if not pts.empty:
        phis = sorted(pts.phi.unique())
        for (St, phi), p in pts.groupby(["St", "phi"], sort=True):
            line = [theory_point(St, phi, e) for e in e_line]
            series.append({"St": St, "phi": phi, "color": PHI_COLORS[phis.index(phi) % len(PHI_COLORS)],
                           "points": p, "theory": {q: np.array([d[q] for d in line]) for q, _, _ in PANELS}})
    return {"e_line": e_line, "series": series, "points": pts}


def plot(prep: dict, variant: str | None = None):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=SETTINGS["figsize"], constrained_layout=True)
    for ax, (q, ylabel, log) in zip(axes.flat, PANELS):
        for s in prep["series"]:
            p, St, c = s["points"], s["St"], s["color"]
            mk = style.marker(St)
            ax.errorbar(p.e, p[q], yerr=p[f"{q}_err"].where(np.isfinite(p[f"{q}_err"]), 0.0), marker=mk,
                        color=c, markerfacecolor="none" if mk != "*" else c, linestyle="none",
                        markersize=style.MARKER_SIZE + (2.5 if mk == "*" else 0), capsize=2, zorder=3,
                        label=f"St = {St:g}, phi = {s['phi']:g}")
            ax.plot(prep["e_line"], s["theory"][q], color=c, linestyle=st_line(St),
                    linewidth=1.2, zorder=2)
            if q in ("D22", "D33"):
                ax.plot(p.e, p[f"apriori_{q}"], marker="D", color=c, markerfacecolor="none", markersize=3.5,
                        linestyle="none", zorder=4)
        if log:
            ax.set_yscale("log")
        ax.set_xlabel(SETTINGS["xlabel"])
        ax.set_ylabel(ylabel)
        ax.set_xlim(0.62, 1.02)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    from matplotlib.lines import Line2D

    handles += [Line2D([], [], color="k", linestyle=st_line(St), label=f"ignited theory, St = {St:g}")
                for St in sorted({s["St"] for s in prep["series"]}, reverse=True)]
    handles += [Line2D([], [], color="k", marker="D", markerfacecolor="none", linestyle="none",
                       label="Eq. (9) with simulated T_ij, tau_c")]
    fig.legend(handles, [h.get_label() for h in handles], loc="outside lower center", ncol=4, fontsize=7.5,
               frameon=False)
    fig.suptitle(SETTINGS["title"] + (f"\n{variant}" if variant else ""), fontsize=10)
    return fig
