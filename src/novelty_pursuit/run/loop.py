"""The one loop of every method (Algorithm 1 inside Section 4.2's scheme, A.5), for both
families of learners.

A run has an *explorer*, the side whose behaviour is the method's own (uniform random actions;
ACER or DDPG, with or without the RND bonus; novelty-pursuit's goal pursuit by pi_g), and, for
novelty-pursuit, the *exploitation policy* pi_e. Their turns alternate, so that pi_e
interacts for half the samples (A.5). pi_e learns off-policy from pi_g's turns as well, with
the environment's rewards (Section 4.3); the explorer's novelty estimator, its queue and pi_g
learn from pi_g's own turns alone, on every env (Section 4.1 and Algorithm 1 put pi_g's states
in the queue). The loop also
evaluates the reported policy (pi_e, or the explorer's own learner), counts the achieved goals
visited, writes metrics and checkpoints. An exploration run (``explore``) is the explorer
alone, on a schedule without evaluations.

The two families plug in as ``Side``s: ACER on the discrete tasks (a turn is one rollout of T
steps in N envs: ``exploration.Explorer``, ``exploitation.ExploitationSide``) and DDPG on the goal
envs (a turn is one whole episode in every env, baselines' cycle:
``goal_exploration.GoalPursuitExplorer``, ``exploitation.RewardLearnerSide``).
"""

from __future__ import annotations

import math
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.run.collect import Episode


class Side(Protocol):
    """One policy's share of a run's interactions."""

    name: str  # its label in metrics.csv: "pi_g", "pi_e", or the method's name

    def collect(self) -> tuple[Any, list[Episode]]:
        """One turn's experience (a rollout, or a cycle of whole episodes) and the episodes
        that ended in it."""

    def learn(self, batch, progress: float) -> None:
        """Learn from its own turn; ``progress`` is the share of the budget spent."""

    def learn_from_other(self, batch, progress: float) -> None:
        """Learn from the other side's turn."""

    def goal_outcomes(self) -> list | None:
        """How each episode's goal pursuit ended since the last call (pi_g), else None."""


@dataclass
class Schedule:
    """When a run stops, evaluates and checkpoints, in environment steps of the whole run."""

    steps: int
    eval_interval: int | None = None  # None: no evaluations (explore)
    eval_episodes: int = 0
    final_eval_episodes: int = 0
    checkpoint_interval: int | None = None  # None: no step checkpoints
    stats_every: int = 1  # iterations between TensorBoard rows of the learners' statistics


@dataclass
class Outputs:
    """What a run with an ``--out`` folder writes as it goes."""

    writer: Any  # run_dir.MetricsWriter
    checkpoint: Callable[[], None]  # a step checkpoint of the networks
    save_state: Callable[[], None] | None  # the resume point; None where the run cannot resume
    learners: dict[str, Any]  # TensorBoard tag -> learner whose ``last_stats`` it logs


class RunCounters:
    """The part of a run's state that the loop advances (pickled with the rest for --resume)."""

    def __init__(self, schedule: Schedule, visits: np.ndarray | None = None):
        self.episodes: list[Episode] = []  # the reported policy's training episodes
        self.evaluations: list = []
        self.recent: deque = deque(maxlen=20)
        self.iteration = 0
        self.next_eval = 0
        self.next_checkpoint = schedule.checkpoint_interval
        self.metrics_bytes = 0  # metrics.csv's length at the checkpoint; rows after it are redone
        self.visits = visits  # the achieved goals of every env step, all policies
        self.ready = None  # with overlap: the next turn, collected while this one was learnt
        self.ahead = 0  # its environment steps, not yet the run's


class RunState(RunCounters):
    """A run's state as the one run driver (``driver.py``) runs it, on any env with any learner:
    built by its kind's run state (``acer_training``, ``goal_env_training``, ``her_training``,
    ``exploration``, ``goal_exploration``) from ``config`` and pickled whole into
    ``checkpoints/resume.pt`` for ``--resume``."""

    resumable = True  # False: the env's state cannot be saved, so no resume point is written
    overlap = False  # the next turn collected while this one is learnt (run_turns)
    wall_time = 0.0  # seconds the run had taken at its last resume point
    final_file = "checkpoints/final.pt"  # the finished run's networks
    config: Any  # the run's settings, as it resolved them
    schedule: Schedule
    count_visits: Callable | None = None  # the loop's visit counter, where the run counts visits
    learners: dict[str, Any] = {}  # TensorBoard tag -> learner whose statistics it logs

    @staticmethod
    def checked(config):
        """The config as the run takes it, checked (bad settings raise before anything is written)."""
        config.validate()
        return config

    @staticmethod
    def check_resumable(config) -> None:
        """Refuse, in one line, to resume a run of ``config`` that keeps no resume point."""

    def total_steps(self) -> int:
        raise NotImplementedError

    def sides(self) -> tuple[Side, Side | None]:
        """The explorer and, for novelty-pursuit, pi_e."""
        raise NotImplementedError

    def evaluate(self, episodes: int):
        """An evaluation of the reported policy (``measure.Evaluation``)."""
        raise NotImplementedError

    def open_outputs(self, out, config, resume: bool):
        """What the run writes as it starts; the metrics writer (None: it writes its own)."""
        from novelty_pursuit.run.run_dir import open_run_outputs

        return open_run_outputs(out, config.to_dict(), (self.metrics_bytes, self.total_steps()) if resume else None)

    def step_checkpoint(self, out, name: str) -> None:
        """A checkpoint of the networks at a step (a family without them writes none)."""

    def postfix(self) -> dict:
        return {}

    def after_training(self, writer) -> None:
        """What a finished run measures after its last evaluation."""

    def close(self) -> None:
        raise NotImplementedError

    def result(self, config, out, resumed_at: int, wall_time: float):
        """The run's ``measure.TrainResult``."""
        raise NotImplementedError

    def finish(self, config, out, result) -> None:
        """A finished run's last files (its final checkpoint, figures)."""

    def summary(self, result) -> dict:
        """What ``summary.json`` holds of the run's result."""
        return result.summary()


def run_turns(state: RunCounters, total_steps: Callable[[], int], explorer: Side, pi_e: Side | None,
              schedule: Schedule, evaluate: Callable[[int], Any] | None = None,
              count_visits: Callable[[np.ndarray, Any], None] | None = None, outputs: Outputs | None = None,
              bar=None, postfix: Callable[[], dict] | None = None, overlap: bool = False) -> None:
    """Run turns until ``schedule.steps`` environment steps, then the final evaluation.

    ``evaluate(episodes)`` evaluates the reported policy (an object with ``step``, ``mean``,
    ``returns`` and ``lengths``); ``count_visits(visits, batch)`` adds a turn's achieved goals
    to ``state.visits``; ``postfix()`` adds the caller's numbers to the progress bar.

    ``overlap``: the next turn is collected in a worker thread while this one is learnt from
    (``TrainConfig.overlap``), by the next side's ``frozen_collect``: its policy as it is when
    the learning starts, so that which data a turn holds never depends on timing. It is kept in
    ``state.ready`` until its turn (with a resume point, too), and ``total_steps()`` must not
    count it before then (``state.ahead``: its steps)."""
    reported = pi_e if pi_e is not None else explorer
    pool = None
    if overlap:  # the collecting thread computes with the run's torch threads (per thread under OpenMP)
        import torch

        pool = ThreadPoolExecutor(1, thread_name_prefix="collect", initializer=torch.set_num_threads,
                                  initargs=(torch.get_num_threads(),))

    def evaluate_now(episodes: int) -> None:
        evaluation = evaluate(episodes)
        state.evaluations.append(evaluation)
        if outputs is not None:
            outputs.writer.evaluation(evaluation.step, evaluation.returns, evaluation.lengths, reported.name,
                                      successes=evaluation.successes or None)
            if getattr(evaluation, "alternate", None):  # the other mode, where the policy has one
                outputs.writer.evaluation(evaluation.step, evaluation.alternate, evaluation.alternate_lengths,
                                          reported.name, "eval-sampled" if evaluation.greedy else "eval-greedy",
                                          evaluation.alternate_successes or None)

    try:
        while total_steps() < schedule.steps:
            if evaluate is not None and total_steps() >= state.next_eval:
                evaluate_now(schedule.eval_episodes)
                state.next_eval += schedule.eval_interval
            # pi_g's turn and pi_e's turn alternate (A.5: half of the interactions each)
            own_turn = pi_e is not None and state.iteration % 2 == 1
            acting, other = (pi_e, explorer) if own_turn else (explorer, pi_e)
            if state.ready is not None:  # collected while the last turn was learnt
                (batch, finished), state.ready, state.ahead = state.ready, None, 0
            else:
                batch, finished = acting.collect()
            progress = total_steps() / schedule.steps
            following = None
            if pool is not None and total_steps() < schedule.steps:
                after = pi_e if pi_e is not None and (state.iteration + 1) % 2 == 1 else explorer
                following = pool.submit(_timed, after.frozen_collect(), total_steps)
            acting.learn(batch, progress)
            if other is not None:
                other.learn_from_other(batch, progress)
            check_finite(getattr(state, "learners", {}), total_steps())
            if following is not None:
                next_batch, next_finished, state.ahead = following.result()
                state.ready = (next_batch, next_finished)
            state.iteration += 1
            if count_visits is not None and state.visits is not None:
                count_visits(state.visits, batch)
            if acting is reported:
                state.episodes.extend(finished)
                state.recent.extend(e.episode_return for e in finished)
            if bar is not None:
                bar.update(total_steps() - bar.n)
                shown = {"recent_return": f"{np.mean(state.recent):+.3f}"} if state.recent else {}
                if state.evaluations:
                    shown["eval_return"] = f"{state.evaluations[-1].mean:+.2f}"
                bar.set_postfix({**shown, **(postfix() if postfix else {})}, refresh=False)
            outcomes = explorer.goal_outcomes() if not own_turn else None
            if outputs is not None:
                for k, e in enumerate(finished):
                    # with two sides, an episode's step is the run's at the end of its turn
                    outputs.writer.episode(total_steps() if pi_e is not None else e.step, e.episode_return,
                                           e.episode_length, acting.name, outcomes[k] if outcomes else None)
                if state.iteration % schedule.stats_every == 0:
                    for tag, learner in outputs.learners.items():
                        outputs.writer.scalars(total_steps(), learner.last_stats, tag)
                if schedule.checkpoint_interval is not None and total_steps() >= state.next_checkpoint:
                    outputs.checkpoint()
                    state.next_checkpoint += schedule.checkpoint_interval
                    outputs.writer.flush()
                    state.metrics_bytes = outputs.writer.tell()
                    if outputs.save_state is not None:
                        outputs.save_state()
        if evaluate is not None:
            evaluate_now(schedule.final_eval_episodes)
    finally:
        if pool is not None:  # after an interruption too: the collection in flight ends first
            pool.shutdown(cancel_futures=True)


def check_finite(learners: dict, step: int) -> None:
    """Stop a run whose learning diverged (a learning rate far too large, say): a loss that is no
    longer finite would otherwise go on, as NaN weights, to a finished run that learnt nothing.
    The run stops before its next resume point, so its last one is kept."""
    for tag, learner in learners.items():
        for name, value in (getattr(learner, "last_stats", None) or {}).items():
            if "loss" in name and not math.isfinite(value):
                raise NoveltyPursuitError(f"the run diverged at step {step:,}: {tag}'s {name} is {value} (a learning "
                                          "rate or scale too large?); it stops there, its last resume point kept")


def _timed(collect: Callable[[], tuple], total_steps: Callable[[], int]) -> tuple:
    """``collect()``'s batch and finished episodes, and the environment steps it took."""
    before = total_steps()
    batch, finished = collect()
    return batch, finished, total_steps() - before
