"""The envs a run can name, one entry per kind: how a name is recognised, whose numbers a run
of it makes (``version.NUMBERS_SINCE``), which learner acts in it, what an episode's success
is there, its default budget and step limit (Table 3, A.3, A.5) and the settings it takes in
place of the mazes' (Table 3's SuperMarioBros column, A.5).

Loading this module imports no env, no learner and no gymnasium: what needs an env (a layout
file's size, an unknown gym id) is looked up when asked, by the functions below.

Names: the paper's mazes (``empty-room``, ``four-rooms``), ``maze:PATH`` for any ASCII layout
file (``envs/layout.py``), Section 5's SuperMarioBros levels (``mario-1-1`` ...), ``minigrid:ID``
for any registered MiniGrid env (``envs/minigrid_env.py``), the four-sphere FetchReach task
(``fetch-reach-spheres``) and ``gym:ID`` for any goal-based gymnasium env (``envs/goal_env.py``).
A new kind of env is one entry of ``KINDS`` and the module its ``task`` names.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from typing import Callable

from novelty_pursuit.errors import NoveltyPursuitError

MAZE_PREFIX = "maze:"
GOAL_ENV_PREFIX = "gym:"
MINIGRID_PREFIX = "minigrid:"


@dataclass(frozen=True)
class MazeSpec:
    name: str
    gym_id: str
    layout_file: str
    max_steps: int  # A.3: 190 for Empty Room, 500 for Four Rooms
    steps: int  # Table 3: total training steps, 200K and 500K
    summary: str


PAPER_MAZES = {
    "empty-room": MazeSpec(
        "empty-room", "NoveltyPursuit/EmptyRoom-v0", "empty-room.txt", 190, 200_000,
        "17x17 open room, start top-left, exit bottom-right (Section 5, A.3)",
    ),
    "four-rooms": MazeSpec(
        "four-rooms", "NoveltyPursuit/FourRooms-v0", "four-rooms.txt", 500, 500_000,
        "17x17 four rooms joined by four doors, start top-left, exit bottom-right (A.3)",
    ),
}
# Section 5's MuJoCo task (envs/fetch_spheres.py; needs the fetch extra only when made)
FETCH_SPHERES_ID = "NoveltyPursuit/FetchReachSpheres-v0"
SPHERES = "fetch-reach-spheres"  # its name on the command line; the options of its own check it
# Goal envs by the names the CLI lists; any other goal env is gym:ID
GOAL_ENV_NAMES = {SPHERES: FETCH_SPHERES_ID}
# Section 5's SuperMarioBros levels (envs/mario.py; needs the mario extra only when made)
MARIO_LEVELS = ("1-1", "1-2", "1-3")
MARIO_REWARDS = ("clip", "score", "raw")  # the reward's readings (envs/mario.py, mario_reward)
MARIO_REWARD = "score"  # the default reading since 0.5.0 (0.4.0: clip); docs/environments.md, "The reward"
MARIO_MAX_STEPS = 800  # A.3
MARIO_STEPS = 18_000_000  # Table 3's training steps
MARIO_NAMES = {f"mario-{level}": f"NoveltyPursuit/SuperMarioBros-{level}-v0" for level in MARIO_LEVELS}
# A.5: the bonus weight beta on SuperMarioBros, per level
MARIO_BONUS_COEF = {"1-1": 1.0, "1-2": 0.1, "1-3": 1.0}
DEFAULT_BIN_SIZE = 0.05  # goal envs' voxels: Fetch's success radius


@dataclass(frozen=True)
class EnvKind:
    """What every run on an env of this kind shares: one entry of the registry."""

    name: str  # in messages: "maze", "SuperMarioBros level", "goal env"
    numbers: str  # whose numbers its runs make: its key of version.NUMBERS_SINCE
    actions: str  # "discrete" (ACER: mazes, MiniGrid, Mario) or "continuous" (DDPG, A.5)
    success: str  # what a successful episode reaches: "exit", "flag", "spheres" or "goal"
    claims: Callable[[str], bool]  # whether a name is of this kind
    # what ``train`` runs there: "acer", every method with ACER (Table 3); "ddpg", Figure 4's
    # methods with DDPG on the env's own reward (A.5); "her", DDPG + HER on its desired goals
    trains: str
    # "module:function" that makes a discrete env's adapter (envs/task.py) from (name, max_steps,
    # mario_reward), imported when asked; None for the goal envs, whose adapter is goal_env.py's
    task: str | None = None

    @property
    def continuous(self) -> bool:
        return self.actions == "continuous"


def _is_fetch_id(env: str) -> bool:
    return env.startswith(GOAL_ENV_PREFIX) and gym_id(env).split("/")[-1].startswith("Fetch")


KINDS = (
    EnvKind("maze", "mazes", "discrete", "exit", lambda env: env in PAPER_MAZES or env.startswith(MAZE_PREFIX), "acer",
            task="novelty_pursuit.envs:maze_task"),
    EnvKind("SuperMarioBros level", "mario", "discrete", "flag", lambda env: env in MARIO_NAMES, "acer",
            task="novelty_pursuit.envs.mario:mario_task"),
    EnvKind("MiniGrid env", "minigrid", "discrete", "goal", lambda env: env.startswith(MINIGRID_PREFIX), "acer",
            task="novelty_pursuit.envs.minigrid_env:minigrid_task"),
    # the four-sphere task: its own rewards (+1 a sphere) and no desired goal: Figure 4's methods
    EnvKind("four-sphere task", "fetch", "continuous", "spheres", lambda env: env in GOAL_ENV_NAMES, "ddpg"),
    # the Fetch robotics envs: 50-step episodes and a declared distance_threshold
    EnvKind("goal env", "fetch", "continuous", "goal", _is_fetch_id, "her"),
    EnvKind("goal env", "goal-envs", "continuous", "goal", lambda env: env.startswith(GOAL_ENV_PREFIX), "her"),
)


def known_names() -> str:
    return ", ".join([*PAPER_MAZES, "maze:PATH", *GOAL_ENV_NAMES, "gym:ID", "minigrid:ID", *MARIO_NAMES])


def kind_of(env: str) -> EnvKind | None:
    """The kind of a name (the first entry that claims it), or None for a name none claims."""
    if not isinstance(env, str):
        return None
    return next((kind for kind in KINDS if kind.claims(env)), None)


def env_kind(env: str) -> EnvKind:
    """As ``kind_of``; an unknown name is a one-line error."""
    kind = kind_of(env)
    if kind is None:
        raise NoveltyPursuitError(f"unknown environment {env!r}; known: {known_names()}")
    return kind


def is_goal_env(env: str) -> bool:
    """A goal env, by name or ``gym:ID``: continuous actions, DDPG's learners (A.5)."""
    kind = kind_of(env)
    return kind is not None and kind.continuous


def is_mario(env: str) -> bool:
    return isinstance(env, str) and env in MARIO_NAMES


def env_module(env: str) -> str | None:
    """The module that gymnasium imports, which runs its code, before it makes the env of a
    ``gym:MODULE:ID`` or ``minigrid:MODULE:ID`` name (gymnasium's ``module:id`` form); None for
    every other name."""
    for prefix in (GOAL_ENV_PREFIX, MINIGRID_PREFIX):
        if isinstance(env, str) and env.startswith(prefix) and ":" in env[len(prefix):]:
            return env[len(prefix):].split(":", 1)[0]
    return None


def check_stored_env(env, given: str | None, where: str, must_equal: bool = True) -> None:
    """Refuse to run the env that a file names (``where``: a checkpoint, a run's config.json, a
    sweep file) where it names a module to import, unless the user gave that same name (``given``,
    their ``--env``): a file that came with a downloaded run must not run code. ``must_equal``:
    a ``given`` name that is not the file's is refused too (evaluate, train --resume)."""
    if must_equal and given is not None and given != env:
        raise NoveltyPursuitError(f"--env {given}: {where} is of the env {env!r}")
    module = env_module(env)
    if module is not None and given != env:
        raise NoveltyPursuitError(f"{where} names the env {env!r}, which makes gymnasium import the module "
                                  f"{module!r} (running its code); if you trust it, give the same name: --env {env}")


def gym_id(env: str) -> str:
    """The gymnasium id behind a goal env's name."""
    return GOAL_ENV_NAMES.get(env, env[len(GOAL_ENV_PREFIX):] if env.startswith(GOAL_ENV_PREFIX) else env)


def default_steps(env: str) -> int:
    """A discrete env's default step budget: Table 3's for the paper's mazes and Mario, else the
    rule of ``layout.default_step_budget`` for the env's step limit (about 1,000 episodes, as the
    paper's budgets are)."""
    if env in PAPER_MAZES:
        return PAPER_MAZES[env].steps
    if env in MARIO_NAMES:
        return MARIO_STEPS
    from novelty_pursuit.envs.layout import default_step_budget

    return default_step_budget(discrete_task(env).episode_limit)


def env_preset(env: str) -> dict[str, dict]:
    """The settings a discrete env takes in place of the mazes' defaults, as nested dicts
    (``{"learner": {...}, "pursuit": {...}, "run": {...}}``, the learner ACER, ``run`` the run config's own); empty for
    the mazes."""
    if env not in MARIO_NAMES:
        return {}
    return {
        # Table 3's SuperMarioBros column: 8 envs, constant lr 2.5e-4, entropy 0.10 (Mario's clipped
        # rewards are of order 1 a step, so Table 3's entropy weight is not the mazes' problem)
        # and baselines' replay sizes, 50,000 and 10,000 transitions per env (paper.py)
        "learner": {"num_envs": 8, "learning_rate": 2.5e-4, "lr_schedule": "constant", "entropy_coef": 0.10,
                    "buffer_size": 400_000, "replay_start": 80_000},
        # Table 3: queue of 20; A.5: pi_g's env-reward weight 2 and reward shaping (Eq. 3), the bonus's
        # beta per level; A.4: RND's CNN on the frames (the newest, as Burda et al. on Mario)
        "pursuit": {"queue_size": 20, "env_reward_weight": 2.0, "bonus_coef": MARIO_BONUS_COEF[env[len("mario-"):]],
                    "goal_reward": "shaping", "rnd_inputs": "frame"},
        # the emulators collect beside the learners' updates: 1.3-1.55x the steps/s of one run on
        # 2 cores, 1.1x a two-run grid's (docs/performance.md, "--overlap")
        "run": {"overlap": True},
    }


VECTOR_ENVS = ("sync", "subprocess")  # where a discrete env's copies step (envs/vector.py)


def discrete_task(env: str, max_steps: int | None = None, mario_reward: str = MARIO_REWARD):
    """The adapter of a discrete-action env (``envs/task.py``), made by its kind's ``task`` when
    asked: an unknown name, a goal env or a malformed layout file is a one-line error."""
    kind = env_kind(env)
    if kind.task is None:
        raise NoveltyPursuitError(
            f"{env} is a {kind.name} with continuous actions; this command runs ACER on the mazes, MiniGrid and "
            "SuperMarioBros: on a goal env use explore, train or reproduce fig4 (DDPG, docs/methods.md)")
    return _made_task(kind.task, env, max_steps, mario_reward, _file_stamp(env))


@functools.lru_cache(maxsize=64)
def _made_task(task: str, env: str, max_steps: int | None, mario_reward: str, stamp):
    """A run asks for its env's adapter several times (its config's checks, its budget, its
    envs, its evaluator): made once, and again only when a layout file changed (``stamp``).
    A refusal is raised anew each time (a cache keeps no exception)."""
    import importlib

    module, function = task.split(":")
    return getattr(importlib.import_module(module), function)(env, max_steps, mario_reward)


def _file_stamp(env: str):
    """What tells a layout file's versions apart: its size and modification time."""
    if not env.startswith(MAZE_PREFIX):
        return None
    try:
        stat = os.stat(env[len(MAZE_PREFIX):])
    except OSError:
        return None  # the adapter's own reading of the path gives the one-line error
    return stat.st_mtime_ns, stat.st_size
