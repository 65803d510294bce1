"""Homogeneity figure: the profiles across x2 of every run in a study, one figure for all points.

Left: ``n(x2)/(N/L^3)`` (1 when uniform); right: the slip ``<C1>(x2)/sqrt(T)`` (``u1(x2) - gamma
<x2>`` over the thermal speed, 0 under uniform shear), against ``x2/L``, with one standard error.
Runs flagged ``homogeneous = 0`` by :class:`sheardiff.samplers.Profiles` are drawn in red and
named in the legend; the others thin in their St colour. Runs stored before the profiles
existed are skipped (:func:`profiles` says how many).
"""
from __future__ import annotations

import math

import numpy as np

from . import style

SETTINGS = {"name": "homogeneity", "title": "Profiles across the gradient direction",
            "figsize": (9.0, 4.2)}


def _flag(row):
    try:
        return float(row.get("homogeneous", math.nan))
    except (TypeError, ValueError):
        return math.nan


def profiles(study) -> dict:
    """Per run: St, phi, seed, key, flag, ``x2/L`` and the two normalised profiles with errors.

    Returns ``{"runs": [...], "skipped": number of runs without profiles}``.
    """
    out, skipped = [], 0
    for _, row in study.runs.iterrows():
        ds = study.store.load(row["key"])
        if "density_profile" not in ds:
            skipped += 1
            continue
        L = float(row["L"])
        N = float(row["N"])
        T = float(row["T"]) if math.isfinite(float(row["T"])) and float(row["T"]) > 0 else math.nan
        n_mean = N / L**3
        out.append({
            "St": float(row["St"]), "phi": float(row["phi"]), "seed": int(row.get("seed", 0)), "key": row["key"],
            "homogeneous": _flag(row), "z": float(row.get("homogeneity_z", math.nan)),
            "x": ds["x2_bin"].values.astype(float) / L,
            "n": ds["density_profile"].values.astype(float) / n_mean,
            "n_err": ds["density_profile_err"].values.astype(float) / n_mean,
            "slip": ds["slip_profile"].values.astype(float) / math.sqrt(T),
            "slip_err": ds["slip_profile_err"].values.astype(float) / math.sqrt(T),
        })
    return {"runs": out, "skipped": skipped}


def run(study) -> dict:
    return profiles(study)


def plot(prep: dict, variant: str | None = None):
    import matplotlib.pyplot as plt

    fig, (ax_n, ax_u) = plt.subplots(1, 2, figsize=SETTINGS["figsize"], constrained_layout=True)
    for ax, key, ylabel, ref in ((ax_n, "n", r"$n(x_2)\,L^3/N$", 1.0),
                                 (ax_u, "slip", r"$\langle C_1\rangle(x_2)/\sqrt{T}$", 0.0)):
        ax.axhline(ref, color="0.3", linewidth=0.8, linestyle=":")
        for r in prep["runs"]:
            bad = r["homogeneous"] == 0.0
            kw = dict(color="#d62728", linewidth=1.6, zorder=3,
                      label=f"St = {r['St']:g}, phi = {r['phi']:g}, seed {r['seed']} (z = {r['z']:.1f})") if bad \
                else dict(color=style.color(r["St"]), linewidth=0.7, alpha=0.6, zorder=2, label="_")
            err = np.where(np.isfinite(r[f"{key}_err"]), r[f"{key}_err"], 0.0)
            ax.errorbar(r["x"], r[key], yerr=err, marker=".", markersize=3, capsize=1.5, elinewidth=0.6, **kw)
        ax.set_xlabel(r"$x_2/L$")
        ax.set_ylabel(ylabel)
        ax.set_xlim(0, 1)
    n_bad = sum(r["homogeneous"] == 0.0 for r in prep["runs"])
    title = (f"{SETTINGS['title']}: {len(prep['runs'])} runs, "
             + (f"{n_bad} NOT homogeneous (red)" if n_bad else "all homogeneous"))
    if prep["skipped"]:
        title += f"; {prep['skipped']} without profiles"
    ax_n.set_title(title, fontsize=9, loc="left")
    if n_bad:
        ax_u.legend(fontsize=6.5, frameon=False, loc="best")
    if variant:
        fig.suptitle(variant, fontsize=7, color="#b03a2e", wrap=True)
    return fig
