"""Matplotlib helpers for the experiments' figures (Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

DPI = 120


def figure(width: float = 6.4, height: float = 4.0) -> tuple[Figure, Axes]:
    """A new figure with one axes, grid on."""
    fig, ax = plt.subplots(figsize=(width, height))
    ax.grid(True, alpha=0.3)
    return fig, ax


def grid(rows: int, cols: int, width: float, height: float, **kwargs: Any) -> tuple[Figure, Any]:
    """A figure with a ``rows`` × ``cols`` array of axes."""
    fig, axes = plt.subplots(rows, cols, figsize=(width, height), squeeze=False, **kwargs)
    return fig, axes


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG to ``path`` and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
