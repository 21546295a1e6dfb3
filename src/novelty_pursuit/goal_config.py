"""The goal envs' train configs (docs/methods.md): the four-sphere task's (Figure 4's methods with
DDPG) and DDPG + HER on an env's own goals; explore's one config is ``config.ExploreConfig``.
Novelty-pursuit's settings that a goal env reads are the mazes' ``NoveltyPursuitConfig``, with
A.5's goal-env values as defaults (``GOAL_PURSUIT``).
"""

from __future__ import annotations

import dataclasses
import json
import typing
from dataclasses import dataclass, field

from novelty_pursuit.config import (ENV_KWARGS_HELP, GOAL_EXPLORE_READS, GOAL_PURSUIT, ExploreConfig,
                                    NoveltyPursuitConfig, check_env_kwargs, methods, validate_goal_pursuit)
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.pursuit.goal_rewards import GOAL_ENV_REWARDS
from novelty_pursuit.learners.ddpg import DDPGConfig
from novelty_pursuit.options import STEPS_MAX, choice, number
from novelty_pursuit.registry import DEFAULT_BIN_SIZE, SPHERES
from novelty_pursuit.run.run_record import RunConfig


def check_pi_e_learner(env: str, pi_e_learner: str | None) -> None:
    """``--pi-e-learner`` belongs to the four-sphere task, whose pi_e learns the env's reward."""
    if pi_e_learner is not None and env != SPHERES:
        raise NoveltyPursuitError(f"--pi-e-learner is the four-sphere task's option, not {env}'s")



GOAL_TRAIN_METHODS = methods("goal train")  # config.METHODS
# the sphere task's learners of pi_e: DDPGConfig's changes for each (GoalTrainConfig.pi_e_learner)
PI_E_LEARNER_SETTINGS = {"paper": {},
                         # TD3's changes, Q(s') capped by the spheres s' has left, the critic on 3-step returns
                         "td3-nstep": {"twin_critics": True, "target_update": "step", "value_bound": "state",
                                       "n_step": 3}}
PI_E_LEARNERS = tuple(PI_E_LEARNER_SETTINGS)
# novelty-pursuit's settings that the sphere task's train runs read: explore's, and with the bonus
# and pi_e beside pi_g, the bonus's and the env reward's weight in pi_g's reward
GOAL_TRAIN_READS = GOAL_EXPLORE_READS + ("bonus_coef", "bonus_inputs", "env_reward_weight")


def goal_pursuit_field(reads: tuple[str, ...]):
    """A goal env's ``pursuit`` part: A.5's goal-env values as defaults, and ``reads``, the
    fields of it that the run reads (what the command line takes: ``run.kinds.read_settings``)."""
    return field(default_factory=lambda: NoveltyPursuitConfig(**GOAL_PURSUIT), metadata={"reads": reads, "help": (
        "novelty-pursuit's settings that a goal env reads: " + ", ".join(reads))})


@dataclass
class GoalRunConfig(RunConfig):
    """What a goal env's configs share beside ``RunConfig``'s: the env as ``gym.make`` takes it
    and its keyword arguments."""

    env: str = field(default="gym:FetchReach-v4", metadata={"help": "a goal-based env, gym:ID"})
    env_kwargs: dict = field(default_factory=dict, metadata={"help": ENV_KWARGS_HELP, "check": check_env_kwargs})

    def validate_pursuit(self) -> None:
        validate_goal_pursuit(self)


@dataclass
class HERConfig(GoalRunConfig):
    method: typing.ClassVar[str] = "ddpg+her"  # its runs' label: the one method it trains
    steps: int = field(default=10_000, metadata=number(
        "environment steps of collection, in whole cycles of one episode per env (tests not counted, as "
        "baselines counts them); a test after every n_cycles cycles and after the last", 1, STEPS_MAX))
    learner: DDPGConfig = field(default_factory=DDPGConfig)  # DDPG's hyperparameters (A.5)

    def validate(self) -> None:
        super().validate()
        self.learner.refuse_env_return_options("DDPG + HER")

    @classmethod
    def from_dict(cls, data: dict):
        """As ``RunRecord.from_dict``; a run's config.json also records what it derived (the
        discount, horizon, epochs and goal space), which are no settings."""
        return super().from_dict({k: v for k, v in data.items() if k not in ("gamma", "horizon", "epochs",
                                                                              "goal_space")})


@dataclass
class GoalTrainConfig(GoalRunConfig):
    env: str = field(default=SPHERES, metadata={"help": "a continuous env with an achieved goal"})
    method: str = field(default="novelty-pursuit", metadata=choice("method", GOAL_TRAIN_METHODS))
    steps: int = field(default=50_000, metadata=number(
        "environment steps (the paper gives none for this task; docs/methods.md)", 1, STEPS_MAX))
    eval_interval: int = field(default=5_000, metadata=number("environment steps between evaluations", 1, STEPS_MAX))
    eval_episodes: int = field(default=8, metadata=number("episodes per evaluation (rounded up to num_envs)", 1, 10**6))
    final_eval_episodes: int = field(default=20, metadata=number(
        "episodes of the final evaluation, with a 95% bootstrap interval", 1, 10**6))
    checkpoint_interval: int = field(default=10_000, metadata=number(
        "environment steps between resume points (checkpoints/resume.pt, for --resume)", 1, STEPS_MAX))
    eval_start_jitter: float = field(default=0.08, metadata=number(
        "the sphere task's second final evaluation starts each episode with the gripper moved by a seeded offset "
        "uniform in +-this many metres per axis (never in training; the first, the paper's kind, starts where "
        "FetchReach does, so its deterministic episodes are all one); 0: none (docs/methods.md)", 0, 0.2))
    bin_size: float = field(default=DEFAULT_BIN_SIZE, metadata=number(
        "side of the voxels that key the queue", 0, None, lo_open=True))
    pi_e_random_eps: float = field(default=0.0, metadata=number(
        "chance of a uniformly random action in pi_e's own interactions (Section 5.3: vanilla is DDPG with "
        "Gaussian action noise, and pi_e explores so in every method; pi_g keeps baselines' 0.3)", 0, 1))
    pi_e_action_l2: float = field(default=1.0, metadata=number(
        "pi_e's action penalty: baselines' 1.0 (A.5), sized for FetchReach's reward of -1 a step; ours 0.02, "
        "the sphere task's step reward of -0.02 times 1.0 (with 1.0 pi_e learns to keep still)", 0))
    pi_e_leads: int = field(default=0, metadata=number(
        "novelty-pursuit: each of pi_g's episodes first follows pi_e's deterministic policy for a number of "
        "steps drawn uniformly in 0..N, then pursues its goal from there (ours, not the paper's; 0: off, as "
        "the paper; docs/methods.md)", 0, 10**6))
    pi_g_reward: str = field(default="her", metadata=choice(
        "novelty-pursuit's pi_g goal reward, beside the env's rewards at weight 1 (A.5): her (the default; A.5 "
        "reports FetchReach's returns with HER: the env's compute_reward relabelled by HER, baselines' DDPG + "
        "HER) or shaping (A.5's Eq. 3 with the Euclidean distance, relabelled by HER, pi_g's action penalty "
        "action_l2 x eps; the default of 0.8.0); methods without pi_g read neither (docs/methods.md)",
        GOAL_ENV_REWARDS))
    pi_e_learner: str = field(default="paper", metadata=choice(
        "the learner of pi_e (and of vanilla and bonus, whose only learner it is): 'paper', A.5's DDPG as baselines "
        "runs it (the default); 'td3-nstep' (ours, novelty-pursuit-plus's), TD3's "
        "twin critics, target smoothing and delayed actor (twin_critics), targets moved after every gradient "
        "step (target_update=step), Q(s') capped by the spheres s' has left (value_bound=state) and "
        "3-step returns (n_step=3); with 'paper' pi_e catches 1-2 "
        "spheres even on scripted data that catches four (docs/methods.md); pi_g keeps A.5's DDPG + HER",
        PI_E_LEARNERS))
    pursuit: NoveltyPursuitConfig = goal_pursuit_field(GOAL_TRAIN_READS)
    learner: DDPGConfig = field(default_factory=DDPGConfig)  # DDPG's hyperparameters (A.5)

    METHODS: typing.ClassVar[tuple[str, ...]] = GOAL_TRAIN_METHODS
    # ours, of dropped experiments: pi_g's replay also holding pi_e's episodes; the sphere flags in
    # the achieved goal (the env's own spheres_in_goal, through --env-kwargs, remains)
    DROPPED: typing.ClassVar[dict] = {"pi_g_reads_pi_e": False, "spheres_in_goal": False}

    @classmethod
    def from_dict(cls, data: dict):
        """As ``GoalRunConfig.from_dict``; a run written before ``pi_e_learner`` was a setting
        (its config.json names a version, not the learner) ran A.5's DDPG, and novelty-pursuit's
        before ``pi_g_reward`` was one, HER's sparse reward for pi_g."""
        if "version" in data and "pi_e_learner" not in data:
            data = {**data, "pi_e_learner": "paper"}
        if "version" in data and "pi_g_reward" not in data and data.get("method") == "novelty-pursuit":
            data = {**data, "pi_g_reward": "her"}
        return super().from_dict(data)

    def pi_e_ddpg(self) -> DDPGConfig:
        """pi_e's DDPG settings: ``learner`` with the task's action penalty and random actions
        (``pi_e_action_l2``, ``pi_e_random_eps``) and ``pi_e_learner``'s changes."""
        learner = PI_E_LEARNER_SETTINGS[self.pi_e_learner]
        return dataclasses.replace(self.learner, action_l2=self.pi_e_action_l2, random_eps=self.pi_e_random_eps,
                                   **learner)

    def validate(self) -> None:
        super().validate()
        self.validate_pursuit()
        if self.pi_e_leads and self.method != "novelty-pursuit":
            raise NoveltyPursuitError(f"pi_e_leads is novelty-pursuit's (pi_e leads pi_g's episodes); {self.method} "
                                      "has no pi_g")

    def resolved(self) -> GoalTrainConfig:
        self.validate()
        return self


def read_saved(config_type, saved: dict) -> dict:
    """A saved config as this version reads it: the settings added since it was written take
    the values its ``from_dict`` gives such a run (their defaults, or what the run had, e.g.
    ``pi_g_reward`` "her" before the setting existed); one this version cannot read, as written."""
    try:
        return json.loads(json.dumps(config_type.from_dict(saved).to_dict()))
    except (NoveltyPursuitError, TypeError, ValueError):
        return saved


# ``--goal-reward`` on a goal env: the field of its config that holds pi_g's reward, and the value
# each of the option's two choices sets there (HER's reward alone, A.5; or Eq. 3's shaping: the
# sphere task's with the Euclidean distance, explore's over experienced paths, added to HER's)
GOAL_REWARD_FIELDS = {GoalTrainConfig: ("pi_g_reward", {"her": "her", "shaping": "shaping"}),
                      ExploreConfig: ("pi_g_shaping", {"her": "none", "shaping": "experience"})}


def goal_reward_setting(config_type: type, reward: str, env: str) -> tuple[str, str]:
    """``--goal-reward REWARD`` on a goal env: the field of ``config_type`` it sets, and the value."""
    name, values = GOAL_REWARD_FIELDS[config_type]
    if reward not in values:
        raise NoveltyPursuitError(f"--goal-reward {reward}: on {env} pi_g's reward is {' or '.join(values)}")
    return name, values[reward]
