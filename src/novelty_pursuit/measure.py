"""Section 5.1's measurement: the entropy of the visited-position distribution, and
Figure 7's heatmap of true visit counts with the true and estimated exploration boundary."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def visit_entropy(counts: np.ndarray) -> float:
    """Entropy in nats of the distribution the counts define (cells never visited add 0)."""
    counts = np.asarray(counts, np.float64).ravel()
    total = counts.sum()
    if total <= 0:
        return 0.0
    p = counts[counts > 0] / total
    return float(-(p * np.log(p)).sum())


def max_entropy(reachable_cells: int) -> float:
    return math.log(reachable_cells)


def true_boundary(counts: np.ndarray, reachable: np.ndarray, fraction: float = 0.10) -> np.ndarray:
    """The paper's true exploration boundary (A.6): the ``fraction`` of reachable cells with
    the fewest visits; a bool mask like ``counts``. Ties at the threshold are all included."""
    values = counts[reachable]
    k = max(1, int(round(fraction * values.size)))
    threshold = np.sort(values)[k - 1]
    return reachable & (counts <= threshold)


def plot_visit_heatmap(counts: np.ndarray, reachable: np.ndarray, queue_goals: np.ndarray | None,
                       path: str | Path, title: str) -> None:
    """Figure 7: log visit counts, true boundary (10% least visited) hatched in outline,
    the queue's states (estimated boundary) as dots."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.6, 5))
    shown = np.where(reachable, np.log10(counts + 1.0), np.nan)
    image = ax.imshow(shown, cmap="viridis", origin="upper")
    fig.colorbar(image, ax=ax, label="log10(visits + 1)")
    boundary = true_boundary(counts, reachable)
    ys, xs = np.nonzero(boundary)
    ax.scatter(xs, ys, marker="s", s=60, facecolors="none", edgecolors="red", linewidths=1.2,
               label="true boundary (10% least visited)")
    if queue_goals is not None and len(queue_goals):
        ax.scatter(queue_goals[:, 0], queue_goals[:, 1], marker="o", s=12, color="white", edgecolors="black",
                   linewidths=0.5, label="estimated boundary (queue)")
    ax.set_title(title, fontsize=10)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.02), fontsize=8, ncol=1, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
