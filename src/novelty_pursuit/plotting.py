"""Figures written as PNG beside their CSV."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values (shorter at the start)."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return values
    sums = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, values.size + 1)
    lo = np.maximum(0, idx - window)
    return (sums[idx] - sums[lo]) / (idx - lo)


def plot_learning_curve(metrics: dict[str, list[float]], path: Path, title: str, window: int = 20) -> None:
    """Episode return against environment steps: each episode, and a moving average."""
    steps = np.asarray(metrics["step"])
    returns = np.asarray(metrics["episode_return"])
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    ax.scatter(steps, returns, s=3, alpha=0.25, color="tab:blue", label="episode")
    if returns.size:
        ax.plot(steps, moving_average(returns, window), color="tab:blue", label=f"mean of last {window}")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
