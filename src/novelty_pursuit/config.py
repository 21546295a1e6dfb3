"""The runs' settings: novelty-pursuit's (A.5), and the explore and train configs of the discrete
envs that hold them with ACER's (Table 3, in ``learners/acer.py``); the goal envs' are in
``goal_config.py``, the named variants in ``variants.py``. Each numeric
field declares its range (``options.number``), each choice its choices, so ``validate``
checks everything by construction. The paper's values are the defaults except where
measurement here says otherwise; the docs give the measurements.
"""

from __future__ import annotations

import dataclasses
import json
import typing
from dataclasses import dataclass, field

from novelty_pursuit.pursuit.bonus import BONUS_INPUTS
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.pursuit.goal_distance import DISTANCES
from novelty_pursuit.pursuit.goal_rewards import GOAL_ENV_SHAPINGS, GOAL_REWARDS
from novelty_pursuit.pursuit.goal_selection import GOAL_SELECTIONS, check_goal_selection
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.learners.ddpg import DDPGConfig
from novelty_pursuit.learners.networks import GOAL_INPUTS
from novelty_pursuit.pursuit.novelty import RND_INPUTS
from novelty_pursuit.options import STEPS_MAX, check, choice, flag, number
from novelty_pursuit.registry import (DEFAULT_BIN_SIZE, MARIO_REWARD, MARIO_REWARDS, VECTOR_ENVS, default_steps,
                                      discrete_task, env_preset, is_goal_env, is_mario)
from novelty_pursuit.run.run_record import RunConfig

# The one list of the paper's methods (Section 5), each with the runs it has: "explore" measures the
# exploring policy's visits on a discrete env (Table 1), "train" reports pi_e or the baseline's one
# policy (Figures 3, 4, Table 2), "goal" adds the goal envs (DDPG): the oracles plan on or count a
# maze's cells, and the bonus explores with ACER alone. "density": MEGA's goals may replace the
# queue's (RND's novelty, not the counts').
METHODS = {
    "random": ("explore", "goal explore"),
    "vanilla": ("train", "goal train"),
    "bonus": ("explore", "train", "goal train"),
    "novelty-pursuit": ("explore", "train", "goal explore", "goal train", "density"),
    "novelty-pursuit-planning-oracle": ("explore", "density"),
    "novelty-pursuit-counts-oracle": ("explore",),
    "novelty-pursuit-oracles": ("explore",),
}


def methods(run: str) -> tuple[str, ...]:
    """The methods that have ``run`` (``METHODS``), in the paper's order."""
    return tuple(m for m, runs in METHODS.items() if run in runs)


TRAIN_METHODS, EXPLORE_METHODS, MIN_DENSITY_METHODS = methods("train"), methods("explore"), methods("density")


@dataclass
class NoveltyPursuitConfig:
    """The parts of novelty-pursuit the paper fixes (A.5) or leaves open (docs/methods.md)."""

    # settings of dropped experiments, with the value every run had and has: HER's goals from the
    # whole episode, one per episode piece; min-density with MEGA's value cut-off
    DROPPED: typing.ClassVar[dict] = {"her_future": "episode", "her_unit": "piece", "density_cutoff": "value"}

    goal_reward: str = field(default="her", metadata=choice(
        "pi_g's goal reward beside the env's: " + ", ".join(GOAL_REWARDS) + " (A.5 reports the mazes with her; "
        "shaping is Eq. 3, the row novelty-pursuit-eq3; Mario's preset: shaping); on a goal env her (A.5) or "
        "shaping: Eq. 3 with the Euclidean distance on the sphere task, over experienced paths between voxels "
        "added to HER's reward in explore", GOAL_REWARDS))
    queue_size: int = field(default=100, metadata=number("priority queue capacity (Table 3)", 1, 10**6))
    temperature: float = field(default=0.5, metadata=number(
        "softmax temperature over the queue's standardised novelty (footnote 4)", 0, None, lo_open=True))
    goal_selection: str = field(default="novelty", metadata=choice(
        "where pi_g's goals come from: novelty, the paper's (the queue's softmax over RND's prediction error, "
        "Section 4.1), or min-density, MEGA's (Pitis et al., 2020; not the paper's): the least dense of 100 "
        "achieved goals seen under a kernel density estimate, with MEGA's value cut-off where pi_g's value "
        "says whether it arrives (docs/methods.md)", GOAL_SELECTIONS))
    goal_epsilon: float = field(default=1.0, metadata=number(
        "success when d(ag, g) < epsilon (a cell)", 0, None, lo_open=True))
    goal_distance: str = field(default="l2", metadata=choice(
        "d(ag, g): " + ", ".join(DISTANCES) + " (l2: Section 4.2's example; 'experience': the shortest path "
        "over the experienced transitions, ours)", DISTANCES))
    goal_input: str = field(default="absolute", metadata=choice(
        "how pi_g's network sees g: " + ", ".join(GOAL_INPUTS) + " ('absolute' its coordinates, "
        "'relative' g - ag, 'both')", GOAL_INPUTS))
    goal_entropy_coef: float = field(default=0.10, metadata=number(
        "pi_g's entropy weight (Table 3), apart from ACER's --entropy-coef: pi_g's shaping rewards are "
        "of order 1 a step, the mazes' environment rewards of order 1/190 (docs/methods.md)", 0))
    env_reward_weight: float = field(default=1.0, metadata=number(
        "weight of env reward in pi_g's reward (A.5)", 0))
    her_relabel_prob: float = field(default=0.8, metadata=number(
        "with --goal-reward her: chance a replayed episode piece gets a future achieved goal (HER's k=4)", 0, 1))
    rnd_learning_rate: float = field(default=5e-4, metadata=number(
        "RND predictor Adam learning rate (A.5)", 0, None, lo_open=True))
    rnd_inputs: str = field(default="image+position", metadata=choice(
        "what RND scores: " + ", ".join(RND_INPUTS) + " ('image+position': what the policy sees, A.4; 'frame': a "
        "frame stack's newest frame through RND's CNN, A.4 on Mario; 'observation': a goal env's observation, "
        "A.4; 'position-onehot': the achieved goal, one one-hot vector per coordinate, ours; 'position': its "
        "coordinates)", RND_INPUTS + ("observation",)))
    bonus_coef: float = field(default=0.1, metadata=number("bonus method: weight beta of the RND bonus (A.5)", 0))
    bonus_inputs: str = field(default="observation", metadata=choice(
        "bonus method: what its RND reads: 'observation', the policy's (a maze's image and coordinates, A.3, "
        "A.4; SuperMarioBros' newest frame), the paper's bonus; or 'achieved-goal', novelty-pursuit's --rnd-inputs "
        "(ours, the named variant bonus-achieved-goal; before 0.6.0 the only bonus)", BONUS_INPUTS))

    def validate(self) -> None:
        check(self)


GOAL_ONLY = {"runs": ("ddpg", "her")}  # field metadata: a setting of the goal envs' runs alone
DISCRETE_ONLY = {"runs": ("acer",)}  # of the discrete envs' runs alone


@dataclass
class RunSettings(RunConfig):
    """What explore and train configs on the discrete envs share: beside ``RunConfig``'s, the
    method (each config names its own, ``METHODS`` the accepted ones), the step limit, Mario's
    reward and where the envs step; the budget's default and the checks of everything."""

    env: str = field(default="empty-room", metadata={"help": "empty-room, four-rooms or maze:PATH"})
    steps: int | None = field(default=None, metadata=number(
        "environment steps; default Table 3's (200K Empty Room, 500K Four Rooms), or about 1,000 episodes on a "
        "custom maze", 1, STEPS_MAX))
    method: str = ""
    max_episode_steps: int | None = field(default=None, metadata=number(
        "episode step limit; default A.3's (190 Empty Room, 500 Four Rooms), or a custom maze's by its size "
        "(docs/environments.md)", 1, 10**7, **DISCRETE_ONLY))
    mario_reward: str = field(default=MARIO_REWARD, metadata=choice(
        "SuperMarioBros' reward: score (Section 5: +1 when the game score rises, -1 on death; the default since "
        "0.5.0), clip (A.3's words read as the sign of the emulator's x-progress reward; 0.4.0's default), 50 on "
        "the flag in both, or raw (docs/environments.md)", MARIO_REWARDS, **DISCRETE_ONLY))
    vector_env: str = field(default="sync", metadata=choice(
        "where the num_envs copies step: sync, in this process, or subprocess, one worker process each "
        "(pays where the env is slow and cores are spare, as SuperMarioBros on a many-core machine; the same "
        "numbers either way: docs/performance.md)", VECTOR_ENVS, **DISCRETE_ONLY))

    METHODS: typing.ClassVar[tuple[str, ...]] = ()

    def resolved(self):
        """A validated copy with the env's default step budget (Table 3) filled in."""
        self.validate()
        steps = self.steps if self.steps is not None else default_steps(self.env)
        limit = discrete_task(self.env, self.max_episode_steps).episode_limit
        return dataclasses.replace(self, steps=steps, max_episode_steps=limit)

    def validate(self) -> None:
        if self.method not in self.METHODS:
            raise NoveltyPursuitError(f"unknown method {self.method!r}; known: {', '.join(self.METHODS)}")
        super().validate()  # every field's declared check, the pursuit and ACER parts' own
        if self.mario_reward != MARIO_REWARD and not is_mario(self.env):
            raise NoveltyPursuitError(f"--mario-reward reads SuperMarioBros' reward; {self.env} has its own")
        task = discrete_task(self.env, self.max_episode_steps)  # unknown env or malformed layout
        if task.layout is None and "oracle" in self.method:
            raise NoveltyPursuitError(f"method {self.method!r} plans on a maze's map or counts its cells; {self.env} "
                                      "has no map")
        check_goal_selection(self.pursuit.goal_selection, self.method, MIN_DENSITY_METHODS)
        if self.method in ("novelty-pursuit-planning-oracle", "novelty-pursuit-oracles"):
            task.require_planner()  # a map whose doors its moves cannot open
        if task.network != "maze" and self.pursuit.rnd_inputs == "image+position":
            raise NoveltyPursuitError(f"--rnd-inputs image+position reads a maze's 7x7 view; on {self.env}: "
                                      "position-onehot, position or frame")
        if not task.frame_stack and self.pursuit.rnd_inputs == "frame":
            raise NoveltyPursuitError(f"--rnd-inputs frame scores the newest frame of a frame stack; {self.env}'s "
                                      "observation is none")



# --- the goal envs' settings that explore shares with train (goal_config.py) ------------------

GOAL_ENV_METHODS = methods("goal explore")
GOAL_RND_INPUTS = ("observation", "position-onehot", "position")
# novelty-pursuit's settings on a goal env where A.5 gives other values than on the mazes: RND an
# MLP on the observation (A.4), the bonus's beta 0.01 (FetchReach)
GOAL_PURSUIT = {"rnd_inputs": "observation", "bonus_coef": 0.01}
# novelty-pursuit's settings that a goal env's explore runs read: the queue's, RND's, goal selection's
GOAL_EXPLORE_READS = ("queue_size", "temperature", "goal_selection", "rnd_learning_rate", "rnd_inputs")
GOAL_EXPLORE_EPISODES = 1_000  # explore's default budget on a goal env, as on a custom maze
ENV_KWARGS_HELP = ("keyword arguments of the env's constructor, as gym.make(ID, **KWARGS) takes them (PointMaze: "
                   "maze_map, continuing_task, reward_type); recorded in the run's config")


def check_env_kwargs(value) -> None:
    """``--env-kwargs``: a JSON object of the env's own keyword arguments."""
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise NoveltyPursuitError(f"--env-kwargs must be a JSON object of keyword arguments, got {value!r}")
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        raise NoveltyPursuitError("--env-kwargs must hold JSON values only (a run's config records them)") from None


def validate_goal_pursuit(config) -> None:
    """What a goal env allows of novelty-pursuit's settings (each checked by ``validate``)."""
    check_goal_selection(config.pursuit.goal_selection, config.method, ("novelty-pursuit",))
    if config.pursuit.rnd_inputs not in GOAL_RND_INPUTS:
        raise NoveltyPursuitError(f"--rnd-inputs {config.pursuit.rnd_inputs}: on a goal env RND scores the achieved "
                                  f"goal: {', '.join(GOAL_RND_INPUTS)}")


def learner_for(config, learner: type) -> None:
    """Refuse a learner part other than the one the env's kind learns with."""
    if not isinstance(config.learner, learner):
        raise NoveltyPursuitError(f"on {config.env} the learner part is a {learner.__name__}, not a "
                                  f"{type(config.learner).__name__}")



@dataclass
class ExploreConfig(RunSettings):
    """``explore``'s one config, on every env: the run's part (the env, its budget and seed, a discrete
    env's step limit, Mario's reward and where its copies step; a goal env's keyword arguments and
    voxels), the method's part (``method``, ``pursuit``; on a goal env pi_g's shaping) and the learner
    part the env's kind learns with (``ACERConfig`` on a discrete env, Table 3; on a goal env pi_g's
    ``DDPGConfig``, baselines' HER, A.5). Left out, ``pursuit`` and ``learner`` are the env's
    defaults (a goal env's pursuit part: A.5's goal-env values, ``GOAL_PURSUIT``)."""

    env: str = field(default="empty-room", metadata={"help": "empty-room, four-rooms, maze:PATH, minigrid:ID, "
                                                             "mario-1-1, ..., or a goal env gym:ID"})
    steps: int | None = field(default=None, metadata=number(
        "environment steps; default Table 3's (200K Empty Room, 500K Four Rooms), about 1,000 episodes on a "
        f"custom maze, or {GOAL_EXPLORE_EPISODES:,} episodes of a goal env's horizon (50K on FetchReach: pi_g's "
        "DDPG + HER needs most of them to learn, docs/methods.md)", 1, STEPS_MAX))
    method: str = field(default="novelty-pursuit", metadata={"help": ", ".join(EXPLORE_METHODS)})
    env_kwargs: dict = field(default_factory=dict, metadata={"help": ENV_KWARGS_HELP, "check": check_env_kwargs,
                                                             **GOAL_ONLY})
    bin_size: float | None = field(default=None, metadata=number(
        f"side of the voxels of achieved goals that key the queue and the entropy (default: {DEFAULT_BIN_SIZE})",
        0, None, lo_open=True, **GOAL_ONLY))
    # Eq. 3 with d the experienced distance, as the grid mazes shape pi_g: behind walls the Euclidean
    # d points into them, and HER's sparse reward alone leaves pi_g to find the way round by chance
    pi_g_shaping: str = field(default="none", metadata=choice(
        "Eq. 3's shaping added to pi_g's HER reward: none, HER's reward alone, as A.5 reports the goal envs; "
        "experience (ours), over the experienced paths between voxels of --shaping-bin-size (--goal-reward)",
        GOAL_ENV_SHAPINGS, option=False, **GOAL_ONLY))
    shaping_bin_size: float | None = field(default=None, metadata=number(
        "the voxels of pi_g's shaping: their side (default: the env's threshold)", 0, None, lo_open=True,
        **GOAL_ONLY))
    pursuit: NoveltyPursuitConfig | None = field(default=None, metadata={
        "reads": {"ddpg": GOAL_EXPLORE_READS, "her": GOAL_EXPLORE_READS}})
    learner: ACERConfig | DDPGConfig | None = None

    METHODS: typing.ClassVar[tuple[str, ...]] = EXPLORE_METHODS

    def __post_init__(self):
        goal = is_goal_env(self.env)
        if self.pursuit is None:
            self.pursuit = NoveltyPursuitConfig(**GOAL_PURSUIT) if goal else NoveltyPursuitConfig()
        if self.learner is None:
            self.learner = DDPGConfig() if goal else ACERConfig()
        if goal and self.bin_size is None:
            self.bin_size = DEFAULT_BIN_SIZE
        if goal and self.method == "random":  # no pi_g to shape: its runs are the same whatever the default
            self.pi_g_shaping, self.shaping_bin_size = "none", None

    @staticmethod
    def learner_type(env: str) -> type:
        """The learner part of a run on ``env``: DDPG's on a goal env, ACER's on a discrete one."""
        return DDPGConfig if is_goal_env(env) else ACERConfig

    @classmethod
    def from_dict(cls, data: dict):
        """As ``RunRecord.from_dict``; explore on a goal env writes the goal space it measured in (its
        fixed bounds, a description of the env, not a setting) beside the settings in config.json."""
        return super().from_dict({k: v for k, v in data.items() if k != "goal_space"})

    def validate(self) -> None:
        if not is_goal_env(self.env):
            learner_for(self, ACERConfig)
            refuse_others(self, "acer")
            return super().validate()
        learner_for(self, DDPGConfig)
        refuse_others(self, "ddpg")
        if self.method not in GOAL_ENV_METHODS:
            raise NoveltyPursuitError(f"method {self.method!r} needs a maze (the oracles plan on its grid; vanilla "
                                      f"and bonus run ACER on discrete actions); on {self.env}: "
                                      f"{', '.join(GOAL_ENV_METHODS)}")
        RunConfig.validate(self)
        validate_goal_pursuit(self)
        self.learner.refuse_env_return_options("explore's pi_g")
        if self.shaping_bin_size is not None and self.pi_g_shaping == "none":
            raise NoveltyPursuitError("--shaping-bin-size sizes the voxels of pi_g's shaping, which "
                                      "--goal-reward her (pi_g_shaping none) leaves out")

    def resolved(self, horizon: int | None = None) -> ExploreConfig:
        """A validated copy with the default budget filled in: on a discrete env its own (Table 3);
        on a goal env of ``horizon`` steps 1,000 episodes (without a horizon the budget stays as
        given: None, the env's, filled in when it runs)."""
        if not is_goal_env(self.env):
            return super().resolved()
        self.validate()
        if self.steps is not None or horizon is None:
            return dataclasses.replace(self)
        return dataclasses.replace(self, steps=GOAL_EXPLORE_EPISODES * horizon)


def env_reads(config, name: str) -> bool:
    """Whether a run on the env of ``config`` (a config, or a saved one's dict) reads its field
    ``name`` (``GOAL_ONLY``, ``DISCRETE_ONLY``: a setting of the other kind of env is none of its
    runs')."""
    saved = isinstance(config, dict)
    found = (ExploreConfig if saved else type(config)).__dataclass_fields__.get(name)
    runs = found.metadata.get("runs") if found is not None else None
    env = str(config.get("env", "")) if saved else config.env
    return runs is None or ("ddpg" if is_goal_env(env) else "acer") in runs


def refuse_others(config, learner: str) -> None:
    """Refuse, in one line, a setting of the other envs' runs (``GOAL_ONLY``, ``DISCRETE_ONLY``)
    given away from its default: on a maze a goal env's voxels, on a goal env Mario's reward."""
    for f in dataclasses.fields(config):
        runs = f.metadata.get("runs")
        if runs is None or learner in runs:
            continue
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if getattr(config, f.name) != default:
            raise NoveltyPursuitError(f"{flag(f.name)} is a setting of {'goal envs' if 'ddpg' in runs else 'discrete envs'}"
                                      f"; {config.env} has none")


@dataclass
class TrainConfig(RunSettings):
    method: str = field(default="vanilla", metadata={"help": ", ".join(TRAIN_METHODS)})
    checkpoint_interval: int = field(default=50_000, metadata=number(
        "environment steps between checkpoints (each also a point --resume continues from)", 1, STEPS_MAX))
    eval_interval: int = field(default=10_000, metadata=number(
        "environment steps between evaluations", 1, STEPS_MAX))
    eval_episodes: int = field(default=5, metadata=number(
        "episodes per periodic evaluation of the reported policy", 1, 10**6))
    final_eval_episodes: int = field(default=20, metadata=number(
        "episodes of the final evaluation, reported with a 95% bootstrap confidence interval", 1, 10**6))
    eval_greedy: bool = field(default=False, metadata={
        "help": "evaluate the most probable action instead of sampling from the policy"})
    overlap: bool = field(default=False, metadata={"help": (
        "the envs collect the next rollout, in a worker thread, while the learners update on this one, with the "
        "policy as it was when the update began: one rollout of lag, which ACER's stored behaviour probabilities "
        "correct for (pi_e's rollouts lag; pi_g's do not, since pi_g learns on its own turns alone); the same "
        "numbers for a seed, and resumable; pays where a second core is free (docs/performance.md)")})
    pursuit: NoveltyPursuitConfig = field(default_factory=NoveltyPursuitConfig)
    learner: ACERConfig = field(default_factory=ACERConfig)  # ACER's hyperparameters (Table 3)

    METHODS: typing.ClassVar[tuple[str, ...]] = TRAIN_METHODS

    def explore_config(self) -> ExploreConfig:
        """The same settings as explore takes them (train's own, its evaluations', dropped)."""
        return ExploreConfig(**{f.name: getattr(self, f.name) for f in dataclasses.fields(ExploreConfig)
                                if hasattr(self, f.name)})


# --- per-env presets -----------------------------------------------------------------------

def with_preset(config, keep: typing.Iterable[str] = ()):
    """``config`` with its env's preset (``env_preset``) in every setting not named in ``keep``
    (dotted names such as ``"learner.num_envs"``, ``"run.overlap"`` for the run's own: what the user
    set themselves)."""
    keep = set(keep)
    changes = {}
    for part, values in env_preset(config.env).items():
        wanted = {k: v for k, v in values.items() if f"{part}.{k}" not in keep}
        if part == "run":  # the run's own settings, where its config has them (train's, not explore's)
            changes.update({k: v for k, v in wanted.items() if hasattr(config, k)})
        else:
            changes[part] = dataclasses.replace(getattr(config, part), **wanted)
    return dataclasses.replace(config, **changes) if changes else config
