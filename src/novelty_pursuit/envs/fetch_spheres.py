"""FetchReach with four spheres (Section 5, A.3): the paper's sparse-reward MuJoCo task.

gymnasium-robotics' FetchReach arm, with four spheres at A.3's positions. When the gripper
comes within ``catch_radius`` (FetchReach's own success distance, 0.05) of a sphere it catches
it: +1, and the sphere disappears for the rest of the episode. Every other step costs
``time_penalty`` (0.02, so that 50 steps of nothing return -1 and catching all four returns at
most +4 - 46 x 0.02 = +3.08: returns lie in [-1, +4]). Episodes last 50 steps, as FetchReach's.

The observation is FetchReach's dict: ``observation`` is the arm's 10 numbers followed by one
flag per sphere (1 while it remains), so that the exploitation policy's problem is Markov;
``achieved_goal`` is the gripper's xyz, the goal space novelty-pursuit explores; the task has
no desired goal of its own, so ``desired_goal`` is 0 (``compute_reward`` is FetchReach's
sparse goal reward, which pi_g's HER uses for the goals it is given). The spheres are sites of
the MuJoCo model, drawn in the rendering and hidden once caught; FetchReach's red target is
hidden.

With ``spheres_in_goal`` the achieved goal is the gripper's xyz followed by the four sphere
flags (a goal space of our own, not the paper's: docs/methods.md, "Spheres in the goal"):
novelty then also scores which spheres are gone, and a goal from the queue asks pi_g to
stand somewhere *with* some spheres caught. FetchReach's ``compute_reward`` (the distance of
the whole vectors against 0.05) makes a goal reached only with its flags equal.
"""

from __future__ import annotations


import mujoco
import numpy as np
from gymnasium_robotics.envs.fetch.reach import MujocoFetchReachEnv

# A.3: "four spheres located at (1.20, 0.90, 0.65), (1.10, 0.72, 0.45), (1.20, 0.50, 0.60)
# and (1.45, 0.50, 0.55)"
SPHERES = np.array([[1.20, 0.90, 0.65], [1.10, 0.72, 0.45], [1.20, 0.50, 0.60], [1.45, 0.50, 0.55]])
SPHERE_RGBA = np.array([0.1, 0.5, 1.0, 1.0])
_FLOOR = np.array([0.8, 0.75, 0.0])  # the body FetchReach's target site hangs from


class FetchReachSpheresEnv(MujocoFetchReachEnv):
    def __init__(self, catch_radius: float = 0.05, time_penalty: float = 0.02, spheres_in_goal: bool = False,
                 **kwargs):
        self.catch_radius, self.time_penalty, self.spheres_in_goal = catch_radius, time_penalty, spheres_in_goal
        self.remaining = np.ones(len(SPHERES), bool)  # _get_obs runs inside the parent's __init__
        super().__init__(reward_type="sparse", **kwargs)

    @property
    def reward_bounds(self) -> tuple[float, float]:
        """The step rewards' range: -time_penalty, or +1 per sphere (two at once at most in
        practice; one bounds the critic's targets well enough, A.5's clipping idea)."""
        return (-self.time_penalty, 1.0)

    @staticmethod
    def return_bound(observation: np.ndarray) -> np.ndarray:
        """The most an episode can still collect from each observation's state: +1 for each
        sphere left (the flags that end the observation), every other step paying
        -time_penalty. A learner may bound its value by it (``DDPGConfig.value_bound``)."""
        return np.asarray(observation)[..., -len(SPHERES):].sum(-1)

    @property
    def goal_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """A.3's table box for the gripper; [0, 1] for each sphere flag of ``spheres_in_goal``."""
        low, high = np.array([1.0, 0.45, 0.45]), np.array([1.5, 1.05, 0.65])
        if self.spheres_in_goal:
            low, high = np.concatenate([low, np.zeros(len(SPHERES))]), np.concatenate([high, np.ones(len(SPHERES))])
        return low, high

    def _initialize_simulation(self):
        # FetchReach's model with one site per sphere, added after its target so that the
        # target keeps site index 0, which FetchEnv's render callback relies on
        spec = mujoco.MjSpec.from_file(self.fullpath)
        floor = spec.body("floor0")
        for i, position in enumerate(SPHERES):
            floor.add_site(name=f"sphere{i}", pos=position - _FLOOR, size=[0.025, 0.025, 0.025],
                           type=mujoco.mjtGeom.mjGEOM_SPHERE, rgba=SPHERE_RGBA)
        self.model = spec.compile()
        self.data = self._mujoco.MjData(self.model)
        self._model_names = self._utils.MujocoModelNames(self.model)
        self.model.vis.global_.offwidth = self.width
        self.model.vis.global_.offheight = self.height
        self._env_setup(initial_qpos=self.initial_qpos)
        self.initial_time = self.data.time
        self.initial_qpos = np.copy(self.data.qpos)
        self.initial_qvel = np.copy(self.data.qvel)
        self._sphere_sites = [self._model_names.site_name2id[f"sphere{i}"] for i in range(len(SPHERES))]

    def _sample_goal(self):
        return np.zeros(3)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """``options={"gripper_offset": xyz}`` starts the episode with the gripper moved by xyz
        (metres) from FetchReach's start, as ``_env_setup`` places it: the perturbed starts of
        the sphere task's second evaluation (goal_env_training.py), never used in training."""
        self._gripper_offset = None if not options else options.get("gripper_offset")
        return super().reset(seed=seed, options=options)

    def _reset_sim(self):
        self.remaining = np.ones(len(SPHERES), bool)
        done = super()._reset_sim()
        offset = getattr(self, "_gripper_offset", None)
        if offset is not None:  # move the mocap, let the arm follow as FetchEnv's setup does
            target = self.initial_gripper_xpos + np.asarray(offset, np.float64)
            self._utils.set_mocap_pos(self.model, self.data, "robot0:mocap", target)
            for _ in range(10):
                self._mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)
            self._mujoco.mj_forward(self.model, self.data)
        return done

    def _get_obs(self):
        obs = super()._get_obs()
        flags = self.remaining.astype(np.float64)
        obs = {**obs, "observation": np.concatenate([obs["observation"], flags])}
        if self.spheres_in_goal:
            obs["achieved_goal"] = np.concatenate([obs["achieved_goal"], flags])
            obs["desired_goal"] = np.zeros(len(obs["achieved_goal"]))
        return obs

    def _render_callback(self):
        self.model.site_rgba[self._model_names.site_name2id["target0"], 3] = 0.0
        for site, left in zip(self._sphere_sites, self.remaining):
            self.model.site_rgba[site, 3] = 1.0 if left else 0.0
        self._mujoco.mj_forward(self.model, self.data)

    def catches(self, gripper: np.ndarray) -> np.ndarray:
        """The remaining spheres within the catch radius of ``gripper``."""
        return self.remaining & (np.linalg.norm(SPHERES - gripper, axis=1) <= self.catch_radius)

    def step(self, action):
        if np.array(action).shape != self.action_space.shape:
            raise ValueError("Action dimension mismatch")
        action = np.clip(action, self.action_space.low, self.action_space.high)
        self._set_action(action)
        self._mujoco_step(action)
        self._step_callback()
        gripper = self._utils.get_site_xpos(self.model, self.data, "robot0:grip").copy()
        caught = self.catches(gripper)
        self.remaining &= ~caught
        reward = float(caught.sum()) if caught.any() else -self.time_penalty
        if self.render_mode == "human":
            self.render()
        obs = self._get_obs()
        info = {"spheres_caught": int(caught.sum()), "spheres_left": int(self.remaining.sum()),
                "is_success": bool(not self.remaining.any())}
        return obs, reward, False, False, info


ENV_ID = "NoveltyPursuit/FetchReachSpheres-v0"
__all__ = ["FetchReachSpheresEnv", "SPHERES", "ENV_ID"]
