"""The runs' configs, one per command (``ExploreConfig``, ``TrainConfig``), on every env: the run's
part, the method's (novelty-pursuit's settings, ``pursuit/config.py``), the learner's (ACER's,
Table 3, or DDPG's, A.5) and the four-sphere task's (``goal_config.py``); the one list of methods;
the named variants are in ``variants.py``. Each numeric
field declares its range (``options.number``), each choice its choices, so ``validate``
checks everything by construction. The paper's values are the defaults except where
measurement here says otherwise; the docs give the measurements.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.pursuit.goal_rewards import GOAL_ENV_SHAPINGS
from novelty_pursuit.pursuit.goal_selection import check_goal_selection
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.learners.ddpg import DDPGConfig
from novelty_pursuit.options import STEPS_MAX, choice, flag, number
from novelty_pursuit.registry import (DEFAULT_BIN_SIZE, MARIO_REWARD, MARIO_REWARDS, SPHERES, VECTOR_ENVS,
                                      default_steps,
                                      discrete_task, env_preset, is_goal_env, is_mario, kind_of)
from novelty_pursuit.goal_config import (ENV_KWARGS_HELP, GOAL_EXPLORE_EPISODES, GOAL_EXPLORE_READS, GOAL_PURSUIT,
                                         GOAL_RND_INPUTS, GOAL_TRAIN_READS, SphereTaskConfig, check_env_kwargs)
from novelty_pursuit.pursuit.config import NoveltyPursuitConfig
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

    @staticmethod
    def learner_type(env: str) -> type:
        """The learner part of a run on ``env``: ACER's on a discrete env, DDPG's on a goal env."""
        return ACERConfig if trains(env) == "acer" else DDPGConfig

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


GOAL_ENV_METHODS, GOAL_TRAIN_METHODS = methods("goal explore"), methods("goal train")


def trains(env) -> str:
    """What a run on ``env`` learns with (``EnvKind.trains``): "acer", "ddpg" (the sphere task's
    Figure 4 methods; explore's pi_g on a goal env) or "her"; a name no kind claims is read as a
    discrete env's (its checks refuse it)."""
    kind = kind_of(env) if isinstance(env, str) else None
    return kind.trains if kind is not None else "acer"


def validate_goal_pursuit(config) -> None:
    """What a goal env allows of novelty-pursuit's settings (each checked by ``validate``)."""
    check_goal_selection(config.pursuit.goal_selection, config.method, ("novelty-pursuit",))
    if config.pursuit.rnd_inputs not in GOAL_RND_INPUTS:
        raise NoveltyPursuitError(f"--rnd-inputs {config.pursuit.rnd_inputs}: on a goal env RND scores the achieved "
                                  f"goal: {', '.join(GOAL_RND_INPUTS)}")


def learner_for(config, learner: type) -> None:
    """Refuse a learner part other than the one the env's kind learns with."""
    if not isinstance(config.learner, learner):
        raise NoveltyPursuitError(f"on {config.env} the learner part is {learner.__name__}, not "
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
            self.learner = self.learner_type(self.env)()
        if goal and self.bin_size is None:
            self.bin_size = DEFAULT_BIN_SIZE
        if goal and self.method == "random":  # no pi_g to shape: its runs are the same whatever the default
            self.pi_g_shaping, self.shaping_bin_size = "none", None

    @classmethod
    def from_dict(cls, data: dict):
        """As ``RunRecord.from_dict``; explore on a goal env writes the goal space it measured in (its
        fixed bounds, a description of the env, not a setting) beside the settings in config.json."""
        return super().from_dict({k: v for k, v in data.items() if k != "goal_space"})

    def validate(self) -> None:
        learner_for(self, self.learner_type(self.env))
        refuse_others(self, trains(self.env))
        if not is_goal_env(self.env):
            return super().validate()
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
    return runs is None or trains(str(config.get("env", "")) if saved else config.env) in runs


# what each kind of run is (``EnvKind.trains``), for a refusal of a setting it does not read
RUNS_OF = {"acer": "a run with ACER on {env}", "ddpg": "a run with DDPG on {env}",
           "her": "DDPG + HER on {env}'s own goals"}


def refuse_others(config, learner: str) -> None:
    """Refuse, in one line, a setting of the other envs' runs (``GOAL_ONLY``, ``DISCRETE_ONLY``)
    given away from its default: on a maze a goal env's voxels, on a goal env Mario's reward."""
    for f in dataclasses.fields(config):
        runs = f.metadata.get("runs")
        if runs is None or learner in runs:
            continue
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if getattr(config, f.name) != default:
            shown = f.name if dataclasses.is_dataclass(default) or f.name == "task" else flag(f.name)
            raise NoveltyPursuitError(f"{shown}: {RUNS_OF[learner].format(env=config.env)} reads no such setting")


# what a train run on each kind of env (``EnvKind.trains``) takes where its config leaves a setting
# out: a discrete env's Table 3 budget (``resolved``) and evaluations; the sphere task's (the paper
# gives no budget for it, docs/methods.md); DDPG + HER's on an env's own goals (baselines' epochs)
TRAIN_DEFAULTS = {
    "acer": {"method": "vanilla", "eval_interval": 10_000, "eval_episodes": 5, "checkpoint_interval": 50_000},
    "ddpg": {"method": "novelty-pursuit", "steps": 50_000, "eval_interval": 5_000, "eval_episodes": 8,
             "checkpoint_interval": 10_000, "bin_size": DEFAULT_BIN_SIZE},
    "her": {"method": "ddpg+her", "steps": 10_000},
}
EVALUATED = {"runs": ("acer", "ddpg")}  # field metadata: what DDPG + HER's epochs fix themselves
SPHERE_ONLY = {"runs": ("ddpg",)}


@dataclass
class TrainConfig(RunSettings):
    """``train``'s one config, on every env: the run's part (the env, budget, seed, evaluations and
    checkpoints; a discrete env's step limit, Mario's reward, where its copies step, greedy
    evaluation and overlap; a goal env's keyword arguments and voxels), the method's part
    (``method``, ``pursuit``), the learner part the env's kind learns with (``ACERConfig`` on a
    discrete env, Table 3; ``DDPGConfig`` on a goal env, A.5) and the four-sphere task's part
    (``task``). What a run on ``env`` reads is what its kind of env reads (``EnvKind.trains``):
    on a goal env ``gym:ID`` DDPG + HER on the env's own goals, with neither pursuit nor task.
    A setting left out (None) is the env's (``TRAIN_DEFAULTS``)."""

    steps: int | None = field(default=None, metadata=number(
        "environment steps; default Table 3's (200K Empty Room, 500K Four Rooms), about 1,000 episodes on a "
        "custom maze, 50K on the sphere task (the paper gives none), 10K for DDPG + HER on a goal env's own goals "
        "(whole cycles of one episode per env)", 1, STEPS_MAX))
    method: str | None = field(default=None, metadata={"help": ", ".join(TRAIN_METHODS), "shown": "vanilla"})
    checkpoint_interval: int | None = field(default=None, metadata=number(
        "environment steps between checkpoints (each also a point --resume continues from)", 1, STEPS_MAX,
        shown="50000; 10000 on the sphere task", **EVALUATED))
    eval_interval: int | None = field(default=None, metadata=number(
        "environment steps between evaluations", 1, STEPS_MAX, shown="10000; 5000 on the sphere task", **EVALUATED))
    eval_episodes: int | None = field(default=None, metadata=number(
        "episodes per periodic evaluation of the reported policy (a goal env's rounded up to its envs)", 1, 10**6,
        shown="5; 8 on the sphere task", **EVALUATED))
    final_eval_episodes: int = field(default=20, metadata=number(
        "episodes of the final evaluation, reported with a 95% bootstrap confidence interval", 1, 10**6,
        **EVALUATED))
    eval_greedy: bool = field(default=False, metadata={
        "help": "evaluate the most probable action instead of sampling from the policy", **DISCRETE_ONLY})
    overlap: bool = field(default=False, metadata={"help": (
        "the envs collect the next rollout, in a worker thread, while the learners update on this one, with the "
        "policy as it was when the update began: one rollout of lag, which ACER's stored behaviour probabilities "
        "correct for (pi_e's rollouts lag; pi_g's do not, since pi_g learns on its own turns alone); the same "
        "numbers for a seed, and resumable; pays where a second core is free (docs/performance.md)"),
        **DISCRETE_ONLY})
    env_kwargs: dict = field(default_factory=dict, metadata={"help": ENV_KWARGS_HELP, "check": check_env_kwargs,
                                                             **GOAL_ONLY})
    bin_size: float | None = field(default=None, metadata=number(
        "side of the voxels that key the queue", 0, None, lo_open=True, **SPHERE_ONLY))
    pursuit: NoveltyPursuitConfig | None = field(default=None, metadata={
        "reads": {"ddpg": GOAL_TRAIN_READS, "her": ()}})
    learner: ACERConfig | DDPGConfig | None = None
    task: SphereTaskConfig | None = field(default=None, metadata=SPHERE_ONLY)

    METHODS: typing.ClassVar[tuple[str, ...]] = TRAIN_METHODS

    def __post_init__(self):
        runs = trains(self.env)
        for name, value in TRAIN_DEFAULTS[runs].items():
            if getattr(self, name) is None:
                setattr(self, name, value)
        if self.pursuit is None and runs != "her":  # DDPG + HER has no novelty-pursuit
            self.pursuit = NoveltyPursuitConfig(**GOAL_PURSUIT) if runs == "ddpg" else NoveltyPursuitConfig()
        if self.learner is None:
            self.learner = self.learner_type(self.env)()
        if self.task is None and self.env == SPHERES:
            self.task = SphereTaskConfig()

    @classmethod
    def from_dict(cls, data: dict):
        """As ``RunRecord.from_dict``; DDPG + HER's config.json also records what it derived (the
        discount, horizon, epochs and goal space), which are no settings."""
        return super().from_dict({k: v for k, v in data.items() if k not in ("gamma", "horizon", "epochs", "goal_space")})

    def validate(self) -> None:
        runs = trains(self.env)
        learner_for(self, self.learner_type(self.env))
        refuse_others(self, runs)
        if runs == "acer":
            return super().validate()
        if runs == "her":
            if self.method != "ddpg+her":
                raise NoveltyPursuitError(f"method {self.method!r}: on {self.env} train runs DDPG + HER on the env's "
                                          "own goals, its one method ddpg+her")
            if self.pursuit is not None:
                raise NoveltyPursuitError(f"on {self.env} DDPG + HER has no novelty-pursuit settings (pursuit)")
            RunConfig.validate(self)
            return self.learner.refuse_env_return_options("DDPG + HER")
        if self.method not in GOAL_TRAIN_METHODS:
            raise NoveltyPursuitError(f"unknown method {self.method!r}; known: {', '.join(GOAL_TRAIN_METHODS)}")
        RunConfig.validate(self)
        validate_goal_pursuit(self)
        if self.task.pi_e_leads and self.method != "novelty-pursuit":
            raise NoveltyPursuitError(f"pi_e_leads is novelty-pursuit's (pi_e leads pi_g's episodes); {self.method} "
                                      "has no pi_g")

    def resolved(self) -> TrainConfig:
        if trains(self.env) == "acer":
            return super().resolved()
        self.validate()
        return self

    def pi_e_ddpg(self) -> DDPGConfig:
        """The sphere task's pi_e's DDPG settings (``SphereTaskConfig.pi_e_ddpg``)."""
        return self.task.pi_e_ddpg(self.learner)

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
