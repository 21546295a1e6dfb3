"""Training runs (Sections 4.3, 5.2, 5.3): a config (the paper's values as defaults) and the
loop that composes environments, an explorer (``exploration.py``) and, for novelty-pursuit,
the exploitation policy pi_e.

- ``vanilla``: ACER with entropy regularisation; ``bonus``: ACER on r + beta * RND bonus.
  The reported policy is the one that acts.
- ``novelty-pursuit``: pi_g explores (Algorithm 1) in one set of N envs while pi_e, an ACER
  policy without goal input, acts in another set of N; rollouts alternate, so exactly half
  of all environment steps are pi_e's (A.5). pi_e learns off-policy from every rollout of
  both, with environment rewards only; pi_g learns from its own with goal plus environment
  rewards. The reported policy is pi_e (Section 5.3).

Every method takes one ACER iteration of its reported policy per rollout of T x N steps
(one update on the rollout, Poisson(replay_ratio) on replay), so budgets of samples and of
policy updates are the same across methods, as the paper requires.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from novelty_pursuit.agents import ReplayACER
from novelty_pursuit.buffers import Episode, RolloutCollector, sample_categorical
from novelty_pursuit.checkpoint import save_checkpoint
from novelty_pursuit.envs import make_env, make_vector_env, resolve_maze
from novelty_pursuit.evaluate import play_episodes
from novelty_pursuit.exploration import ExploreConfig, NoveltyPursuitConfig, RunSettings, make_explorer
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.measure import bootstrap_interval
from novelty_pursuit.networks import build_model
from novelty_pursuit.plotting import plot_learning_curve
from novelty_pursuit.run_dir import MetricsWriter, prepare_out_dir, read_metrics, write_json

METHODS = ("vanilla", "bonus", "novelty-pursuit")
# The fields ACER reads from a rollout; pi_e learns from pi_g's rollouts through these only.
_ACER_KEYS = ("actions", "rewards", "behaviour_probs", "terminated", "truncated")
# Iterations between TensorBoard rows of each learner's ACER statistics (loss parts, grad norm, lr).
_STATS_EVERY = 10


@dataclass
class TrainConfig(RunSettings):
    env: str = field(default="empty-room", metadata={"help": "empty-room, four-rooms or maze:PATH"})
    method: str = field(default="vanilla", metadata={"help": ", ".join(METHODS)})
    steps: int | None = field(
        default=None, metadata={"help": "environment steps; default Table 3's (200K Empty Room, 500K Four Rooms), "
                                         "or about 1,000 episodes on a custom maze"}
    )
    seed: int = field(default=0, metadata={"help": "seed of networks, action sampling, replay and envs"})
    max_episode_steps: int | None = field(
        default=None, metadata={"help": "episode step limit; default A.3's (190 Empty Room, 500 Four Rooms), "
                                         "or a custom maze's by its size (docs/environments.md)"}
    )
    torch_threads: int = field(default=1, metadata={"help": "PyTorch CPU threads (small nets run best on 1)"})
    checkpoint_interval: int = field(default=50_000, metadata={"help": "environment steps between checkpoints"})
    eval_interval: int = field(default=10_000, metadata={"help": "environment steps between evaluations"})
    eval_episodes: int = field(default=5, metadata={"help": "episodes per periodic evaluation of the reported policy"})
    final_eval_episodes: int = field(default=20, metadata={
        "help": "episodes of the final evaluation, reported with a 95% bootstrap confidence interval"})
    eval_greedy: bool = field(default=False, metadata={
        "help": "evaluate the most probable action instead of sampling from the policy"})
    pursuit: NoveltyPursuitConfig = field(default_factory=NoveltyPursuitConfig)
    acer: ACERConfig = field(default_factory=ACERConfig)

    METHODS = METHODS
    POSITIVE = ("torch_threads", "checkpoint_interval", "eval_interval", "eval_episodes", "final_eval_episodes")

    def explore_config(self) -> ExploreConfig:
        return ExploreConfig(self.env, self.method, self.steps, self.seed, self.max_episode_steps, self.torch_threads,
                             self.pursuit, self.acer)


@dataclass
class Evaluation:
    step: int
    returns: list[float]
    lengths: list[int] = field(default_factory=list)

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns))

    @property
    def interval(self) -> tuple[float, float]:
        """95% bootstrap confidence interval of the mean return."""
        return bootstrap_interval(self.returns)

    @property
    def exit_rate(self) -> float:
        return float(np.mean([r > 0 for r in self.returns]))  # a return > 0 needs the exit's +1


@dataclass
class TrainResult:
    config: TrainConfig
    episodes: list[Episode]  # training episodes of the reported policy
    evaluations: list[Evaluation]
    steps: int
    out_dir: Path | None
    agents: dict[str, ReplayACER]  # "reported" and, for novelty-pursuit, "pi_g"
    steps_by_policy: dict[str, int]

    def final_return(self, last: int = 20) -> float:
        """Mean return of the reported policy's last ``last`` training episodes."""
        tail = [e.episode_return for e in self.episodes[-last:]]
        return float(np.mean(tail)) if tail else math.nan


class Evaluator:
    """Runs the reported policy for a few episodes in its own env, with its own random
    stream, under no_grad: training state and training random streams are untouched. The
    stream is seeded by (seed, step), so an evaluation does not depend on earlier ones."""

    def __init__(self, config: TrainConfig):
        self.env = make_env(config.env, config.max_episode_steps)
        self.greedy, self.seed = config.eval_greedy, config.seed

    def __call__(self, model: torch.nn.Module, step: int, episodes: int) -> Evaluation:
        returns, lengths = play_episodes(model, self.env, [self.seed * 1000 + k for k in range(episodes)],
                                         np.random.default_rng([self.seed, 3, step]), self.greedy)
        return Evaluation(step, returns, lengths)


def _acer_fields(rollout: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: v for k, v in rollout.items() if k in _ACER_KEYS or k.startswith(("obs/", "final_obs/"))}


def train(
    config: TrainConfig,
    out_dir: str | Path | None = None,
    force: bool = False,
    progress: bool = True,
) -> TrainResult:
    """Train ``config.method`` on ``config.env``; with ``out_dir``, write the run's files.

    ``out_dir`` gets ``config.json``, ``metrics.csv`` (step, phase, policy, episode_return,
    episode_length per finished training episode and per evaluation episode),
    ``tensorboard/``, ``checkpoints/`` and ``learning_curve.png``. Bad input raises
    :class:`NoveltyPursuitError` before anything is written.
    """
    config = config.resolved()
    out = prepare_out_dir(out_dir, force) if out_dir is not None else None
    cfg = config.acer
    torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.seed)
    act_rng = np.random.default_rng([config.seed, 1])
    replay_rng = np.random.default_rng([config.seed, 2])
    layout, _ = resolve_maze(config.env, config.max_episode_steps)

    envs = make_vector_env(config.env, cfg.num_envs, config.max_episode_steps)
    collector = RolloutCollector(envs, cfg.rollout_length, seed=config.seed)
    explorer = make_explorer(config.explore_config(), envs, layout, act_rng, replay_rng)
    pursuit = config.method == "novelty-pursuit"
    if pursuit:  # pi_e: its own envs (seeded apart from pi_g's), network, replay and streams
        exploit_envs = make_vector_env(config.env, cfg.num_envs, config.max_episode_steps)
        exploit_collector = RolloutCollector(exploit_envs, cfg.rollout_length, seed=config.seed + 10_000)
        exploit_rng = np.random.default_rng([config.seed, 4])
        pi_e = ReplayACER(build_model(envs, cfg.observe_direction), cfg, np.random.default_rng([config.seed, 5]))

        def exploit_act(obs):
            probs = pi_e.policy(obs)
            return sample_categorical(probs, exploit_rng), probs

        reported = pi_e
    else:
        reported = explorer.policy_learner
    evaluator = Evaluator(config)
    learners = {"pi_e": pi_e, "pi_g": explorer.learner} if pursuit else {config.method: reported}

    writer = None
    if out is not None:
        write_json(out / "config.json", config.to_dict())
        (out / "checkpoints").mkdir(exist_ok=True)
        writer = MetricsWriter(out)
    episodes: list[Episode] = []
    evaluations: list[Evaluation] = []
    recent = deque(maxlen=20)
    next_checkpoint, next_eval = config.checkpoint_interval, 0
    bar = tqdm(total=config.steps, unit="step", unit_scale=True, disable=not progress, dynamic_ncols=True,
               desc=f"{config.method} {config.env}")

    def total_steps() -> int:
        return collector.env_steps + (exploit_collector.env_steps if pursuit else 0)

    def checkpoint(name: str) -> None:
        extra = {"pi_g_model": explorer.learner.acer.model.state_dict()} if pursuit and explorer.learner else {}
        save_checkpoint(out / "checkpoints" / name, config.to_dict(), total_steps(),
                        {**reported.state_dict(), **extra})

    def evaluate_now(episodes: int) -> None:
        evaluations.append(evaluator(reported.acer.model, total_steps(), episodes))
        if writer is not None:
            e = evaluations[-1]
            writer.evaluation(e.step, e.returns, e.lengths, "pi_e" if pursuit else config.method)

    try:
        iteration = 0
        while total_steps() < config.steps:
            if total_steps() >= next_eval:
                evaluate_now(config.eval_episodes)
                next_eval += config.eval_interval
            # pi_g's turn and pi_e's turn alternate (A.5: half of the interactions each)
            own_turn = pursuit and iteration % 2 == 1
            if own_turn:
                rollout, finished = exploit_collector.collect(exploit_act)
                pi_e.learn(rollout, total_steps() / config.steps)
            else:
                rollout, finished = collector.collect(explorer.act, explorer.after_step)
                explorer.observe(rollout, total_steps() / config.steps)
                if pursuit:
                    pi_e.learn(_acer_fields(rollout), total_steps() / config.steps)
            iteration += 1
            reported_episodes = own_turn or not pursuit
            if reported_episodes:
                episodes.extend(finished)
                recent.extend(e.episode_return for e in finished)
            bar.update(total_steps() - bar.n)
            if recent:
                bar.set_postfix(recent_return=f"{np.mean(recent):+.3f}", refresh=False)
            outcomes = explorer.goal_outcomes() if not own_turn else None
            if writer is not None:
                policy = ("pi_e" if own_turn else "pi_g") if pursuit else config.method
                for k, e in enumerate(finished):
                    writer.episode(total_steps() if pursuit else e.step, e.episode_return, e.episode_length, policy,
                                   outcomes[k] if outcomes else None)
                if iteration % _STATS_EVERY == 0:
                    for name, learner in learners.items():
                        writer.scalars(total_steps(), learner.last_stats, f"acer/{name}")
                if total_steps() >= next_checkpoint:
                    checkpoint(f"step_{total_steps():08d}.pt")
                    next_checkpoint += config.checkpoint_interval
                    writer.flush()
        evaluate_now(config.final_eval_episodes)
    finally:
        bar.close()
        envs.close()
        if pursuit:
            exploit_envs.close()
        if writer is not None:
            writer.close()
            checkpoint("final.pt")
            plot_learning_curve(read_metrics(out / "metrics.csv"), out / "learning_curve.png",
                                f"{config.method} on {config.env}, seed {config.seed}")
    agents = {"reported": reported}
    steps_by_policy = {config.method: collector.env_steps}
    if pursuit:
        agents["pi_g"] = explorer.learner
        steps_by_policy = {"pi_g": collector.env_steps, "pi_e": exploit_collector.env_steps}
    return TrainResult(config, episodes, evaluations, total_steps(), out, agents, steps_by_policy)
