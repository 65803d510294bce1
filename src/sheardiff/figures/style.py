"""Shared styling of the paper's figures: symbols per St, line styles per theory, saving.

The paper's conventions (captions of Fig. 1-8): simulation symbols triangle (St = 10),
star (5), square (3.5), circle (1); ignited theory solid, quenched theory dash-dot,
``D_iso`` dotted. Colours are added per St so that lines and symbols of one St match.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: Simulation symbol per Stokes number (paper: Delta, *, square, circle).
MARKERS = {10.0: "^", 5.0: "*", 3.5: "s", 1.0: "o"}
#: Colour per Stokes number.
COLORS = {10.0: "#1f4e9c", 5.0: "#c0392b", 3.5: "#2e8b57", 1.0: "#7d3c98"}
#: Line styles of the theories.
IGNITED = "-"
QUENCHED = "-."
QUENCHED_ALT = ":"  # Fig. 2: quenched St = 1 dotted, St = 3.5 dash-dot (paper caption)
D_ISO = ":"
DERIVED = (0, (1, 1.5))
CORRECTED = "--"  # Eq. (9) with the dense correlated-motion correction (theory.diffusion_corrected)
OTHER_MARKERS = ("D", "v", "P", "X", "h", "<", ">")
OTHER_COLORS = ("#555555", "#b8860b", "#008b8b", "#8b4513", "#ff1493")

FIGSIZE = (5.2, 4.6)
MARKER_SIZE = 6.5
LINE_WIDTH = 1.4


def marker(St: float) -> str:
    """Symbol of ``St`` (paper's for 10, 5, 3.5, 1; others cycle). [-]"""
    St = float(St)
    if St in MARKERS:
        return MARKERS[St]
    return OTHER_MARKERS[int(abs(hash(St))) % len(OTHER_MARKERS)]


def color(St: float) -> str:
    """Colour of ``St``. [-]"""
    St = float(St)
    if St in COLORS:
        return COLORS[St]
    return OTHER_COLORS[int(abs(hash(St))) % len(OTHER_COLORS)]


def st_label(St: float) -> str:
    return "St = inf" if np.isinf(St) else f"St = {St:g}"


def new_figure(settings: dict):
    """A figure and axes with the settings' labels, scales and limits."""
    fig, ax = plt.subplots(figsize=settings.get("figsize", FIGSIZE), constrained_layout=True)
    ax.set_xlabel(settings["xlabel"])
    ax.set_ylabel(settings["ylabel"])
    if settings.get("xscale"):
        ax.set_xscale(settings["xscale"])
    if settings.get("yscale"):
        ax.set_yscale(settings["yscale"])
    if settings.get("xlim"):
        ax.set_xlim(*settings["xlim"])
    if settings.get("ylim"):
        ax.set_ylim(*settings["ylim"])
    return fig, ax


def title(fig, ax, settings: dict, variant: str | None) -> None:
    """Figure title (``settings["title"]``) and, for a reduced study, the variant subtitle."""
    ax.set_title(settings["title"], fontsize=10)
    if variant:
        fig.suptitle(variant, fontsize=7, color="#b03a2e", wrap=True)


def simulation(ax, x, y, St, yerr=None, xerr=None, label=None, connect: bool = False):
    """Simulation symbols of one St, with error bars drawn under the symbols.

    Bars smaller than the symbol are hidden by it (the paper shows error bars only where
    they are larger than the symbols).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return None
    kw = dict(marker=marker(St), color=color(St), markersize=MARKER_SIZE if marker(St) != "*" else MARKER_SIZE + 2.5,
              markerfacecolor="none" if marker(St) != "*" else color(St), markeredgewidth=1.2,
              linestyle="-" if connect else "none", linewidth=0.8, label=label or st_label(St), zorder=3)
    ye = None if yerr is None else np.where(np.isfinite(np.asarray(yerr, float)), np.asarray(yerr, float), 0.0)[ok]
    xe = None if xerr is None else np.where(np.isfinite(np.asarray(xerr, float)), np.asarray(xerr, float), 0.0)[ok]
    return ax.errorbar(x[ok], y[ok], yerr=ye, xerr=xe, ecolor=color(St), elinewidth=0.9, capsize=2.0, **kw)


def branch_kw(b: int) -> dict:
    """Line weight of ignited branch ``b`` (0 = hottest, drawn full; others thin, faded)."""
    return {"linewidth": LINE_WIDTH} if b == 0 else {"linewidth": 0.7, "alpha": 0.45}


def line(ax, x, y, St, linestyle, label=None, linewidth=LINE_WIDTH, alpha=1.0):
    """A theory line of one St (NaN where the theory has no solution: gaps, not zeros)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if not np.isfinite(y).any():
        return None
    return ax.plot(x, y, linestyle=linestyle, color=color(St), linewidth=linewidth, label=label, alpha=alpha,
                   zorder=2)[0]


def theory_lines(ax, x, series: dict) -> None:
    """Every ignited branch of ``series["ignited"]`` ``(n_x, branch)`` (solid) and, when present,
    ``series["quenched"]`` (dash-dot), in the colour of ``series["St"]``."""
    St = series["St"]
    for b in range(series["ignited"].shape[-1]):
        line(ax, x, series["ignited"][:, b], St, IGNITED, **branch_kw(b))
    if series.get("quenched") is not None:
        line(ax, x, series["quenched"], St, QUENCHED)


def style_legend(ax, extra_handles=(), loc="below", ncol=1):
    """Legend with St symbols first, then line-style keys (black) for the theories.

    ``loc="below"`` (default) puts it under the axes, where it never covers data.
    """
    handles, labels = ax.get_legend_handles_labels()
    keep = [(h, lab) for h, lab in zip(handles, labels) if lab and not lab.startswith("_")]
    for h in extra_handles:
        keep.append((h, h.get_label()))
    if not keep:
        return
    kw = dict(fontsize=7.5, frameon=False)
    if loc == "below":
        kw.update(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=max(ncol, 3))
    else:
        kw.update(loc=loc, ncol=ncol)
    ax.legend([h for h, _ in keep], [lab for _, lab in keep], **kw)


def key_line(linestyle, label, color_="black"):
    """A legend-only line handle (theory line-style key)."""
    from matplotlib.lines import Line2D

    return Line2D([], [], linestyle=linestyle, color=color_, linewidth=LINE_WIDTH, label=label)


def save(fig, out_dir, name: str) -> list[Path]:
    """Save ``fig`` as ``<name>.png`` (150 dpi) and ``<name>.pdf``; close it.

    The PDF keeps the layout that the PNG's draw computed (the layout engine is switched off
    after it): the same figure-relative positions without a second constrained-layout pass, which
    cost 15 % of drawing the study's figures."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext, kw in (("png", {"dpi": 150}), ("pdf", {})):
        p = out_dir / f"{name}.{ext}"
        fig.savefig(p, **kw)
        fig.set_layout_engine("none")
        paths.append(p)
    plt.close(fig)
    return paths
