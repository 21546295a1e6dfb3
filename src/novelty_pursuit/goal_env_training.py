"""Figure 4's methods on a continuous env without a goal of its own (the four-sphere FetchReach,
A.3): the exploitation policy pi_e is DDPG on the env's rewards (A.5), and the methods differ
in what collects its experience.

- ``vanilla``: pi_e collects everything, with DDPG's Gaussian action noise (Section 5.3), the
  exploration pi_e has in every method (``pi_e_random_eps`` adds baselines' random actions);
- ``bonus``: the same, its rewards r + the exploration bonus of ``bonus.py`` (RND on the next
  observation, normalised and clipped; A.5: beta = 0.01);
- ``novelty-pursuit``: cycles alternate between pi_e and the goal-conditioned pi_g (DDPG + HER,
  goals from the queue of novel achieved goals, random actions past the boundary), so pi_e
  interacts for half the samples and learns off-policy from all of them (Section 4.2).

The methods are parts run by the one loop of every method (``loop.py``): vanilla's and bonus's
explorer is pi_e itself (``RewardLearnerSide``), novelty-pursuit's is the goal pursuit of
``goal_exploration.GoalPursuitExplorer`` with pi_e as the other side. A turn is a cycle (one
episode in each of ``num_envs`` envs) and ends with pi_e's ``n_batches`` updates (and pi_g's);
reported returns are pi_e's deterministic test episodes.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

import novelty_pursuit.streams as streams
from novelty_pursuit.agents import ReplayDDPG, check_value_bound
from novelty_pursuit.checkpoint import load_resume_state, save_checkpoint, save_resume_state
from novelty_pursuit.goal_config import GoalTrainConfig
from novelty_pursuit.envs.goal_env import GoalEnvAdapter
from novelty_pursuit.bonus import BONUS_CLIP, ExplorationBonus
from novelty_pursuit.exploitation import RewardLearnerSide
from novelty_pursuit.goal_exploration import GoalPursuitExplorer
from novelty_pursuit.novelty import GoalNovelty
from novelty_pursuit.goal_queue import NoveltyQueue
from novelty_pursuit.her_training import EpisodeCollector, goal_run
from novelty_pursuit.loop import Outputs, RunCounters, Schedule, run_turns
from novelty_pursuit.novelty import RND
from novelty_pursuit.train import Evaluation as _Evaluation
from novelty_pursuit.train import check_unfinished, resume_config
from novelty_pursuit.options import SEED_MAX
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.run_dir import MetricsWriter, RunLock, open_run_outputs, write_json

ARTIFACTS = ("config.json", "metrics.csv", "tensorboard", "summary.json", "final.pt", "checkpoints")


@dataclass
class Evaluation(_Evaluation):
    """The mazes' evaluation record, with the spheres each episode caught and where each
    episode's gripper started."""

    spheres: list[int] = field(default_factory=list)
    starts: list[list[float]] = field(default_factory=list)


@dataclass
class GoalTrainResult:
    config: GoalTrainConfig
    evaluations: list[Evaluation]
    wall_time: float
    goal_attempts: int = 0
    goal_successes: int = 0
    out_dir: Path | None = None
    perturbed: Evaluation | None = None  # the final evaluation from perturbed starts (the sphere task)

    def summary(self) -> dict:
        final = self.evaluations[-1]
        extra = {}
        if self.perturbed is not None:
            p = self.perturbed
            extra = {"final_return_perturbed": p.mean, "final_return_perturbed_ci": list(p.interval),
                     "final_spheres_perturbed": float(np.mean(p.spheres)),
                     "start_jitter": self.config.eval_start_jitter}
        return {**extra, "method": self.config.method, "seed": self.config.seed, "steps": final.step,
                "final_return": final.mean, "final_return_ci": list(final.interval),
                "final_episodes": len(final.returns), "final_spheres": float(np.mean(final.spheres)),
                "final_exit_rate": float(np.mean([s > 0 for s in final.spheres])),
                "reached_exit": any(max(e.spheres) > 0 for e in self.evaluations),
                "goal_attempts": self.goal_attempts, "goal_successes": self.goal_successes,
                "wall_time_s": round(self.wall_time, 2)}


def train_goal_env(config: GoalTrainConfig, out_dir: str | Path | None = None, force: bool = False,
                   progress: bool = True, resume: bool = False) -> GoalTrainResult:
    """Train ``config.method`` on a goal env; with ``out_dir``, write ``config.json``,
    ``metrics.csv``, ``tensorboard/``, ``checkpoints/resume.pt`` every
    ``checkpoint_interval`` steps (gone once the run has finished), ``summary.json`` and
    ``final.pt``. ``resume``: continue the interrupted run in ``out_dir`` from its resume
    point (``config`` must be its settings); it ends as the uninterrupted run would have."""
    config.validate()
    if resume:
        return _resume(config, out_dir, progress)
    with goal_run(config.env, config.bin_size, out_dir, force, ARTIFACTS, config.make_kwargs(),
                  check=functools.partial(check_value_bound, config.ddpg)) as (adapter, out):
        return _train(config, _GoalState(config, adapter), out, progress)


def _resume(config: GoalTrainConfig, out_dir, progress: bool) -> GoalTrainResult:
    if out_dir is None:
        raise NoveltyPursuitError("--resume needs the --out folder of the run to continue")
    out = Path(out_dir)
    if resume_config(out, GoalTrainConfig).to_dict() != config.to_dict():
        raise NoveltyPursuitError(f"the settings differ from those of the run in {out}; --resume continues "
                                  "that run with its own settings")
    lock = RunLock(out)
    lock.acquire()
    try:
        check_unfinished(out, out / "final.pt", config.checkpoint_interval)
        state = load_resume_state(out / "checkpoints" / "resume.pt", _GoalState)
        torch.set_rng_state(state.torch_rng)
        try:
            return _train(config, state, out, progress, resume=True)
        finally:
            state.collector.adapter.close()
    finally:
        lock.release()


def _evaluate(collector: EpisodeCollector, pi_e: ReplayDDPG, episodes: int, step: int,
              offsets: np.ndarray | None = None) -> Evaluation:
    """pi_e's deterministic episodes; ``offsets`` ``[episodes, 3]``: each episode's start moved
    by its gripper offset (the perturbed starts)."""
    returns, spheres, starts = [], [], []
    n = len(collector.envs)
    for start in range(0, episodes, n):
        options = None if offsets is None else \
            [{"gripper_offset": offsets[k]} if k < len(offsets) else None for k in range(start, start + n)]
        batch = collector.collect(lambda o, ag, g: pi_e.act(o, np.zeros((len(o), 0)), explore=False), options)
        returns += batch["returns"].tolist()
        spheres += batch["spheres"].tolist()
        starts += batch["achieved"][:, 0].tolist()
    return Evaluation(step, returns[:episodes], [collector.adapter.horizon] * len(returns[:episodes]),
                      spheres=spheres[:episodes], starts=starts[:episodes])


class _GoalState(RunCounters):
    """Everything a goal-env run changes (learners, replays, RND, queue, envs, random streams,
    counters): pickled whole into ``checkpoints/resume.pt`` between turns, when every env's
    episode has ended, so that ``--resume`` continues exactly where it was."""

    def __init__(self, config: GoalTrainConfig, adapter: GoalEnvAdapter):
        torch.manual_seed(config.seed)
        rng = {name: streams.rng(config.seed, entry) for name, entry in streams.GOAL_TRAIN.items()}
        cfg, p, T, method = config.ddpg, config.pursuit, adapter.horizon, config.method
        gamma = cfg.discount(T)
        env_range = adapter.task_reward_range
        reward_range = (env_range[0], env_range[1] + (p.bonus_coef * BONUS_CLIP if method == "bonus" else 0.0))
        # pi_e reads the observation alone: the task has no goal of its own
        pi_e_cfg = config.pi_e_ddpg()
        self.pi_e = ReplayDDPG.for_env(adapter, pi_e_cfg, gamma, reward_range, rng["pi_e act"], rng["pi_e replay"],
                                       goal_conditioned=False, device=config.device,
                                       bound_slack=(reward_range[1] - env_range[1]) / (1.0 - gamma))
        # value_bound and n_step are of the env's return, which pi_e, vanilla and bonus learn;
        # pi_g's critic learns its goal reward, relabelled by HER
        cfg = cfg.for_goal_reward()
        pursue = method == "novelty-pursuit"
        w = p.env_reward_weight
        pi_g_range = (adapter.reward_range[0] + w * min(env_range[0], 0.0),
                      adapter.reward_range[1] + w * env_range[1])
        pi_g = ReplayDDPG.for_env(adapter, cfg, gamma, pi_g_range, rng["pi_g act"], rng["pi_g replay"],
                                  env_reward_weight=w, device=config.device) if pursue else None
        if pursue or (method == "bonus" and p.bonus_inputs == "achieved-goal"):
            rnd = GoalNovelty(config.seed, p.rnd_learning_rate, adapter.goal_space, p.rnd_inputs, config.device)
        elif method == "bonus":  # the paper's bonus: RND on the observation (bonus.py)
            rnd = RND(config.seed, p.rnd_learning_rate, inputs="observation", goal_dim=adapter.obs_dim,
                      device=config.device)
        else:
            rnd = None
        self.collector = EpisodeCollector(adapter, cfg.num_envs, config.seed)  # pi_e and pi_g share the envs
        self.tester = EpisodeCollector(adapter, cfg.num_envs, config.seed + SEED_MAX // 2)
        if pursue:
            self.explorer = GoalPursuitExplorer(self.collector, adapter, rnd,
                                                NoveltyQueue(p.queue_size, p.temperature), pi_g,
                                                rng["pi_g act"], rng["goals"], "pi_g", config.pi_g_reads_pi_e,
                                                self.pi_e, config.pi_e_leads, rng["pi_e leads"])
            self.pi_e_side = RewardLearnerSide(self.collector, self.pi_e, "pi_e")
        else:
            bonus = ExplorationBonus(rnd, p.bonus_coef, cfg.num_envs, gamma) if method == "bonus" else None
            self.explorer = RewardLearnerSide(self.collector, self.pi_e, method, bonus, p.bonus_inputs)
            self.pi_e_side = None
        super().__init__(schedule(config))
        self.resumable = adapter.resumable
        self.wall_time = 0.0  # seconds the run had taken at its last resume point
        self.torch_rng = torch.get_rng_state()

    def total_steps(self) -> int:
        return self.collector.env_steps


def _evaluate_perturbed(config: GoalTrainConfig, state: _GoalState, writer: MetricsWriter | None) -> Evaluation | None:
    """The sphere task's second final evaluation: pi_e's deterministic episodes from starts
    moved by seeded gripper offsets, uniform in +-``eval_start_jitter`` per axis (drawn from the
    run's stream [seed, 7], in envs of their own made after training, so nothing of training or
    of the first evaluation changes). None where the env has no such start (other goal envs)."""
    adapter = state.collector.adapter
    if config.eval_start_jitter == 0 or config.env != "fetch-reach-spheres":
        return None
    rng = streams.rng(config.seed, streams.EVAL_STARTS)
    offsets = rng.uniform(-config.eval_start_jitter, config.eval_start_jitter,
                          (config.final_eval_episodes, 3))
    collector = EpisodeCollector(adapter, config.ddpg.num_envs, config.seed + SEED_MAX // 2 + 1)
    try:
        evaluation = _evaluate(collector, state.pi_e, config.final_eval_episodes, state.total_steps(), offsets)
    finally:
        collector.close()
    if writer is not None:
        writer.evaluation(evaluation.step, evaluation.returns, evaluation.lengths, "pi_e", "eval-perturbed")
    return evaluation


def schedule(config: GoalTrainConfig) -> Schedule:
    return Schedule(config.steps, config.eval_interval, config.eval_episodes, config.final_eval_episodes,
                    config.checkpoint_interval)


def _train(config: GoalTrainConfig, state: _GoalState, out: Path | None, progress: bool,
           resume: bool = False) -> GoalTrainResult:
    torch.set_num_threads(config.torch_threads)
    writer = open_run_outputs(out, config.to_dict(), (state.metrics_bytes, state.total_steps()) if resume else None)

    earlier = state.wall_time  # seconds of the run's earlier sessions

    def save_state() -> None:
        state.wall_time = earlier + time.perf_counter() - start
        save_resume_state(out / "checkpoints" / "resume.pt", state)

    outputs = Outputs(writer, lambda: None, save_state if state.resumable else None,
                      {"ddpg/pi_e": state.pi_e}) if writer is not None else None
    start = time.perf_counter()
    bar = tqdm(total=config.steps, initial=state.total_steps(), unit="step", unit_scale=True,
               disable=not progress, dynamic_ncols=True, desc=f"{config.method} {config.env}")
    finished_run, perturbed = False, None
    try:
        run_turns(state, state.total_steps, state.explorer, state.pi_e_side, schedule(config),
                  lambda episodes: _evaluate(state.tester, state.pi_e, episodes, state.total_steps()),
                  outputs=outputs, bar=bar,
                  postfix=lambda: {"spheres": f"{np.mean(state.evaluations[-1].spheres):.1f}"})
        perturbed = _evaluate_perturbed(config, state, writer)
        finished_run = True
    finally:
        bar.close()
        state.collector.close()
        state.tester.close()
        if writer is not None:
            writer.close()
    pursuit = state.pi_e_side is not None
    attempts, successes = (state.explorer.attempts, state.explorer.successes) if pursuit else (0, 0)
    result = GoalTrainResult(config, state.evaluations, earlier + time.perf_counter() - start, attempts,
                             successes, out, perturbed)
    if out is not None and finished_run:
        save_checkpoint(out / "final.pt", config.to_dict(), state.evaluations[-1].step,
                        {"kind": "goal-env-pi_e", "model": state.pi_e.state_dict()})
        (out / "checkpoints" / "resume.pt").unlink(missing_ok=True)
        write_json(out / "summary.json", result.summary())
    return result

