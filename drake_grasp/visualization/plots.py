"""Figures for reports (matplotlib figures drawn off screen, whatever the session's backend), written
atomically."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from drake_grasp.io import atomic_write_bytes


def save_figure(fig: Figure, path: Path) -> Path:
    """``fig`` laid out (unless it has a layout engine of its own) and written to ``path`` as PNG, atomically."""
    if fig.get_layout_engine() is None:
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



def success_map(path: Path, points: np.ndarray, successes: np.ndarray,
                region: tuple[tuple[float, float], tuple[float, float], tuple[float, float]], *,
                cell: float = 0.1) -> Path:
    """A heat map of success over a workspace ``region`` ((x), (y), (z) ranges, m, world frame) in two views
    as seen from behind the robot (its +x ahead, +y to the left): from above (y across, x up) and from behind
    (y across, z up). Each ``cell`` m cell is coloured by its fraction of successes (blank: no trial), every
    trial is marked (o success, x failure). ``points`` is N x 3, ``successes`` N booleans."""
    fig = Figure(figsize=(10.0, 4.6), dpi=100, layout="constrained")
    successes = np.asarray(successes, dtype=bool)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    edges = [np.linspace(lo, hi, max(int(round((hi - lo) / cell)), 1) + 1) for lo, hi in region]
    image = None
    for ax, v, label in zip(fig.subplots(1, 2), (0, 2), ("x (m)", "z (m)")):
        total, _, _ = np.histogram2d(points[:, 1], points[:, v], bins=(edges[1], edges[v]))
        won, _, _ = np.histogram2d(points[successes, 1], points[successes, v], bins=(edges[1], edges[v]))
        fraction = np.where(total > 0, won / np.maximum(total, 1), np.nan)
        image = ax.pcolormesh(edges[1], edges[v], fraction.T, cmap="RdYlGn", vmin=0.0, vmax=1.0, alpha=0.8)
        ax.scatter(points[successes, 1], points[successes, v], marker="o", s=14, facecolors="none",
                   edgecolors="k", linewidths=0.7, label="success")
        ax.scatter(points[~successes, 1], points[~successes, v], marker="x", s=16, c="k", linewidths=0.9,
                   label="failure")
        ax.set_xlim(region[1][1], region[1][0])  # +y (the robot's left) on the left
        ax.set_ylim(*region[v])
        ax.set_xlabel("y (m)")
        ax.set_ylabel(label)
        ax.set_title("from above" if v == 0 else "from behind", fontsize=9)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    fig.axes[0].legend(fontsize=7, loc="lower left")
    fig.colorbar(image, ax=fig.axes, label="success fraction", shrink=0.8)
    return save_figure(fig, path)
