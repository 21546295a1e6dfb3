"""What novelty-pursuit needs from a goal-based gymnasium environment (``--env gym:ID``): the
adapter for envs whose observations are dicts with ``observation``, ``achieved_goal`` and
``desired_goal`` (gymnasium-robotics' Fetch tasks and any env built the same way).

The adapter states
- the achieved goal of a state: ``obs["achieved_goal"]`` (Fetch: the gripper's xyz);
- the goal space: its bounds (the env's own where ``achieved_goal`` is bounded; FetchReach's
  is unbounded, so ``FETCH_GOAL_BOUNDS``, A.3's table box; other unbounded goals get the
  range random episodes reach, widened), used to bin achieved goals into voxels;
- the distance d (Euclidean) and success threshold eps (the env's ``distance_threshold``,
  Fetch's 0.05, else ``DEFAULT_THRESHOLD``);
- the queue key of a goal: its voxel of side ``bin_size``;
- the goal reward: the env's own vectorised ``compute_reward(achieved, desired, info)``, and the
  range rewards lie in (gymnasium-robotics' sparse rewards: [-1, 0]).
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from novelty_pursuit.envs import GOAL_ENV_NAMES
from novelty_pursuit.errors import NoveltyPursuitError

PREFIX = "gym:"
DEFAULT_THRESHOLD = 0.05  # Fetch's distance_threshold, for envs that name none
DEFAULT_BIN_SIZE = 0.05  # voxels of Fetch's success radius
# A.3: "goals outside the table box (x 1.0-1.5, y 0.45-1.05, z 0.45-0.65) are resampled"
FETCH_GOAL_BOUNDS = (np.array([1.0, 0.45, 0.45]), np.array([1.5, 1.05, 0.65]))
SPARSE_REWARD_RANGE = (-1.0, 0.0)
BOUNDS_EPISODES = 10


def is_goal_env_id(env: str) -> bool:
    return isinstance(env, str) and (env.startswith(PREFIX) or env in GOAL_ENV_NAMES)


def gym_id(env: str) -> str:
    return GOAL_ENV_NAMES.get(env, env[len(PREFIX):] if env.startswith(PREFIX) else env)


def _register_robotics() -> None:
    # gymnasium-robotics prints a notice about its Adroit envs to stderr on import; none of
    # ours is an Adroit env, and a one-line error must stay one line
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            import gymnasium_robotics
    except ImportError:  # Fetch is an extra; other goal envs may be registered without it
        return
    gym.register_envs(gymnasium_robotics)


def make_goal_env(env: str, **kwargs) -> gym.Env:
    """``gym.make`` of the id after ``gym:``, with a one-line error for an unknown id."""
    env_id = gym_id(env)
    _register_robotics()
    try:
        return gym.make(env_id, **kwargs)
    except gym.error.Error as exc:
        raise NoveltyPursuitError(f"unknown gymnasium environment {env_id!r} ({exc})") from None
    except ImportError as exc:  # gymnasium's module:id form names a module to import first
        raise NoveltyPursuitError(f"gymnasium environment {env_id!r}: cannot import its module ({exc})") from None


def _is_mujoco(env) -> bool:
    return type(getattr(env, "data", None)).__name__ == "MjData" and hasattr(env, "model")


def episode_boundary_state(env: gym.Env) -> dict:
    """What a MuJoCo goal env carries from one episode into the next: its random stream
    (the next reset's initial state and goal) and MuJoCo's whole integration state, the
    solver's warm start and the mocap bodies included. Fetch's reset sets qpos, qvel and time
    and runs mj_forward; on FetchReach, FetchPush and the sphere task the random stream alone
    was enough (measured), the integration state is kept for envs whose reset leaves more."""
    import mujoco

    u = env.unwrapped
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    physics = np.empty(mujoco.mj_stateSize(u.model, spec))
    mujoco.mj_getState(u.model, u.data, physics, spec)
    return {"np_random": u.np_random, "physics": physics}


def restore_episode_boundary_state(env: gym.Env, state: dict) -> None:
    """Put ``episode_boundary_state``'s record into a freshly made env of the same id."""
    import mujoco

    u = env.unwrapped
    u.np_random = state["np_random"]
    mujoco.mj_setState(u.model, u.data, state["physics"], mujoco.mjtState.mjSTATE_INTEGRATION)


@dataclass
class GoalSpace:
    low: np.ndarray
    high: np.ndarray
    threshold: float
    bin_size: float = DEFAULT_BIN_SIZE

    def distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.linalg.norm(np.asarray(a) - np.asarray(b), axis=-1)

    def contains(self, goals: np.ndarray) -> np.ndarray:
        goals = np.asarray(goals)
        return np.all((goals >= self.low) & (goals <= self.high), axis=-1)

    def key(self, goals: np.ndarray) -> np.ndarray:
        """The voxel of each goal ``[B, d]`` (integer indices from the lower bound)."""
        return np.floor((np.asarray(goals) - self.low) / self.bin_size).astype(np.int64)

    def voxel(self, goals: np.ndarray) -> np.ndarray:
        """``key``, with goals outside the bounds in the nearest edge voxel (what the visit
        counts and one-hot RND inputs index)."""
        return np.clip(self.key(goals), 0, np.array(self.bins) - 1)

    def describe(self) -> dict:
        """The goal space as a run's config.json records it."""
        return {"low": self.low.tolist(), "high": self.high.tolist(), "threshold": self.threshold}

    @property
    def bins(self) -> tuple[int, ...]:
        return tuple(int(n) for n in np.ceil((self.high - self.low) / self.bin_size - 1e-9))


MAX_BINS_PER_AXIS = 10_000  # one-hot RND inputs hold one entry per bin of each axis
MAX_VOXELS = 10**6  # explore's visit histogram holds one entry per voxel


def check_bin_size(space: GoalSpace, env: str, max_voxels: int | None = None) -> None:
    """``--bin-size`` in the range the goal space allows: at most its widest side, at least the
    size that gives ``MAX_BINS_PER_AXIS`` bins along it, and with ``max_voxels`` (explore's
    histogram) at least the size that gives that many voxels; a one-line error else."""
    extent = space.high - space.low
    widest = float(extent.max())
    smallest = widest / MAX_BINS_PER_AXIS
    if max_voxels is not None:
        smallest = max(smallest, float(np.prod(extent) / max_voxels) ** (1.0 / len(extent)))
    too_many = max_voxels is not None and float(np.prod(np.array(space.bins, np.float64))) > max_voxels
    if not smallest <= space.bin_size <= widest or too_many:
        cap = f" and explore's histogram at most {max_voxels:,} voxels" if max_voxels is not None else ""
        raise NoveltyPursuitError(f"--bin-size {space.bin_size:g} on {env}: the goal space spans {widest:g} at its "
                                  f"widest{cap}, so the bin size must be in [{smallest:.3g}, {widest:g}]")


class GoalEnvAdapter:
    """The dimensions, goal space and goal reward of one goal-based env."""

    def __init__(self, env: str, bin_size: float = DEFAULT_BIN_SIZE, env_kwargs: dict | None = None):
        self.env_kwargs = dict(env_kwargs or {})  # the env's own options (the sphere task's spheres_in_goal)
        probe = make_goal_env(env, **self.env_kwargs)
        try:
            space = probe.observation_space
            if not isinstance(space, gym.spaces.Dict) or not {"observation", "achieved_goal",
                                                            "desired_goal"} <= set(space.spaces):
                raise NoveltyPursuitError(f"{env} has no dict observations with observation, achieved_goal and "
                                          "desired_goal; novelty-pursuit's goal space is the achieved goal")
            if not isinstance(probe.action_space, gym.spaces.Box):
                raise NoveltyPursuitError(f"{env} has {type(probe.action_space).__name__} actions; DDPG needs "
                                          "continuous (Box) actions")
            if not hasattr(probe.unwrapped, "compute_reward"):
                raise NoveltyPursuitError(f"{env} has no compute_reward(achieved_goal, desired_goal, info), "
                                          "which HER needs to relabel goals")
            self.env_id = env
            self.obs_dim = int(np.prod(space["observation"].shape))
            self.goal_dim = int(np.prod(space["achieved_goal"].shape))
            self.action_dim = int(np.prod(probe.action_space.shape))
            high = probe.action_space.high
            if not np.allclose(high, high.flat[0]) or not np.allclose(probe.action_space.low, -high):
                raise NoveltyPursuitError(f"{env}'s actions are not in a symmetric box [-u, u]")
            self.max_u = float(high.flat[0])
            self.horizon = int(probe.spec.max_episode_steps or 0)
            if self.horizon <= 0:
                raise NoveltyPursuitError(f"{env} has no episode limit (max_episode_steps); HER stores whole episodes")
            self.goal_space = GoalSpace(*self._goal_bounds(probe, space["achieved_goal"]),
                                        float(getattr(probe.unwrapped, "distance_threshold", DEFAULT_THRESHOLD)),
                                        bin_size)
            check_bin_size(self.goal_space, env)
            self._reward = probe.unwrapped.compute_reward
        except NoveltyPursuitError:
            probe.close()
            raise
        self._probe = probe
        self.reward_range = SPARSE_REWARD_RANGE  # of the goal reward compute_reward gives (HER)
        # of the env's own step rewards: a task may state them (the four-sphere task does)
        self.task_reward_range = tuple(getattr(probe.unwrapped, "reward_bounds", SPARSE_REWARD_RANGE))

    @staticmethod
    def _goal_bounds(env: gym.Env, space: gym.spaces.Box) -> tuple[np.ndarray, np.ndarray]:
        """The env's own bounds where finite; A.3's table box for FetchReach's gripper (the
        paper's setting, also the four-sphere task's); else, for any other unbounded goal
        (FetchPush's object rests on the table, below A.3's box), the range of the achieved
        goals of ``BOUNDS_EPISODES`` random episodes (seeded), widened by half of it on each side."""
        low, high = np.asarray(space.low, np.float64), np.asarray(space.high, np.float64)
        if np.all(np.isfinite(low)) and np.all(np.isfinite(high)):
            return low, high
        if hasattr(env.unwrapped, "goal_bounds"):  # an env that states its own (the sphere task)
            return tuple(np.asarray(b, np.float64).copy() for b in env.unwrapped.goal_bounds)
        if "FetchReach" in env.spec.id:
            return FETCH_GOAL_BOUNDS[0].copy(), FETCH_GOAL_BOUNDS[1].copy()
        rng = np.random.default_rng(0)
        env.action_space.seed(0)
        seen = []
        for episode in range(BOUNDS_EPISODES):
            obs, _ = env.reset(seed=episode)
            seen.append(obs["achieved_goal"])
            for _ in range(env.spec.max_episode_steps or 50):
                obs, *_ = env.step(rng.uniform(env.action_space.low, env.action_space.high))
                seen.append(obs["achieved_goal"])
        seen = np.asarray(seen, np.float64)
        lo, hi = seen.min(0), seen.max(0)
        margin = np.maximum(0.5 * (hi - lo), DEFAULT_BIN_SIZE)
        return lo - margin, hi + margin

    def compute_reward(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        return np.asarray(self._reward(achieved, desired, None), np.float32)

    @property
    def resumable(self) -> bool:
        """Whether a run's envs can be saved between episodes (``episode_boundary_state``)."""
        return _is_mujoco(self._probe.unwrapped)

    # pickled for --resume without its probe env: a loaded adapter makes a fresh one
    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in ("_probe", "_reward")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._probe = make_goal_env(self.env_id, **self.env_kwargs)
        self._reward = self._probe.unwrapped.compute_reward

    def make(self, **kwargs) -> gym.Env:
        return make_goal_env(self.env_id, **{**self.env_kwargs, **kwargs})

    def close(self) -> None:
        self._probe.close()
