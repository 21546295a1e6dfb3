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

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

import novelty_pursuit.streams as streams
from novelty_pursuit.agents import ReplayACER
from novelty_pursuit.buffers import Episode, RolloutCollector
from novelty_pursuit.checkpoint import (load_resume_state, refuse_other_version, save_checkpoint,
                                        save_resume_state)
from novelty_pursuit.envs import resolve_task
from novelty_pursuit.evaluate import play_episodes
from novelty_pursuit.config import TrainConfig
from novelty_pursuit.goal_config import GoalTrainConfig, HERConfig
from novelty_pursuit.exploitation import ExploitationSide
from novelty_pursuit.exploration import ExplorerSide, make_explorer, rollout_goals
from novelty_pursuit.loop import Outputs, RunCounters, Schedule, run_turns
from novelty_pursuit.measure import bootstrap_interval, visit_counter, write_visits_csv
from novelty_pursuit.networks import build_model
from novelty_pursuit.plotting import plot_learning_curve
from novelty_pursuit.registry import MAZE_PREFIX
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.run_dir import RunLock, open_run_outputs, prepare_out_dir, read_metrics

# Iterations between TensorBoard rows of each learner's ACER statistics (loss parts, grad norm, lr).
_STATS_EVERY = 10


EVAL_MODES = ("sampled", "greedy")


@dataclass
class Evaluation:
    """One evaluation of the reported policy: ``returns`` in the run's own mode (sampled from
    pi, or ``greedy`` with --eval-greedy) and, where the policy has two modes, ``alternate``
    in the other one, on the same episodes' seeds."""

    step: int
    returns: list[float]
    lengths: list[int] = field(default_factory=list)
    greedy: bool = False
    alternate: list[float] = field(default_factory=list)
    alternate_lengths: list[int] = field(default_factory=list)

    @property
    def by_mode(self) -> dict[str, list[float]]:
        """Returns per evaluation mode: ``sampled``, ``greedy`` (those evaluated)."""
        own, other = ("greedy", "sampled") if self.greedy else ("sampled", "greedy")
        return {own: self.returns, **({other: self.alternate} if self.alternate else {})}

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
    resumed_at: int = 0  # the step a resumed run continued from (0: it ran from the start)
    visits: np.ndarray | None = None  # [height, width] achieved-goal cells of every env step, all policies

    def farthest_cell(self) -> int:
        """The largest x of a visited cell (Mario: how far right the run got, in 16-pixel tiles)."""
        return int(np.flatnonzero(self.visits.sum(axis=0)).max()) if self.visits is not None and self.visits.any() \
            else 0

    def final_return(self, last: int = 20) -> float:
        """Mean return of the reported policy's last ``last`` training episodes."""
        tail = [e.episode_return for e in self.episodes[-last:]]
        return float(np.mean(tail)) if tail else math.nan


class Evaluator:
    """Runs the reported policy for a few episodes in its own env, with its own random
    stream, under no_grad: training state and training random streams are untouched. The
    stream is seeded by (seed, step), so an evaluation does not depend on earlier ones."""

    def __init__(self, config: TrainConfig):
        self.env = resolve_task(config.env, config.max_episode_steps, config.mario_reward).make_env()
        self.greedy, self.seed = config.eval_greedy, config.seed

    def __call__(self, model: torch.nn.Module, step: int, episodes: int) -> Evaluation:
        """The run's own mode, then the other one on the same reset seeds (each episode's
        reset reseeds the env, and greedy acting draws nothing, so neither changes the other)."""
        seeds = [self.seed * 1000 + k for k in range(episodes)]
        rng = streams.rng(self.seed, streams.EVALUATION, step)
        returns, lengths = play_episodes(model, self.env, seeds, rng, self.greedy)
        alternate, alternate_lengths = play_episodes(model, self.env, seeds, rng, not self.greedy)
        return Evaluation(step, returns, lengths, self.greedy, alternate, alternate_lengths)


def schedule(config: TrainConfig) -> Schedule:
    return Schedule(config.steps, config.eval_interval, config.eval_episodes, config.final_eval_episodes,
                    config.checkpoint_interval, _STATS_EVERY)


class _State(RunCounters):
    """Everything a run changes as it goes (policies, optimisers, replays, RND, queue, the
    vector envs, every random stream, counters, the episodes so far): pickled whole into
    ``checkpoints/resume.pt`` so that ``--resume`` continues exactly where it was."""

    def __init__(self, config: TrainConfig):
        cfg = config.acer
        torch.manual_seed(config.seed)
        act_rng, replay_rng = streams.rng(config.seed, streams.ACTIONS), streams.rng(config.seed, streams.REPLAY)
        task = resolve_task(config.env, config.max_episode_steps, config.mario_reward)
        self.goal_space = task.goal_space
        super().__init__(schedule(config), np.zeros(self.goal_space.visit_shape, np.int64))  # Figures 6 and 8
        self.pursuit = config.method == "novelty-pursuit"
        envs = task.make_vector_env(cfg.num_envs, config.vector_env)
        self.collector = RolloutCollector(envs, cfg.rollout_length, seed=config.seed)
        self.explorer = make_explorer(config.explore_config(), envs, task, act_rng, replay_rng)
        self.exploit_collector = self.exploit_rng = self.pi_e = None
        if self.pursuit:  # pi_e: its own envs (seeded apart from pi_g's), network, replay and streams
            exploit_envs = task.make_vector_env(cfg.num_envs, config.vector_env)
            self.exploit_collector = RolloutCollector(exploit_envs, cfg.rollout_length, seed=config.seed + 10_000)
            self.exploit_rng = streams.rng(config.seed, streams.PI_E_ACTIONS)
            self.pi_e = ReplayACER(build_model(envs, cfg.observe_direction).to(config.device), cfg,
                                   streams.rng(config.seed, streams.PI_E_REPLAY), frame_stack=task.frame_stack)
        # read once, as the run starts: every checkpoint stores the maze it was trained on
        self.layout_record = _layout_record(config.env)
        self.resumable = task.resumable
        self.torch_rng = torch.get_rng_state()

    @property
    def reported(self) -> ReplayACER:
        return self.pi_e if self.pursuit else self.explorer.policy_learner

    def total_steps(self) -> int:
        return self.collector.env_steps + (self.exploit_collector.env_steps if self.pursuit else 0)

    def sides(self, method: str) -> tuple[ExplorerSide, ExploitationSide | None]:
        explorer = ExplorerSide(self.collector, self.explorer, "pi_g" if self.pursuit else method)
        pi_g = getattr(self.explorer, "learner", None)
        return explorer, ExploitationSide(self.exploit_collector, self.pi_e, self.exploit_rng, pi_g) \
            if self.pursuit else None

    def close(self) -> None:
        self.collector.envs.close()
        if self.pursuit:
            self.exploit_collector.envs.close()


_save_state = save_resume_state


def _load_state(path: Path) -> _State:
    return load_resume_state(path, _State)


def resume_config(out_dir: str | Path, kind: type = TrainConfig):
    """The settings of the interrupted run in ``out_dir`` (its ``config.json``), as a ``kind``
    (``TrainConfig``, or ``GoalTrainConfig`` for a goal-env run)."""
    out = Path(out_dir)
    try:
        data = json.loads((out / "config.json").read_text())
    except OSError:
        raise NoveltyPursuitError(f"{out} holds no run to resume (no config.json)") from None
    except ValueError:
        raise NoveltyPursuitError(f"{out}/config.json is corrupted") from None
    refuse_other_version(out, data.get("version"))
    return kind.from_dict(data)


def check_unfinished(out: Path, final: Path, checkpoint_interval: int) -> None:
    """A run to resume has not finished (no ``final``) and has reached a resume point."""
    if final.exists():
        raise NoveltyPursuitError(f"the run in {out} has finished ({final.relative_to(out)}); nothing to resume")
    if not (out / "checkpoints" / "resume.pt").is_file():
        raise NoveltyPursuitError(f"the run in {out} stopped before its first checkpoint (step "
                                  f"{checkpoint_interval}); start it again with --force")


def train(
    config: TrainConfig | GoalTrainConfig | HERConfig,
    out_dir: str | Path | None = None,
    force: bool = False,
    progress: bool = True,
    resume: bool = False,
) -> TrainResult:
    """Train ``config.method`` on ``config.env``; with ``out_dir``, write the run's files. A
    ``TrainConfig`` runs on a discrete env with ACER; a ``GoalTrainConfig`` runs Figure 4's
    methods on the four-sphere task (``goal_env_training.train_goal_env``), a ``HERConfig``
    DDPG + HER on a goal env's own goals (``her_training.train_her``, no resume).

    ``out_dir`` gets ``config.json``, ``metrics.csv`` (step, phase, policy, episode_return,
    episode_length per finished training episode and per evaluation episode),
    ``tensorboard/``, ``checkpoints/`` (``final.pt`` only once the run has finished) and
    ``learning_curve.png``. Bad input raises :class:`NoveltyPursuitError` before anything is
    written. ``resume``: continue the interrupted run in ``out_dir`` from its last
    checkpoint (``config`` must be its settings, ``resume_config``); it ends as the
    uninterrupted run would have, bit for bit.
    """
    if isinstance(config, GoalTrainConfig):
        from novelty_pursuit.goal_env_training import train_goal_env

        return train_goal_env(config, out_dir, force, progress, resume)
    if isinstance(config, HERConfig):
        from novelty_pursuit.her_training import train_her

        if resume:
            raise NoveltyPursuitError("DDPG + HER runs keep no resume point; start the run again with force")
        return train_her(config, out_dir, force, progress)
    config = config.resolved()
    lock = RunLock(Path(out_dir)) if out_dir is not None else None
    if resume:
        out = _open_for_resume(out_dir, config, lock)
    else:
        out = prepare_out_dir(out_dir, force, lock=lock) if out_dir is not None else None
    try:
        return _train(config, out, progress, resume)
    finally:
        if lock is not None:
            lock.release()


def _open_for_resume(out_dir, config: TrainConfig, lock: RunLock) -> Path:
    if out_dir is None:
        raise NoveltyPursuitError("--resume needs the --out folder of the run to continue")
    out = Path(out_dir)
    saved = resume_config(out)
    if not resolve_task(saved.env, saved.max_episode_steps).resumable:
        raise NoveltyPursuitError(f"a run on {saved.env} cannot resume: its env's state cannot be saved; start it "
                                  "again with --force")
    if json.loads(json.dumps(saved.resolved().to_dict())) != json.loads(json.dumps(config.to_dict())):
        raise NoveltyPursuitError(f"the settings differ from those of the run in {out}; --resume continues "
                                  "that run with its own settings")
    lock.acquire()
    try:
        check_unfinished(out, out / "checkpoints" / "final.pt", config.checkpoint_interval)
    except NoveltyPursuitError:
        lock.release()
        raise
    return out


def _train(config: TrainConfig, out: Path | None, progress: bool, resume: bool) -> TrainResult:
    torch.set_num_threads(config.torch_threads)
    if resume:
        state = _load_state(out / "checkpoints" / "resume.pt")
        torch.set_rng_state(state.torch_rng)
    else:
        state = _State(config)
    resumed_at = state.total_steps()
    explorer, pursuit, reported = state.explorer, state.pursuit, state.reported
    evaluator = Evaluator(config)
    learners = {"pi_e": state.pi_e, "pi_g": explorer.learner} if pursuit else {config.method: reported}

    writer = open_run_outputs(out, config.to_dict(), (state.metrics_bytes, state.total_steps()) if resume else None)
    bar = tqdm(total=config.steps, initial=state.total_steps(), unit="step", unit_scale=True,
               disable=not progress, dynamic_ncols=True, desc=f"{config.method} {config.env}")

    def checkpoint(name: str) -> None:
        extra = {"pi_g_model": explorer.learner.acer.model.state_dict()} if pursuit and explorer.learner else {}
        save_checkpoint(out / "checkpoints" / name, config.to_dict(), state.total_steps(),
                        {**reported.state_dict(), **extra, **state.layout_record})

    finished_run = False
    explorer_side, pi_e_side = state.sides(config.method)
    outputs = None
    if writer is not None:
        outputs = Outputs(writer, lambda: checkpoint(f"step_{state.total_steps():08d}.pt"),
                          # an env whose state cannot be pickled gets no resume point
                          (lambda: _save_state(out / "checkpoints" / "resume.pt", state))
                          if getattr(state, "resumable", True) else None,
                          {f"acer/{name}": learner for name, learner in learners.items()})
    try:
        run_turns(state, state.total_steps, explorer_side, pi_e_side, schedule(config),
                  lambda episodes: evaluator(reported.acer.model, state.total_steps(), episodes),
                  visit_counter(state.goal_space, rollout_goals), outputs, bar)
        finished_run = True
    finally:
        bar.close()
        state.close()
        if writer is not None:
            writer.close()
            if finished_run:  # only a finished run writes what reads as final
                checkpoint("final.pt")
                (out / "checkpoints" / "resume.pt").unlink(missing_ok=True)
                plot_learning_curve(read_metrics(out / "metrics.csv"), out / "learning_curve.png",
                                    f"{config.method} on {config.env}, seed {config.seed}")
    agents = {"reported": reported}
    steps_by_policy = {config.method: state.collector.env_steps}
    if pursuit:
        agents["pi_g"] = explorer.learner
        steps_by_policy = {"pi_g": state.collector.env_steps, "pi_e": state.exploit_collector.env_steps}
    result = TrainResult(config, state.episodes, state.evaluations, state.total_steps(), out, agents,
                         steps_by_policy, resumed_at, getattr(state, "visits", None))
    if out is not None and finished_run and result.visits is not None:
        write_visits_csv(out / "visits.csv", result.visits, result.visits > 0)
    return result


def _layout_record(env: str) -> dict:
    """A custom maze's layout text, stored in its checkpoints: ``evaluate`` then plays the
    maze the policy was trained on, wherever it runs and whatever became of the file."""
    if not env.startswith(MAZE_PREFIX):
        return {}
    return {"layout_text": Path(env[len(MAZE_PREFIX):]).read_text(encoding="utf-8")}
