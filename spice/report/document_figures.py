"""Box plots of one metric, as in the report's figures 5.2-5.6, drawn as PNG bytes.

Boxes are clustered by the first text factor (the strategy) and, within a
cluster, one per level combination of the other factors (the carrier count,
printed under the box with the number of runs). Box, whiskers and outliers
are the statistics already in the report (`boxplot_stats`: Tukey's hinges and
the 1.5 x IQR rule, as R draws them), passed to matplotlib's `bxp` so the
figure cannot disagree with the numbers.
"""

from __future__ import annotations

import io
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["boxplot_png"]

_COLOURS = ("#4C72B0", "#DD8452", "#55A868", "#C44E52", "#8172B3", "#937860", "#DA8BC3")


def boxplot_png(metric: dict[str, Any], factors: list[dict[str, Any]]) -> bytes:
    """The box plot of a metric record of `analyse_metric`, as PNG bytes (deterministic)."""
    text = [f["name"] for f in factors if not f["numeric"]]
    cluster = text[0] if text else None
    others = [f["name"] for f in factors if f["name"] != cluster]
    clusters: dict[Any, list[dict[str, Any]]] = {}
    for group in metric["groups"]:
        key = None if cluster is None else group["levels"][cluster]
        clusters.setdefault(key, []).append(group)
    inner = sorted({_inner(g, others) for g in metric["groups"]})
    colour = {label: _COLOURS[i % len(_COLOURS)] for i, label in enumerate(inner)}
    fig = Figure(figsize=(7.0, 3.6), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    stats, positions, colours, texts = [], [], [], []
    x = 0.0
    centres = []
    for key, groups in clusters.items():
        start = x
        for g in groups:
            label = _inner(g, others)
            texts.append((x, f"{label}\nn={g['n']}" if label else f"n={g['n']}"))
            if g["box"] is not None:
                stats.append(_bxp(g))
                positions.append(x)
                colours.append(colour[label])
            x += 1.0
        centres.append(((start + x - 1.0) / 2, "all runs" if key is None else str(key)))
        x += 0.8
    if stats:
        parts = ax.bxp(stats, positions=positions, widths=0.6, patch_artist=True)
        for box, c in zip(parts["boxes"], colours, strict=True):
            box.set_facecolor(c)
            box.set_alpha(0.75)
        for line in parts["medians"]:
            line.set_color("black")
    ax.set_xticks([c for c, _ in centres], [name for _, name in centres])
    ax.set_xlim(-0.8, max(x - 0.8, 0.8))
    ax.tick_params(axis="x", length=0, pad=26)
    for pos, label in texts:
        ax.annotate(
            label,
            (pos, 0),
            xycoords=("data", "axes fraction"),
            xytext=(0, -3),
            textcoords="offset points",
            ha="center",
            va="top",
            fontsize=7,
        )
    unit = f" ({metric['unit']})" if metric["unit"] else ""
    ax.set_ylabel(metric["label"] + unit)
    ax.grid(axis="y", alpha=0.3)
    if others:
        ax.set_title(
            f"{metric['label']} by {cluster or 'group'}; under each box: "
            f"{', '.join(others)} and the number of runs",
            fontsize=9,
        )
    fig.tight_layout()
    out = io.BytesIO()
    fig.savefig(out, format="png", metadata={"Software": None})
    return out.getvalue()


def _inner(group: dict[str, Any], others: list[str]) -> str:
    return ", ".join(str(group["levels"][n]) for n in others)


def _bxp(group: dict[str, Any]) -> dict[str, Any]:
    b = group["box"]
    return {
        "whislo": b["lower_whisker"],
        "q1": b["lower_hinge"],
        "med": b["median"],
        "q3": b["upper_hinge"],
        "whishi": b["upper_whisker"],
        "fliers": b["outliers"],
    }
