"""A run's random streams, named in one place. Each is NumPy's generator on the seed sequence
``[seed, entry]`` (``[seed, entry, step]`` for an evaluation), so that adding a stream never
shifts another's draws. torch's global generator is seeded with the run's seed itself; RND
seeds its networks from its own entry (``torch_seed``), so that its target is not the policy's
first layer.

The entries are those runs have always used (``benchmarks/run_hashes.py`` holds them to
their numbers). On the goal envs' train runs pi_e's leads draw from RND's entry: the two
draw from one seed sequence, RND through torch and the leads through NumPy.
"""

from __future__ import annotations

import numpy as np

# the discrete envs' runs (ACER: exploration.py, train.py)
ACTIONS = 1  # behaviour actions: pi_g's or the baseline's, random actions past the goal
REPLAY = 2  # pi_g's (or the baseline's) replay draws
EVALUATION = 3  # an evaluation's actions, with its step: [seed, 3, step]
PI_E_ACTIONS = 4  # pi_e's own interactions (novelty-pursuit's exploitation policy)
PI_E_REPLAY = 5  # pi_e's replay draws
RND = 6  # RND's networks (novelty.RND), every family

# explore on a goal env (goal_exploration.py) and DDPG + HER (her_training.py)
GOAL_ACTIONS = 1
GOAL_REPLAY = 2
GOALS = 3  # the queue's softmax draws of a goal

# Figure 4's runs on a goal env (goal_env_training.py)
GOAL_TRAIN = {"pi_e act": 1, "pi_e replay": 2, "pi_g act": 3, "pi_g replay": 4, "goals": 5, "pi_e leads": RND}
EVAL_STARTS = 7  # the perturbed starts of the sphere task's final evaluation
DENSITY = 8  # every family: MEGA's density fits (goal_selection.MinDensityGoals)


def rng(seed: int, entry: int, *more: int) -> np.random.Generator:
    return np.random.default_rng([seed, entry, *more])


def torch_seed(seed: int, entry: int) -> int:
    """A seed for ``torch.manual_seed`` from ``[seed, entry]``."""
    return int(np.random.SeedSequence([seed, entry]).generate_state(1)[0])
