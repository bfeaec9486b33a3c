"""Figures for reports (matplotlib, no display), written atomically."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_grasp.io import atomic_write_bytes  # noqa: E402


def histogram(path: Path, series: dict[str, list[float]], xlabel: str, bins: int = 30) -> Path:
    """Overlaid histograms of each named series (empty series are left out)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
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
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return atomic_write_bytes(path, buffer.getvalue())


def bar_chart(path: Path, labels: list[str], totals: list[int], successes: list[int]) -> Path:
    """Horizontal bars: trials per row, the successful part filled."""
    fig, ax = plt.subplots(figsize=(7.5, 0.35 * max(len(labels), 3) + 1.0), dpi=100)
    y = np.arange(len(labels))
    ax.barh(y, totals, color="#dddddd", label="trials")
    ax.barh(y, successes, color="#3a7d44", label="successes")
    ax.set_yticks(y, labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("trials")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return atomic_write_bytes(path, buffer.getvalue())
