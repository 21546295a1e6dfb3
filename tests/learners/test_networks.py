"""How pi_g's network sees the desired goal (--goal-input)."""

import numpy as np
import pytest
import torch

from novelty_pursuit.envs import make_env
from novelty_pursuit.learners.networks import build_model, obs_to_torch


@pytest.mark.parametrize(("goal_input", "expected"), [
    ("absolute", lambda g, ag: [g]),
    ("relative", lambda g, ag: [g - ag]),
    ("both", lambda g, ag: [g, g - ag]),
])
def test_the_goal_enters_as_its_coordinates_its_offset_or_both(goal_input, expected):
    env = make_env("four-rooms")
    obs, _ = env.reset(seed=0)
    model = build_model(env, observe_direction=False, goal_conditioned=True, goal_input=goal_input)
    seen = {}
    model.torso.register_forward_pre_hook(lambda module, args: seen.setdefault("x", args[0]))
    goal = np.array([[15, 3]])
    batch = obs_to_torch({**{k: np.asarray(v)[None] for k, v in obs.items()}, "goal": goal})
    with torch.no_grad():
        model(batch)
    scale = model.coordinate_scale
    ag = np.asarray(obs["achieved_goal"], np.float32)[None] / scale
    want = np.concatenate(expected(goal.astype(np.float32) / scale, ag), axis=1)
    # the torso's input ends with the position, then the goal features (no direction here)
    got = seen["x"][:, -want.shape[1]:].numpy()
    assert np.allclose(got, want) and np.allclose(seen["x"][:, -want.shape[1] - 2:-want.shape[1]].numpy(), ag)


def test_relative_goals_look_the_same_wherever_the_agent_stands():
    env = make_env("empty-room")
    obs, _ = env.reset(seed=0)
    model = build_model(env, observe_direction=False, goal_conditioned=True, goal_input="relative")
    seen = []
    model.torso.register_forward_pre_hook(lambda module, args: seen.append(args[0][:, -2:].clone()))
    base = {k: np.asarray(v)[None] for k, v in obs.items()}
    for shift in (0, 3):
        moved = {**base, "achieved_goal": base["achieved_goal"] + shift,
                 "goal": base["achieved_goal"] + np.array([[4, 2]]) + shift}
        with torch.no_grad():
            model(obs_to_torch(moved))
    assert torch.allclose(seen[0], seen[1])


def _pixel_batch(position, goal=None, seed=0):
    rng = np.random.default_rng(seed)
    batch = {"image": rng.integers(0, 256, (2, 84, 84, 4), dtype=np.uint8), "achieved_goal": np.array(position)}
    if goal is not None:
        batch["goal"] = np.array(goal)
    return obs_to_torch(batch)


def test_mario_s_policies_read_the_frames_alone_and_only_pi_g_reads_its_goal():
    """Section 5: "a Mario agent with raw image inputs": vanilla's, bonus's and pi_e's network
    is blind to Mario's position; pi_g's reads the desired goal (Section 4.2), and with
    goal_input "absolute" nothing of the position either."""
    from novelty_pursuit.learners.networks import PixelNet

    high = np.array([255, 15])
    plain = PixelNet(7, high)
    with torch.no_grad():
        a = plain(_pixel_batch([[3, 4], [10, 2]]))
        b = plain(_pixel_batch([[200, 12], [0, 0]]))
    assert all(torch.equal(x, y) for x, y in zip(a, b))
    assert plain.torso[0].in_features == 3136  # the Nature CNN's features, nothing beside them
    for goal_input in ("absolute", "both"):
        pi_g = PixelNet(7, high, goal_conditioned=True, goal_input=goal_input)
        with torch.no_grad():
            near = pi_g.policy_logits(_pixel_batch([[3, 4]] * 2, [[5, 4]] * 2))
            far = pi_g.policy_logits(_pixel_batch([[3, 4]] * 2, [[90, 9]] * 2))
            moved = pi_g.policy_logits(_pixel_batch([[60, 8]] * 2, [[5, 4]] * 2))
        assert not torch.allclose(near, far)  # the goal is read
        assert torch.equal(near, moved) == (goal_input == "absolute")  # the position only through g - ag
