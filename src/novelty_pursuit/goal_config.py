"""The goal envs' settings (docs/methods.md): A.5's goal-env values of novelty-pursuit's part, the
options of a goal env itself, and the four-sphere task's own part (``SphereTaskConfig``: how pi_e
learns and is evaluated there). The configs that hold them are ``config.py``'s, one per command.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.learners.ddpg import DDPGConfig
from novelty_pursuit.options import check, check_number, choice, number
from novelty_pursuit.pursuit.goal_rewards import GOAL_ENV_REWARDS
from novelty_pursuit.registry import SPHERES

GOAL_RND_INPUTS = ("observation", "position-onehot", "position")
# novelty-pursuit's settings on a goal env where A.5 gives other values than on the mazes: RND an
# MLP on the observation (A.4), the bonus's beta 0.01 (FetchReach)
GOAL_PURSUIT = {"rnd_inputs": "observation", "bonus_coef": 0.01}
# novelty-pursuit's settings that a goal env's runs read: the queue's, RND's, goal selection's; and
# where the bonus and pi_e run beside pi_g (the sphere task's train), the bonus's and the env
# reward's weight in pi_g's reward
GOAL_EXPLORE_READS = ("queue_size", "temperature", "goal_selection", "rnd_learning_rate", "rnd_inputs")
GOAL_TRAIN_READS = GOAL_EXPLORE_READS + ("bonus_coef", "bonus_inputs", "env_reward_weight")
GOAL_EXPLORE_EPISODES = 1_000  # explore's default budget on a goal env, as on a custom maze
ENV_KWARGS_HELP = ("keyword arguments of the env's constructor, as gym.make(ID, **KWARGS) takes them (PointMaze: "
                   "maze_map, continuing_task, reward_type); recorded in the run's config")
# the sphere task's learners of pi_e: DDPGConfig's changes for each (SphereTaskConfig.pi_e_learner)
PI_E_LEARNER_SETTINGS = {"paper": {},
                         # TD3's changes, Q(s') capped by the spheres s' has left, the critic on 3-step returns
                         "td3-nstep": {"twin_critics": True, "target_update": "step", "value_bound": "state",
                                       "n_step": 3}}
PI_E_LEARNERS = tuple(PI_E_LEARNER_SETTINGS)


def check_env_kwargs(value) -> None:
    """``--env-kwargs``: a JSON object of the env's own keyword arguments."""
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise NoveltyPursuitError(f"--env-kwargs must be a JSON object of keyword arguments, got {value!r}")
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        raise NoveltyPursuitError("--env-kwargs must hold JSON values only (a run's config records them)") from None
    if "render_mode" in value:  # a window (glfw) in a worker or without a display aborts the process
        raise NoveltyPursuitError("--env-kwargs: render_mode is not an env setting a run takes; runs render nothing "
                                  "(visits.png, the learning curves and evaluate show what a run did)")
    if "max_episode_steps" in value:  # gymnasium's TimeLimit: the episode's length, which DDPG's schedule reads
        check_number("max_episode_steps", value["max_episode_steps"], 1, 10**6, integer=True,
                     option="--env-kwargs max_episode_steps")


def check_pi_e_learner(env: str, pi_e_learner: str | None) -> None:
    """``--pi-e-learner`` belongs to the four-sphere task, whose pi_e learns the env's reward."""
    if pi_e_learner is not None and env != SPHERES:
        raise NoveltyPursuitError(f"--pi-e-learner is the four-sphere task's option, not {env}'s")


# ``--goal-reward`` on a goal env: the field of its config that holds pi_g's reward, and the value
# each of the option's two choices sets there (HER's reward alone, A.5; or Eq. 3's shaping: the
# sphere task's with the Euclidean distance, explore's over experienced paths, added to HER's)
# (by the config's name: the sphere task's task part, explore's own field)
GOAL_REWARD_FIELDS = {"TrainConfig": ("pi_g_reward", {"her": "her", "shaping": "shaping"}),
                      "ExploreConfig": ("pi_g_shaping", {"her": "none", "shaping": "experience"})}


def goal_reward_setting(config_type: type, reward: str, env: str) -> tuple[str, str]:
    """``--goal-reward REWARD`` on a goal env: the field of ``config_type`` it sets, and the value."""
    name, values = GOAL_REWARD_FIELDS[config_type.__name__]
    if reward not in values:
        raise NoveltyPursuitError(f"--goal-reward {reward}: on {env} pi_g's reward is {' or '.join(values)}")
    return name, values[reward]


@dataclass
class SphereTaskConfig:
    """The four-sphere task's part of a train config (A.3, Figure 4): how its pi_e learns (and
    vanilla's and bonus's, whose only learner pi_e is), novelty-pursuit's pi_g reward there, and the
    second final evaluation from perturbed starts."""

    eval_start_jitter: float = field(default=0.08, metadata=number(
        "the sphere task's second final evaluation starts each episode with the gripper moved by a seeded offset "
        "uniform in +-this many metres per axis (never in training; the first, the paper's kind, starts where "
        "FetchReach does, so its deterministic episodes are all one); 0: none (docs/methods.md)", 0, 0.2))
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

    def validate(self) -> None:
        check(self)

    def pi_e_ddpg(self, learner: DDPGConfig) -> DDPGConfig:
        """pi_e's DDPG settings: the run's ``learner`` with the task's action penalty and random
        actions (``pi_e_action_l2``, ``pi_e_random_eps``) and ``pi_e_learner``'s changes."""
        return dataclasses.replace(learner, action_l2=self.pi_e_action_l2, random_eps=self.pi_e_random_eps,
                                   **PI_E_LEARNER_SETTINGS[self.pi_e_learner])
