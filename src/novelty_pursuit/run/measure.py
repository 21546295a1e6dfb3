"""What a run measures, on any env: Section 5.1's entropy of the visited achieved goals and
Figure 7's heatmap of true visit counts with the true and estimated exploration boundary (an
exploration run's ``ExplorationResult``); the reported policy's evaluations, each episode's
return and success as its env defines success, with the confidence interval reported beside
the final return (a training run's ``TrainResult``)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from novelty_pursuit.run.run_dir import save_png, write_atomically


def visit_counter(space, achieved):
    """The loop's visit counter on an env of goal space ``space`` (the env adapter's): a turn's
    achieved goals ``achieved(batch)`` ``[B, g]``, counted where ``space.visit_index`` puts them
    (a cell ``[y, x]``, a voxel)."""
    def count(visits: np.ndarray, batch: dict) -> None:
        np.add.at(visits, space.visit_index(achieved(batch)), 1)
    return count


def write_visits_csv(path: Path, visits: np.ndarray, cells: np.ndarray, grid: bool = True) -> None:
    """``visits.csv``, one schema for every run: a row per place where ``cells`` (bool, the
    shape of ``visits``) holds, its coordinates x, y (and z, ... on a goal env's voxels) and its
    visits. A grid's counts are ``[y, x]`` (``grid``); a goal env's voxels are indexed in the goal's
    axis order."""
    index = np.argwhere(cells)
    coordinates = index[:, ::-1] if grid else index
    axes = "xyzw"[:coordinates.shape[1]] if coordinates.shape[1] <= 4 else [f"v{i}" for i in range(index.shape[1])]
    rows = [",".join([*axes, "visits"])]
    rows += [",".join(str(int(v)) for v in c) + f",{visits[tuple(i)]}" for c, i in zip(coordinates, index)]
    write_atomically(path, "\n".join(rows) + "\n")


def read_visits_csv(path: Path) -> np.ndarray:
    """The rows of a ``visits.csv``, ``[cells, 3]`` integers (x, y, visits)."""
    rows = Path(path).read_text().splitlines()[1:]
    return np.array([[int(v) for v in row.split(",")] for row in rows], np.int64).reshape(-1, 3)


def visit_entropy(counts: np.ndarray) -> float:
    """Entropy in nats of the distribution the counts define (cells never visited add 0)."""
    counts = np.asarray(counts, np.float64).ravel()
    total = counts.sum()
    if total <= 0:
        return 0.0
    p = counts[counts > 0] / total
    return float(-(p * np.log(p)).sum()) + 0.0  # + 0.0: one visited cell gives 0, not -0


def bootstrap_interval(values, level: float = 0.95, resamples: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """A percentile bootstrap confidence interval for the mean of ``values`` (returns are
    bounded and often two-valued, exit or not, so no normal approximation); seeded, so the
    same values give the same interval."""
    values = np.asarray(values, np.float64)
    if values.size < 2:
        return float(values.mean()), float(values.mean())
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, values.size, size=(resamples, values.size))].mean(axis=1)
    low, high = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    return float(low), float(high)


def max_entropy(reachable_cells: int) -> float:
    return math.log(reachable_cells)


def true_boundary(counts: np.ndarray, reachable: np.ndarray, fraction: float = 0.10) -> np.ndarray:
    """The paper's true exploration boundary (A.2, Figure 7): the ``fraction`` of visited
    cells with the fewest visits, a bool mask like ``counts``. Counted among the visited
    cells, since the queue can only hold states that were seen. Ties at the threshold are
    all included."""
    visited = reachable & (counts > 0)
    values = counts[visited]
    if values.size == 0:
        return visited
    k = max(1, int(round(fraction * values.size)))
    threshold = np.sort(values)[k - 1]
    return visited & (counts <= threshold)


def _ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 0..n-1, ties given their mean rank (as Spearman's coefficient needs)."""
    order = np.argsort(x, kind="stable")
    ranks = np.empty(len(x))
    ranks[order] = np.arange(len(x))
    for value in np.unique(x):
        tied = x == value
        ranks[tied] = ranks[tied].mean()
    return ranks


def boundary_agreement(counts: np.ndarray, reachable: np.ndarray, queue_goals: np.ndarray | None,
                       queue_errors: np.ndarray | None, cell_novelty: np.ndarray | None,
                       fraction: float = 0.10) -> dict:
    """How well the queue approximates the true boundary (A.2's claim), in three numbers:

    - ``top_k_in_boundary``: of the queue's k most novel cells, k the size of the true
      boundary, the share inside it;
    - ``queued_in_most_visited``: queued cells among the ``fraction`` most visited cells;
    - ``rank_correlation``: Spearman's coefficient over visited cells between the novelty
      estimate of a cell (``cell_novelty``) and its visit count; -1 is a perfect inverse
      ranking, what a count-like estimator should give.
    """
    out = {"top_k_in_boundary": math.nan, "queued_in_most_visited": None, "rank_correlation": math.nan,
           "boundary_size": 0}
    visited = reachable & (counts > 0)
    boundary = true_boundary(counts, reachable, fraction)
    k = max(1, int(round(fraction * visited.sum())))
    out["boundary_size"] = k
    if queue_goals is not None and len(queue_goals):
        top = queue_goals[np.argsort(-np.asarray(queue_errors), kind="stable")[:k]]
        out["top_k_in_boundary"] = float(np.mean(boundary[top[:, 1], top[:, 0]]))
        busiest = visited & (counts >= np.sort(counts[visited])[::-1][k - 1])
        out["queued_in_most_visited"] = int(busiest[queue_goals[:, 1], queue_goals[:, 0]].sum())
    if cell_novelty is not None:
        known = visited & np.isfinite(cell_novelty)
        if known.sum() > 2:
            a, b = _ranks(cell_novelty[known]), _ranks(counts[known].astype(np.float64))
            out["rank_correlation"] = float(np.corrcoef(a, b)[0, 1])
    return out


QUEUE_GOALS = "estimated boundary (queue)"  # the dots' legend where they are the queue's states


def plot_visit_heatmap(counts: np.ndarray, reachable: np.ndarray, queue_goals: np.ndarray | None,
                       path: str | Path, title: str, goals_label: str = QUEUE_GOALS) -> None:
    """Figure 7: log visit counts, true boundary (10% least visited) in outline,
    the queue's states (estimated boundary) as dots, or what ``goals_label`` names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines = title.count("\n") + 1
    fig, ax = plt.subplots(figsize=(5.6, 4.8 + 0.2 * lines))
    shown = np.where(reachable, np.log10(counts + 1.0), np.nan)
    image = ax.imshow(shown, cmap="viridis", origin="upper")
    fig.colorbar(image, ax=ax, label="log10(visits + 1)")
    boundary = true_boundary(counts, reachable)
    ys, xs = np.nonzero(boundary)
    ax.scatter(xs, ys, marker="s", s=60, facecolors="none", edgecolors="red", linewidths=1.2,
               label="true boundary (10% least visited)")
    if queue_goals is not None and len(queue_goals):
        ax.scatter(queue_goals[:, 0], queue_goals[:, 1], marker="o", s=12, color="white", edgecolors="black",
                   linewidths=0.5, label=goals_label)
    ax.set_title(title, fontsize=8 if lines > 1 else 10)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.02), fontsize=8, ncol=1, frameon=False)
    fig.tight_layout()
    save_png(fig, path, dpi=120)
    plt.close(fig)


@dataclass
class ExplorationResult:
    """One exploration run's measurement (Section 5.1), on any env: the visit counts of the
    achieved goals its exploring policy visited, over a grid's cells ``[height, width]``
    (``reachable``: its floor) or over a goal space's voxels (``goal_space``: its bounds and
    eps, ``GoalSpace.describe``), with pi_g's goal attempts and successes and the queue at the
    end (the estimated boundary)."""

    config: Any  # ExploreConfig
    visits: np.ndarray
    goal_attempts: int
    goal_successes: int
    wall_time: float
    queue_goals: np.ndarray | None = None  # the queue's achieved goals at the end
    reachable: np.ndarray | None = None  # a grid's floor, bool [height, width]
    queue_errors: np.ndarray | None = None  # their novelty, aligned with queue_goals (a grid)
    cell_novelty: np.ndarray | None = None  # [height, width] the estimator's novelty of each cell at the end
    goal_space: dict | None = None

    @property
    def entropy(self) -> float:
        return visit_entropy(self.visits)

    @property
    def max_entropy(self) -> float:
        """ln of the reachable cells, or of the goal space's voxels."""
        return max_entropy(int(self.reachable.sum())) if self.reachable is not None else math.log(self.visits.size)

    @property
    def label(self) -> str:
        """The run's row: its method, or the named variant it runs."""
        from novelty_pursuit.variants import variant_label

        return variant_label(self.config.to_dict())

    @property
    def goals_shown(self) -> str:
        """What ``queue_goals`` hold: the queue's states, or with MEGA's selection (no queue) its
        latest draws."""
        if self.config.pursuit.goal_selection == "min-density":
            from novelty_pursuit.pursuit.goal_selection import SHOWN

            return f"the last {SHOWN} goals drawn (min-density)"
        return QUEUE_GOALS

    @property
    def boundary(self) -> dict:
        """Figure 7's numbers: how well the queue approximates the true boundary (a grid)."""
        return boundary_agreement(self.visits, self.reachable, self.queue_goals, self.queue_errors,
                                  self.cell_novelty)

    def summary(self) -> dict:
        c = self.config
        head = {"env": c.env, "method": c.method, "seed": c.seed, "steps": int(self.visits.sum()),
                "entropy": self.entropy, "max_entropy": self.max_entropy}
        goals = {"goal_attempts": self.goal_attempts, "goal_successes": self.goal_successes}
        if self.reachable is None:  # voxels of a goal space
            return {**head, "visited_voxels": int((self.visits > 0).sum()), "voxels": int(self.visits.size),
                    "bins": list(self.visits.shape), "bin_size": c.bin_size, "goal_space": self.goal_space, **goals,
                    "wall_time_s": round(self.wall_time, 2)}
        return {**head, "visited_cells": int((self.visits > 0).sum()), "reachable_cells": int(self.reachable.sum()),
                **goals, "max_episode_steps": c.max_episode_steps, "wall_time_s": round(self.wall_time, 2),
                "boundary": self.boundary}


EVAL_MODES = ("sampled", "greedy")


def read_result(run_dir: Path) -> dict:
    """A finished run's ``summary.json``; OSError if it has none."""
    return json.loads((Path(run_dir) / "summary.json").read_text())


@dataclass
class Evaluation:
    """One evaluation of the reported policy: ``returns`` and ``successes`` (each episode's,
    as its env defines success: a maze's exit, Mario's flag, a sphere caught, a desired goal
    reached) in the run's own mode (sampled from pi, or ``greedy``: argmax, or DDPG's
    deterministic actor) and, where the policy has two modes, ``alternate`` in the other one,
    on the same episodes' seeds. ``spheres`` and ``starts``: the four-sphere task's catches
    and each episode's gripper start."""

    step: int
    returns: list[float]
    lengths: list[int] = field(default_factory=list)
    greedy: bool = False
    alternate: list[float] = field(default_factory=list)
    alternate_lengths: list[int] = field(default_factory=list)
    successes: list[bool] = field(default_factory=list)
    alternate_successes: list[bool] = field(default_factory=list)
    spheres: list[int] = field(default_factory=list)
    starts: list[list[float]] = field(default_factory=list)

    def _by_mode(self, own_values: list, other_values: list) -> dict[str, list]:
        own, other = ("greedy", "sampled") if self.greedy else ("sampled", "greedy")
        return {own: own_values, **({other: other_values} if self.alternate else {})}

    @property
    def by_mode(self) -> dict[str, list[float]]:
        """Returns per evaluation mode: ``sampled``, ``greedy`` (those evaluated)."""
        return self._by_mode(self.returns, self.alternate)

    @property
    def successes_by_mode(self) -> dict[str, list[bool]]:
        return self._by_mode(self.successes, self.alternate_successes)

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns))

    @property
    def interval(self) -> tuple[float, float]:
        """95% bootstrap confidence interval of the mean return."""
        return bootstrap_interval(self.returns)

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.successes))


@dataclass
class TrainResult:
    """One training run's result, on any env and learner: the reported policy's evaluations
    (pi_e for novelty-pursuit, Section 5.3) and training episodes, the learners at the end,
    the achieved goals visited (a grid's cells), pi_g's goal attempts and successes, and, for
    DDPG + HER, its epochs' test success (``curve``)."""

    config: Any  # TrainConfig
    evaluations: list[Evaluation]
    steps: int
    out_dir: Path | None = None
    episodes: list = field(default_factory=list)  # buffers.Episode: the reported policy's training episodes
    agents: dict = field(default_factory=dict)  # "reported" and, for novelty-pursuit, "pi_g"
    steps_by_policy: dict[str, int] = field(default_factory=dict)
    resumed_at: int = 0  # the step a resumed run continued from (0: it ran from the start)
    visits: np.ndarray | None = None  # [height, width] achieved-goal cells of every env step, all policies
    goal_attempts: int = 0
    goal_successes: int = 0
    wall_time: float = 0.0  # seconds, the run's earlier sessions included
    perturbed: Evaluation | None = None  # the sphere task's final evaluation from perturbed starts
    curve: list[dict] = field(default_factory=list)  # DDPG + HER: one row per epoch (her_training.py)

    def farthest_cell(self) -> int:
        """The largest x of a visited cell (Mario: how far right the run got, in 16-pixel tiles)."""
        return int(np.flatnonzero(self.visits.sum(axis=0)).max()) if self.visits is not None and self.visits.any() \
            else 0

    def final_return(self, last: int = 20) -> float:
        """Mean return of the reported policy's last ``last`` training episodes."""
        tail = [e.episode_return for e in self.episodes[-last:]]
        return float(np.mean(tail)) if tail else math.nan

    def steps_to_success(self, level: float = 0.95) -> int | None:
        """The first test of DDPG + HER at which the success rate reached ``level``."""
        return next((row["env_steps"] for row in self.curve if row["test_success"] >= level), None)

    def summary(self) -> dict:
        """``summary.json``: the final evaluation (per mode where the policy has two), the share of
        its episodes that succeeded as the env defines success, whether the reported policy ever
        succeeded in an evaluation (``ever_succeeded``), and what the run's env and method add."""
        c, final = self.config, self.evaluations[-1]
        s = {"method": c.method, "seed": c.seed, "steps": self.steps, "final_return": final.mean,
             "final_return_ci": list(final.interval), "final_episodes": len(final.returns),
             "final_success_rate": final.success_rate,
             "ever_succeeded": any(e.success_rate > 0 for e in self.evaluations)}
        if final.alternate:
            for mode, successes in final.successes_by_mode.items():
                s[f"final_return_{mode}"] = float(np.mean(final.by_mode[mode]))
                s[f"final_success_rate_{mode}"] = float(np.mean(successes))
        if self.visits is not None:
            s.update(farthest_cell_x=self.farthest_cell(), visited_cells=int((self.visits > 0).sum()))
        if final.spheres:
            s["final_spheres"] = float(np.mean(final.spheres))
        if self.perturbed is not None:
            p = self.perturbed
            s.update(final_return_perturbed=p.mean, final_return_perturbed_ci=list(p.interval),
                     final_spheres_perturbed=float(np.mean(p.spheres)), start_jitter=c.task.eval_start_jitter)
        if self.curve:
            s.update(env=c.env, final_test_success=self.curve[-1]["test_success"],
                     steps_to_95=self.steps_to_success(0.95), curve=self.curve)
        return {**s, "goal_attempts": self.goal_attempts, "goal_successes": self.goal_successes,
                "wall_time_s": round(self.wall_time, 2)}
