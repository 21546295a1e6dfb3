"""The runs' settings: novelty-pursuit's (A.5), the explore and train configs that hold them with
a learner's (ACER's, Table 3, in ``learners/acer.py``; DDPG's, A.5 and baselines' HER, in
``learners/ddpg.py``), and the goal envs' explore, train and DDPG + HER configs. Each numeric
field declares its range (``options.number``), each choice its choices, so ``validate``
checks everything by construction. The paper's values are the defaults except where
measurement here says otherwise; the docs give the measurements.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field

from novelty_pursuit.bonus import BONUS_INPUTS
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.goal_distance import DISTANCES
from novelty_pursuit.goal_rewards import GOAL_ENV_SHAPINGS, GOAL_REWARDS, HER_FUTURES, HER_UNITS
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.learners.ddpg import DDPGConfig
from novelty_pursuit.networks import GOAL_INPUTS
from novelty_pursuit.novelty import RND_INPUTS
from novelty_pursuit.options import SEED_MAX, STEPS_MAX, check, choice, number
from novelty_pursuit.registry import (DEFAULT_BIN_SIZE, MARIO_REWARD, MARIO_REWARDS, VECTOR_ENVS, default_steps,
                                      discrete_task, env_preset, is_mario)
from novelty_pursuit.version import __version__

TRAIN_METHODS = ("vanilla", "bonus", "novelty-pursuit")


EXPLORE_METHODS = (
    "random", "bonus", "novelty-pursuit", "novelty-pursuit-planning-oracle",
    "novelty-pursuit-counts-oracle", "novelty-pursuit-oracles",
)


@dataclass
class NoveltyPursuitConfig:
    """The parts of novelty-pursuit the paper fixes (A.5) or leaves open (docs/exploration.md)."""

    goal_reward: str = field(default="shaping", metadata=choice(
        "pi_g's goal reward: " + ", ".join(GOAL_REWARDS) + " (A.5 uses shaping, Eq. 3)", GOAL_REWARDS))
    queue_size: int = field(default=100, metadata=number("priority queue capacity (Table 3)", 1, 10**6))
    temperature: float = field(default=0.5, metadata=number(
        "softmax temperature over the queue's standardised novelty (footnote 4)", 0, None, lo_open=True))
    goal_epsilon: float = field(default=1.0, metadata=number(
        "success when d(ag, g) < epsilon (a cell)", 0, None, lo_open=True))
    goal_distance: str = field(default="experience", metadata=choice(
        "d(ag, g): " + ", ".join(DISTANCES) + " ('experience': shortest path over the experienced "
        "transitions, docs/exploration.md; the paper's example is l2)", DISTANCES))
    goal_input: str = field(default="both", metadata=choice(
        "how pi_g's network sees g: " + ", ".join(GOAL_INPUTS) + " ('absolute' its coordinates, "
        "'relative' g - ag, 'both')", GOAL_INPUTS))
    goal_entropy_coef: float = field(default=0.10, metadata=number(
        "pi_g's entropy weight (Table 3), apart from ACER's --entropy-coef: pi_g's shaping rewards are "
        "of order 1 a step, the mazes' environment rewards of order 1/190 (docs/training.md)", 0))
    env_reward_weight: float = field(default=1.0, metadata=number(
        "weight of env reward in pi_g's reward (A.5)", 0))
    her_future: str = field(default="episode", metadata=choice(
        "with --goal-reward her: relabelled goals come from later in the 'episode' or the 'segment'", HER_FUTURES))
    her_unit: str = field(default="piece", metadata=choice(
        "with --goal-reward her: one relabelled goal per episode 'piece' of a replayed segment, or per "
        "'step' with Retrace's trace cut where the goal changes (docs/exploration.md)", HER_UNITS))
    her_relabel_prob: float = field(default=0.8, metadata=number(
        "with --goal-reward her: chance a replayed episode piece gets a future achieved goal (HER's k=4)", 0, 1))
    rnd_learning_rate: float = field(default=5e-4, metadata=number(
        "RND predictor Adam learning rate (A.5)", 0, None, lo_open=True))
    rnd_inputs: str = field(default="position-onehot", metadata=choice(
        "what RND scores: " + ", ".join(RND_INPUTS) + " ('position-onehot': the achieved goal, one one-hot "
        "vector per coordinate, 0.4.0's default; 'position': its coordinates, 0.3.0's; 'image+position': "
        "what the policy sees, as A.4; 'frame': a frame stack's newest frame through RND's CNN, A.4 on Mario; "
        "docs/exploration.md, Figure 7)", RND_INPUTS))
    bonus_coef: float = field(default=0.1, metadata=number("bonus method: weight beta of the RND bonus (A.5)", 0))
    bonus_inputs: str = field(default="observation", metadata=choice(
        "bonus method: what its RND reads: 'observation', the policy's (a maze's image and coordinates, A.3, "
        "A.4; SuperMarioBros' newest frame), the paper's bonus; or 'achieved-goal', novelty-pursuit's --rnd-inputs "
        "(ours, the named variant bonus-achieved-goal; before 0.6.0 the only bonus)", BONUS_INPUTS))

    def validate(self) -> None:
        check(self)


# Named variants: a method plus settings, reported as a row (and run folder) of its own by
# reproduce, report and sweep. The settings are fields of the config's ``pursuit`` part (ACER
# envs) or of the config itself (goal envs), whichever holds them.
NAMED_VARIANTS = {
    # the bonus baseline with RND on novelty-pursuit's achieved goal (ours; 0.5.0's bonus)
    "bonus-achieved-goal": ("bonus", {"bonus_inputs": "achieved-goal"}),
}


# the rows of reproduce's grids: the paper's methods, each named variant beside the method it varies
TABLE1_ROWS = ("random", "bonus", "bonus-achieved-goal", *EXPLORE_METHODS[2:])
FIG4_ROWS = ("vanilla", "bonus", "bonus-achieved-goal", "novelty-pursuit")


def variant_method(label: str) -> str:
    """The method a row's label runs: a named variant's method, else the label itself."""
    return NAMED_VARIANTS[label][0] if isinstance(label, str) and label in NAMED_VARIANTS else label


def with_variant(config, label: str):
    """``config`` running ``label``: a method, or a named variant's method and settings."""
    if not isinstance(label, str) or label not in NAMED_VARIANTS:
        return dataclasses.replace(config, method=label)
    method, settings = NAMED_VARIANTS[label]
    part = config.pursuit if hasattr(config, "pursuit") and all(hasattr(config.pursuit, k) for k in settings) \
        else None
    if part is not None:
        return dataclasses.replace(config, method=method, pursuit=dataclasses.replace(part, **settings))
    return dataclasses.replace(config, method=method, **settings)


def variant_label(config: dict) -> str:
    """A saved config's row label: the named variant it runs, else its method."""
    for label, (method, settings) in NAMED_VARIANTS.items():
        holder = config.get("pursuit") if isinstance(config.get("pursuit"), dict) and \
            all(k in config["pursuit"] for k in settings) else config
        if config.get("method") == method and all(holder.get(k) == v for k, v in settings.items()):
            return label
    return str(config.get("method"))


class RunRecord:
    """How a run's settings are written into its folder and checkpoints and read back: the
    settings and the version that ran them (``reproduce`` reuses only its own), nested
    settings (ACER's, DDPG's, ...) rebuilt from their own dicts."""

    def to_dict(self) -> dict:
        return {**dataclasses.asdict(self), "version": __version__}

    @classmethod
    def from_dict(cls, data: dict):
        """The config ``to_dict`` wrote (the version it names is not a setting)."""
        data = {k: v for k, v in data.items() if k != "version"}
        hints = typing.get_type_hints(cls)
        try:
            nested = {f.name: hints[f.name](**data.get(f.name, {})) for f in dataclasses.fields(cls)
                      if dataclasses.is_dataclass(hints[f.name])}
            return cls(**{**data, **nested})
        except TypeError as exc:
            raise NoveltyPursuitError(f"config does not match this version of novelty-pursuit: {exc}") from None


DEVICE_HELP = ("torch device of the networks: cpu (the default), or cuda or cuda:N where this machine has one; "
               "same-seed and resume bit-identity are promised on cpu (docs/performance.md)")


def device_field():
    return field(default="cpu", metadata={"help": DEVICE_HELP, "check": check_device})


def check_device(name: str) -> None:
    """``--device``: a torch device this machine has (nothing needs one but the CPU)."""
    import torch

    try:
        device = torch.device(name)
    except (RuntimeError, TypeError):
        raise NoveltyPursuitError(f"--device {name!r} is not a torch device: cpu, cuda or cuda:N") from None
    if device.type not in ("cpu", "cuda"):
        raise NoveltyPursuitError(f"--device {name!r}: cpu, cuda or cuda:N")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise NoveltyPursuitError(f"--device {name}: this machine's torch {torch.__version__} sees no CUDA device "
                                  "(--device cpu runs anywhere)")
    if device.type == "cuda" and (device.index or 0) >= torch.cuda.device_count():
        raise NoveltyPursuitError(f"--device {name}: this machine has {torch.cuda.device_count()} CUDA device(s)")


@dataclass
class RunSettings(RunRecord):
    """What explore and train configs share: the env, method (each config names its own,
    ``METHODS`` the accepted ones), budget, seed and step limit, the budget default and the
    checks of everything, nested settings included."""

    env: str = field(default="empty-room", metadata={"help": "empty-room, four-rooms or maze:PATH"})
    method: str = ""
    steps: int | None = field(default=None, metadata=number(
        "environment steps; default Table 3's (200K Empty Room, 500K Four Rooms), or about 1,000 episodes on a "
        "custom maze", 1, STEPS_MAX))
    seed: int = field(default=0, metadata=number("seed of networks, action sampling, replay and envs", 0, SEED_MAX))
    max_episode_steps: int | None = field(default=None, metadata=number(
        "episode step limit; default A.3's (190 Empty Room, 500 Four Rooms), or a custom maze's by its size "
        "(docs/environments.md)", 1, 10**7))
    torch_threads: int = field(default=1, metadata=number("PyTorch CPU threads (small nets run best on 1)", 1, 1024))
    mario_reward: str = field(default=MARIO_REWARD, metadata=choice(
        "SuperMarioBros' reward: score (Section 5: +1 when the game score rises, -1 on death; the default since "
        "0.5.0), clip (A.3's words read as the sign of the emulator's x-progress reward; 0.4.0's default), 50 on "
        "the flag in both, or raw (docs/mario.md)", MARIO_REWARDS))
    device: str = device_field()
    vector_env: str = field(default="sync", metadata=choice(
        "where the num_envs copies step: sync, in this process, or subprocess, one worker process each "
        "(pays where the env is slow and cores are spare, as SuperMarioBros on a many-core machine; the same "
        "numbers either way: docs/performance.md)", VECTOR_ENVS))

    METHODS: typing.ClassVar[tuple[str, ...]] = ()

    @classmethod
    def from_dict(cls, data: dict):
        """As ``RunRecord.from_dict``; a config written before 0.5.0 read Mario's reward as
        ``clip`` (its default then, and the only reading before the field existed)."""
        data = dict(data)
        if is_mario(data.get("env")):
            data.setdefault("mario_reward", "clip")
        else:  # the reading does not apply off Mario; 0.4.0 wrote its default, clip, there too
            data["mario_reward"] = MARIO_REWARD
        return super().from_dict(data)

    def resolved(self):
        """A validated copy with the env's default step budget (Table 3) filled in."""
        self.validate()
        steps = self.steps if self.steps is not None else default_steps(self.env)
        limit = discrete_task(self.env, self.max_episode_steps).episode_limit
        return dataclasses.replace(self, steps=steps, max_episode_steps=limit)

    def validate(self) -> None:
        if self.method not in self.METHODS:
            raise NoveltyPursuitError(f"unknown method {self.method!r}; known: {', '.join(self.METHODS)}")
        check(self)
        if self.mario_reward != MARIO_REWARD and not is_mario(self.env):
            raise NoveltyPursuitError(f"--mario-reward reads SuperMarioBros' reward; {self.env} has its own")
        task = discrete_task(self.env, self.max_episode_steps)  # unknown env or malformed layout
        if task.layout is None and "oracle" in self.method:
            raise NoveltyPursuitError(f"method {self.method!r} plans on a maze's map or counts its cells; {self.env} "
                                      "has no map")
        if self.method in ("novelty-pursuit-planning-oracle", "novelty-pursuit-oracles"):
            task.require_planner()  # a map whose doors its moves cannot open
        if task.network != "maze" and self.pursuit.rnd_inputs == "image+position":
            raise NoveltyPursuitError(f"--rnd-inputs image+position reads a maze's 7x7 view; on {self.env}: "
                                      "position-onehot, position or frame")
        if not task.frame_stack and self.pursuit.rnd_inputs == "frame":
            raise NoveltyPursuitError(f"--rnd-inputs frame scores the newest frame of a frame stack; {self.env}'s "
                                      "observation is none")
        self.pursuit.validate()
        self.acer.validate()



@dataclass
class ExploreConfig(RunSettings):
    method: str = field(default="novelty-pursuit", metadata={"help": ", ".join(EXPLORE_METHODS)})
    pursuit: NoveltyPursuitConfig = field(default_factory=NoveltyPursuitConfig)
    acer: ACERConfig = field(default_factory=ACERConfig)

    METHODS: typing.ClassVar[tuple[str, ...]] = EXPLORE_METHODS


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
    pursuit: NoveltyPursuitConfig = field(default_factory=NoveltyPursuitConfig)
    acer: ACERConfig = field(default_factory=ACERConfig)

    METHODS: typing.ClassVar[tuple[str, ...]] = TRAIN_METHODS

    def explore_config(self) -> ExploreConfig:
        return ExploreConfig(env=self.env, method=self.method, steps=self.steps, seed=self.seed,
                             max_episode_steps=self.max_episode_steps, torch_threads=self.torch_threads,
                             mario_reward=self.mario_reward, device=self.device, vector_env=self.vector_env,
                             pursuit=self.pursuit, acer=self.acer)



def check_spheres_in_goal(env: str, spheres_in_goal: bool) -> None:
    """``--spheres-in-goal`` belongs to the four-sphere task alone."""
    if spheres_in_goal and env != "fetch-reach-spheres":
        raise NoveltyPursuitError(f"--spheres-in-goal is the four-sphere task's option, not {env}'s")


def check_pi_e_learner(env: str, pi_e_learner: str | None) -> None:
    """``--pi-e-learner`` belongs to the four-sphere task, whose pi_e learns the env's reward."""
    if pi_e_learner is not None and env != "fetch-reach-spheres":
        raise NoveltyPursuitError(f"--pi-e-learner is the four-sphere task's option, not {env}'s")


# --- per-env presets -----------------------------------------------------------------------

def with_preset(config, keep: typing.Iterable[str] = ()):
    """``config`` with its env's preset (``env_preset``) in every setting not named in ``keep``
    (dotted names such as ``"acer.num_envs"``: what the user set themselves)."""
    keep = set(keep)
    changes = {}
    for part, values in env_preset(config.env).items():
        nested = getattr(config, part)
        wanted = {k: v for k, v in values.items() if f"{part}.{k}" not in keep}
        changes[part] = dataclasses.replace(nested, **wanted)
    return dataclasses.replace(config, **changes) if changes else config


# --- goal envs (docs/goal-envs.md): DDPG learners, A.5 ------------------------------------

GOAL_ENV_METHODS = ("random", "novelty-pursuit")  # explore on a goal env: the oracles need a maze's grid
GOAL_TRAIN_METHODS = ("vanilla", "bonus", "novelty-pursuit")
# the sphere task's learners of pi_e: DDPGConfig's changes for each (GoalTrainConfig.pi_e_learner)
PI_E_LEARNER_SETTINGS = {"paper": {}, "td3": {"twin_critics": True, "target_update": "step"}}
PI_E_LEARNERS = tuple(PI_E_LEARNER_SETTINGS)
# explore's pi_g on a goal env: A.5's DDPG + HER with its targets moved after every gradient step.
# Baselines' once-per-cycle Polyak step carries value one step back per cycle of episodes; behind
# walls a goal is a hundred steps away and pi_g, so starved, reaches fewer goals than random
# actions (ours: docs/goal-envs.md); --ddpg-target-update cycle gives baselines' schedule
PI_G_DDPG = {"target_update": "step"}
GOAL_RND_INPUTS = ("position-onehot", "position")
# novelty-pursuit's settings on a goal env where A.5 gives other values than on the mazes: RND on
# the achieved goal's coordinates, the bonus's beta 0.01 (FetchReach)
GOAL_PURSUIT = {"rnd_inputs": "position", "bonus_coef": 0.01}
# the flat settings of goal-env configs written before 0.6.4, now their ``pursuit`` part's
_FLAT_PURSUIT = {"queue_size": "queue_size", "temperature": "temperature", "rnd_learning_rate": "rnd_learning_rate",
                 "rnd_inputs": "rnd_inputs", "bonus_coef": "bonus_coef", "bonus_inputs": "bonus_inputs",
                 "pi_g_env_reward_weight": "env_reward_weight"}


def goal_pursuit_field():
    return field(default_factory=lambda: NoveltyPursuitConfig(**GOAL_PURSUIT), metadata={"help": (
        "novelty-pursuit's settings that a goal env reads: the queue's size and temperature, what RND scores "
        "and its learning rate, the bonus's beta and inputs, the env reward's weight in pi_g's reward")})


class GoalRunRecord(RunRecord):
    """A goal-env config as written: the shared pursuit settings in ``pursuit`` (configs written
    before 0.6.4 held them flat, and are read so)."""

    @classmethod
    def from_dict(cls, data: dict):
        data = dict(data)
        flat = {new: data.pop(old) for old, new in _FLAT_PURSUIT.items() if old in data}
        if flat:
            data["pursuit"] = {**GOAL_PURSUIT, **data.get("pursuit", {}), **flat}
        return super().from_dict(data)

    def validate_pursuit(self) -> None:
        self.pursuit.validate()
        if self.pursuit.rnd_inputs not in GOAL_RND_INPUTS:
            raise NoveltyPursuitError(f"--rnd-inputs {self.pursuit.rnd_inputs}: on a goal env RND scores the achieved "
                                      f"goal: {', '.join(GOAL_RND_INPUTS)}")


ENV_KWARGS_HELP = ("keyword arguments of the env's constructor, as gym.make(ID, **KWARGS) takes them (PointMaze: "
                   "maze_map, continuing_task, reward_type); recorded in the run's config")


def check_env_kwargs(value) -> None:
    """``--env-kwargs``: a JSON object of the env's own keyword arguments."""
    import json

    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise NoveltyPursuitError(f"--env-kwargs must be a JSON object of keyword arguments, got {value!r}")
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        raise NoveltyPursuitError("--env-kwargs must hold JSON values only (a run's config records them)") from None


def env_kwargs_field():
    return field(default_factory=dict, metadata={"help": ENV_KWARGS_HELP, "check": check_env_kwargs})


@dataclass
class HERConfig(RunRecord):
    env: str = field(default="gym:FetchReach-v4", metadata={"help": "a goal-based env, gym:ID"})
    env_kwargs: dict = env_kwargs_field()
    steps: int = field(default=10_000, metadata=number(
        "environment steps of collection, in whole cycles of one episode per env (tests not counted, as "
        "baselines counts them); a test after every n_cycles cycles and after the last", 1, STEPS_MAX))
    seed: int = field(default=0, metadata=number("seed of envs, networks and sampling", 0, SEED_MAX))
    torch_threads: int = field(default=1, metadata=number("torch CPU threads", 1, 256))
    device: str = device_field()
    ddpg: DDPGConfig = field(default_factory=DDPGConfig)

    def validate(self) -> None:
        check(self)
        self.ddpg.validate()
        self.ddpg.refuse_env_return_options("DDPG + HER")


GOAL_EXPLORE_EPISODES = 1_000  # explore's default budget on a goal env, as on a custom maze


@dataclass
class GoalExploreConfig(GoalRunRecord):
    env: str = field(default="gym:FetchReach-v4", metadata={"help": "a goal-based env, gym:ID"})
    env_kwargs: dict = env_kwargs_field()
    method: str = field(default="novelty-pursuit", metadata=choice("exploration method", GOAL_ENV_METHODS))
    steps: int | None = field(default=None, metadata=number(
        f"environment steps; default {GOAL_EXPLORE_EPISODES:,} episodes of the env's horizon (50K on FetchReach: "
        "pi_g's DDPG + HER needs most of them to learn, docs/goal-envs.md)", 1, STEPS_MAX))
    seed: int = field(default=0, metadata=number("seed of envs, networks and sampling", 0, SEED_MAX))
    torch_threads: int = field(default=1, metadata=number("torch CPU threads", 1, 256))
    device: str = device_field()
    bin_size: float = field(default=DEFAULT_BIN_SIZE, metadata=number(
        "side of the voxels that key the queue and bin the visited achieved goals", 0, None, lo_open=True))
    pi_g_shaping: str = field(default="none", metadata=choice(
        "pi_g's goal reward beside the env's: none (A.5: HER on the env's compute_reward), or experience: "
        "Eq. 3's shaping over the experienced paths between voxels of --shaping-bin-size, as on the grid mazes "
        "(ours, for goal envs with walls: docs/goal-envs.md)", GOAL_ENV_SHAPINGS))
    shaping_bin_size: float | None = field(default=None, metadata=number(
        "side of the voxels of pi_g_shaping experience; default the env's success threshold eps", 0, None,
        lo_open=True))
    pursuit: NoveltyPursuitConfig = goal_pursuit_field()
    ddpg: DDPGConfig = field(default_factory=lambda: DDPGConfig(**PI_G_DDPG))  # pi_g's

    def validate(self) -> None:
        check(self)
        self.validate_pursuit()
        self.ddpg.validate()
        self.ddpg.refuse_env_return_options("explore's pi_g")
        if self.shaping_bin_size is not None and self.pi_g_shaping == "none":
            raise NoveltyPursuitError("--shaping-bin-size sizes the voxels of --pi-g-shaping experience, which is off")

    @classmethod
    def from_dict(cls, data: dict):
        """As ``GoalRunRecord.from_dict``; explore writes the goal space it measured in (its fixed
        bounds, a description of the env, not a setting) beside the settings in config.json.
        Before 0.6.4 the top-level ``rnd_inputs`` was what RND scored, and ``pursuit`` held the
        mazes' default beside it."""
        data = {k: v for k, v in data.items() if k != "goal_space"}
        if "rnd_inputs" in data:  # explore on a goal env never read the bonus's beta
            data["pursuit"] = {**data.get("pursuit", {}), **GOAL_PURSUIT, "rnd_inputs": data.pop("rnd_inputs")}
        return super().from_dict(data)

    def resolved(self, horizon: int | None = None) -> GoalExploreConfig:
        """A validated copy with the default budget filled in for an env of ``horizon`` steps;
        without a horizon the budget stays as given (None: the env's, filled in when it runs)."""
        self.validate()
        if self.steps is not None or horizon is None:
            return dataclasses.replace(self)
        return dataclasses.replace(self, steps=GOAL_EXPLORE_EPISODES * horizon)


@dataclass
class GoalTrainConfig(GoalRunRecord):
    env: str = field(default="fetch-reach-spheres", metadata={"help": "a continuous env with an achieved goal"})
    env_kwargs: dict = env_kwargs_field()
    method: str = field(default="novelty-pursuit", metadata=choice("method", GOAL_TRAIN_METHODS))
    steps: int = field(default=50_000, metadata=number(
        "environment steps (the paper gives none for this task; docs/goal-envs.md)", 1, STEPS_MAX))
    seed: int = field(default=0, metadata=number("seed", 0, SEED_MAX))
    torch_threads: int = field(default=1, metadata=number("torch CPU threads", 1, 256))
    device: str = device_field()
    eval_interval: int = field(default=5_000, metadata=number("environment steps between evaluations", 1, STEPS_MAX))
    eval_episodes: int = field(default=8, metadata=number("episodes per evaluation (rounded up to num_envs)", 1, 10**6))
    final_eval_episodes: int = field(default=20, metadata=number(
        "episodes of the final evaluation, with a 95% bootstrap interval", 1, 10**6))
    checkpoint_interval: int = field(default=10_000, metadata=number(
        "environment steps between resume points (checkpoints/resume.pt, for --resume)", 1, STEPS_MAX))
    eval_start_jitter: float = field(default=0.08, metadata=number(
        "the sphere task's second final evaluation starts each episode with the gripper moved by a seeded offset "
        "uniform in +-this many metres per axis (never in training; the first, the paper's kind, starts where "
        "FetchReach does, so its deterministic episodes are all one); 0: none (docs/goal-envs.md)", 0, 0.2))
    bin_size: float = field(default=DEFAULT_BIN_SIZE, metadata=number(
        "side of the voxels that key the queue", 0, None, lo_open=True))
    pi_e_random_eps: float = field(default=0.0, metadata=number(
        "chance of a uniformly random action in pi_e's own interactions (Section 5.3: vanilla is DDPG with "
        "Gaussian action noise, and pi_e explores so in every method; pi_g keeps baselines' 0.3)", 0, 1))
    pi_e_action_l2: float = field(default=0.02, metadata=number(
        "pi_e's action penalty: baselines' 1.0 is sized for FetchReach's reward of -1 a step; the sphere "
        "task's step reward is -0.02, so 1.0 x 0.02 (with 1.0 pi_e learns to keep still; docs/goal-envs.md)", 0))
    pi_g_reads_pi_e: bool = field(default=False, metadata={"help": (
        "pi_g's replay also holds pi_e's episodes (desired goal: the goal each ended at, then HER), so pi_g "
        "learns to reach what pi_e reaches (ours; the paper does not say what pi_g learns from: docs/goal-envs.md)")})
    spheres_in_goal: bool = field(default=False, metadata={"help": (
        "the sphere task's achieved goal also holds the four sphere flags, so RND scores them and the queue's "
        "goals name them (ours, not the paper's: docs/goal-envs.md)")})
    pi_e_leads: int = field(default=0, metadata=number(
        "novelty-pursuit: each of pi_g's episodes first follows pi_e's deterministic policy for a number of "
        "steps drawn uniformly in 0..N, then pursues its goal from there (ours, not the paper's; 0: off, as "
        "the paper; docs/goal-envs.md)", 0, 10**6))
    pi_e_learner: str = field(default="paper", metadata=choice(
        "the learner of pi_e (and of vanilla and bonus, whose only learner it is): 'paper', A.5's DDPG as "
        "baselines runs it, or 'td3', the same with TD3's twin critics, target smoothing and delayed actor "
        "(--ddpg-twin-critics) and targets moved after every gradient step (--ddpg-target-update step), measured "
        "on scripted four-sphere data (ours: docs/goal-envs.md); pi_g keeps A.5's DDPG + HER", PI_E_LEARNERS))
    pursuit: NoveltyPursuitConfig = goal_pursuit_field()
    ddpg: DDPGConfig = field(default_factory=DDPGConfig)

    METHODS: typing.ClassVar[tuple[str, ...]] = GOAL_TRAIN_METHODS

    def pi_e_ddpg(self) -> DDPGConfig:
        """pi_e's DDPG settings: ``ddpg`` with the task's action penalty and random actions
        (``pi_e_action_l2``, ``pi_e_random_eps``) and ``pi_e_learner``'s changes."""
        learner = PI_E_LEARNER_SETTINGS[self.pi_e_learner]
        return dataclasses.replace(self.ddpg, action_l2=self.pi_e_action_l2, random_eps=self.pi_e_random_eps,
                                   **learner)

    def validate(self) -> None:
        check(self)
        self.validate_pursuit()
        self.ddpg.validate()
        check_spheres_in_goal(self.env, self.spheres_in_goal)
        if self.pi_e_leads and self.method != "novelty-pursuit":
            raise NoveltyPursuitError(f"pi_e_leads is novelty-pursuit's (pi_e leads pi_g's episodes); {self.method} "
                                      "has no pi_g")

    def make_kwargs(self) -> dict:
        """What the env is made with: ``env_kwargs`` and the sphere task's ``spheres_in_goal``."""
        return {**self.env_kwargs, **({"spheres_in_goal": True} if self.spheres_in_goal else {})}

    def resolved(self) -> GoalTrainConfig:
        self.validate()
        return self

