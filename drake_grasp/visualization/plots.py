"""Figures for reports (matplotlib figures drawn off screen, whatever the session's backend), written
atomically."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from drake_grasp.io import atomic_write_bytes


def save_figure(fig: Figure, path: Path) -> Path:
    """``fig`` laid out and written to ``path`` as PNG, atomically."""
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return atomic_write_bytes(path, buffer.getvalue())


def histogram(path: Path, series: dict[str, list[float]], xlabel: str, bins: int = 30) -> Path:
    """Overlaid histograms of each named series (empty series are left out)."""
    fig = Figure(figsize=(6.4, 3.6), dpi=100)
    ax = fig.subplots()
    values = [v for v in series.values() if v]
    if values:
        edges = np.histogram_bin_edges(np.concatenate(values), bins=bins)
        for label, v in series.items():
            if v:
                ax.hist(v, bins=edges, alpha=0.55, label=f"{label} (n={len(v)})")
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no detections", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("trials")
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def bar_chart(path: Path, labels: list[str], totals: list[int], successes: list[int]) -> Path:
    """Horizontal bars: trials per row, the successful part filled."""
    fig = Figure(figsize=(7.5, 0.35 * max(len(labels), 3) + 1.0), dpi=100)
    ax = fig.subplots()
    y = np.arange(len(labels))
    ax.barh(y, totals, color="#dddddd", label="trials")
    ax.barh(y, successes, color="#3a7d44", label="successes")
    ax.set_yticks(y, labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("trials")
    ax.legend(fontsize=8, loc="lower right")
    return save_figure(fig, path)
