"""Figures written as PNG beside their CSV."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from novelty_pursuit.run.run_dir import save_png, write_atomically  # noqa: E402


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values (shorter at the start)."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return values
    sums = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, values.size + 1)
    lo = np.maximum(0, idx - window)
    return (sums[idx] - sums[lo]) / (idx - lo)


def _save_return_axes(fig, ax, ylabel: str, title: str, legend_loc: str, path,
                      return_range: tuple[float, float] | None = (-1.0, 1.0)) -> None:
    """Returns lie in [-1, 1] on every maze (the four-sphere task's in [-1, 4]; Mario's have
    no fixed range: ``None`` scales to the data); label, save and close."""
    ax.set_xlabel("environment steps")
    ax.set_ylabel(ylabel)
    if return_range is not None:
        ax.set_ylim(return_range[0] - 0.05, return_range[1] + 0.05)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc=legend_loc, fontsize=8)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)


def plot_learning_curve(rows: list[dict], path: Path, title: str, window: int = 20) -> None:
    """A run's returns against environment steps: its training episodes (per policy, with a
    moving average) and the evaluations of the reported policy."""
    from novelty_pursuit.run.run_dir import evaluation_curve

    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    policies = sorted({r["policy"] for r in rows if r["phase"] == "train"})
    for colour, policy in zip(("tab:blue", "tab:orange", "tab:green"), policies):
        steps = np.array([r["step"] for r in rows if r["phase"] == "train" and r["policy"] == policy])
        returns = np.array([r["episode_return"] for r in rows if r["phase"] == "train" and r["policy"] == policy])
        ax.scatter(steps, returns, s=3, alpha=0.2, color=colour)
        ax.plot(steps, moving_average(returns, window), color=colour, label=f"{policy} training (last {window})")
    eval_steps, eval_means = evaluation_curve(rows)
    if eval_steps.size:
        ax.plot(eval_steps, eval_means, "o-", color="black", ms=3, label="evaluation (mean)")
    _save_return_axes(fig, ax, "episode return", title, "lower right", path)


def run_label(config: dict, group_by: str) -> str:
    """A run's group: its method, or for ``goal_reward`` novelty-pursuit's goal reward."""
    from novelty_pursuit.run.run_record import read_saved
    from novelty_pursuit.run.kinds import run_kind
    from novelty_pursuit.variants import peer_label, variant_label

    if config.get("peer"):  # another library's run, of benchmarks/peers.py
        return peer_label(config["method"])
    if group_by == "goal_reward":
        return f"{config['method']} ({config['pursuit']['goal_reward']})"
    # as this version reads the run: a setting added since takes the value the run had, so a
    # 0.7.0 sphere run (no pi_g_reward: HER's) keeps its row's label
    return variant_label(read_saved(run_kind("train", config.get("env")).config, config))


def grouped_curves(run_dirs, group_by: str = "method", modes: dict[str, str] | None = None,
                   labels: dict | None = None) -> dict[str, dict]:
    """Evaluation curves of run folders grouped by label: for each group the common
    evaluation steps, the per-seed curves ``[seeds, steps]``, mean and std across seeds.
    ``modes``: label -> the evaluation mode (sampled, greedy) to draw for it; a run's own mode
    where unnamed. ``labels``: run folder -> its row, where a grid knows it (a run written
    before a setting existed can match two named rows by its config alone)."""
    import json

    from novelty_pursuit.errors import NoveltyPursuitError
    from novelty_pursuit.run.run_dir import evaluation_curve, read_metrics

    groups: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for run in dict.fromkeys(Path(r).resolve() for r in run_dirs):  # a folder named twice is one run
        for name in ("config.json", "metrics.csv"):
            if not (run / name).is_file():
                raise NoveltyPursuitError(f"{run} is not a training run folder: it has no {name}")
        try:
            config = json.loads((run / "config.json").read_text())
            if isinstance(config, dict) and config.get("method", "ddpg+her") == "ddpg+her" and config.get("pursuit") is None:
                raise NoveltyPursuitError(f"{run} is a DDPG + HER run on {config.get('env')}'s own goals: plot draws "
                                          "evaluation curves of train runs; this run's curve is its success.png")
            label = (labels or {}).get(run) or run_label(config, group_by)
            mode = (modes or {}).get(label)
            own = "greedy" if config.get("eval_greedy") else "sampled"
            phase = "eval" if mode in (None, own) else f"eval-{mode}"
            steps, means = evaluation_curve(read_metrics(run / "metrics.csv"), phase)
        except (OSError, ValueError, KeyError) as exc:
            raise NoveltyPursuitError(f"{run} holds an unreadable config.json or metrics.csv "
                                      f"({type(exc).__name__})") from None
        if not steps.size:
            raise NoveltyPursuitError(f"{run} has no evaluation rows in metrics.csv")
        groups.setdefault(label, []).append((steps, means))
    curves = {}
    for label, runs in groups.items():
        common = runs[0][0]
        for steps, _ in runs[1:]:
            common = np.intersect1d(common, steps)
        stacked = np.stack([means[np.searchsorted(steps, common)] for steps, means in runs])
        curves[label] = {"steps": common, "runs": stacked, "mean": stacked.mean(0), "std": stacked.std(0)}
    return curves


def plot_grouped_curves(curves: dict[str, dict], path: Path, title: str,
                        return_range: tuple[float, float] | None = (-1.0, 1.0)) -> None:
    """Mean evaluation return with a ± std band over seeds per group; a CSV beside it."""
    from novelty_pursuit.grids.tables import csv_cell
    from novelty_pursuit.variants import display, is_peer

    path = Path(path)
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    rows = ["group,step,mean,std,seeds"]
    for label, c in curves.items():
        ax.plot(c["steps"], c["mean"], "--" if is_peer(label) else "-",
                label=f"{display(label)} ({len(c['runs'])} seeds)")
        ax.fill_between(c["steps"], c["mean"] - c["std"], c["mean"] + c["std"], alpha=0.2)
        group = csv_cell(display(label))  # "label, mode" quoted
        rows += [f"{group},{s},{m:.6f},{d:.6f},{len(c['runs'])}" for s, m, d in zip(c["steps"], c["mean"], c["std"])]
    _save_return_axes(fig, ax, "evaluation return", title, "upper left", path, return_range)
    write_atomically(path.with_suffix(".csv"), "\n".join(rows) + "\n")


def plot_positions_over_level(level_map: np.ndarray, visits: dict[str, np.ndarray], tile: int, path: Path,
                              title: str) -> None:
    """Figures 6 and 8: per method (a row each, in ``visits``' order), the level's picture with
    the achieved-goal tiles its run visited as green circles (area growing with the log of the
    visits). ``visits[m]`` is ``[tiles_y, tiles_x]``; tile y counts up from the screen's bottom
    as Mario's y_pos does."""
    farthest = max([int(np.flatnonzero(v.sum(axis=0)).max()) + 1 for v in visits.values() if v.any()] or [1])
    width = max(min(level_map.shape[1], (farthest + 4) * tile), 256)
    picture = level_map[:, :width]
    fig_width = min(max(width / 110, 6.0), 30.0)
    row_height = fig_width * picture.shape[0] / width + 0.35
    fig, axes = plt.subplots(len(visits), 1, figsize=(fig_width, row_height * len(visits) + 0.8), squeeze=False)
    for ax, (name, counts) in zip(axes[:, 0], visits.items()):
        ax.imshow(picture, extent=(0, picture.shape[1], picture.shape[0], 0), alpha=0.75)
        ys, xs = np.nonzero(counts)
        if len(xs):
            sizes = 4.0 + 10.0 * np.log10(counts[ys, xs])
            ax.scatter(xs * tile + tile / 2, 255 - ys * tile, s=sizes, facecolors="none", edgecolors="lime",
                       linewidths=0.8)
        ax.set_xlim(0, picture.shape[1])
        ax.set_ylim(picture.shape[0], 0)
        ax.set_yticks([])
        ax.set_ylabel(name, fontsize=8, rotation=0, ha="right", va="center")
    axes[-1, 0].set_xlabel("level x (pixels)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_png(fig, path, dpi=100)
    plt.close(fig)
