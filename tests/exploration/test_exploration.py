import json

import numpy as np
import pytest

from novelty_pursuit.envs import make_vector_env
from novelty_pursuit.run.collect import RolloutCollector
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.config import ExploreConfig, NoveltyPursuitConfig
from novelty_pursuit.run.driver import explore
from novelty_pursuit.pursuit.goal_pursuit import GoalPursuit
from novelty_pursuit.pursuit.goal_distance import MetricDistance
from novelty_pursuit.pursuit.goal_queue import NoveltyQueue


def test_random_actions_after_success_carry_uniform_behaviour_probabilities(corridor):
    envs = make_vector_env(corridor, 2, max_steps=30)
    queue = NoveltyQueue(capacity=4)
    queue.push(np.array([[2, 1]]), np.array([1.0]), {"achieved_goal": np.array([[2, 1]])})
    forward = np.array([0.0, 0.0, 1.0, 0.0])  # a reacher that always moves forward (east)
    pursuit = GoalPursuit(2, 4, queue, lambda obs, goals: np.tile(forward, (len(goals), 1)), 1.0, MetricDistance("l1"),
                          np.random.default_rng(0))
    pursuit.new_goal(0)
    pursuit.new_goal(1)
    rollout, _ = RolloutCollector(envs, 6, seed=0).collect(pursuit.act, pursuit.after_step)
    # step 0 moves (1,1) -> (2,1), the goal: pursuing until then, uniform afterwards
    assert rollout["pursuing"][:, 0].all() and not rollout["pursuing"][:, 1:].any()
    np.testing.assert_array_equal(rollout["behaviour_probs"][:, 0], np.tile(forward, (2, 1)))
    np.testing.assert_allclose(rollout["behaviour_probs"][:, 1:], 0.25)
    assert pursuit.successes == 2 and pursuit.attempts == 2
    assert (rollout["goal"] == [2, 1]).all()


def small(env, method, steps=2400, seed=0, acer=None, **pursuit):
    acer = {"replay_start": 400, **(acer or {})}
    from novelty_pursuit.learners.acer import ACERConfig

    return ExploreConfig(env=env, method=method, steps=steps, seed=seed, pursuit=NoveltyPursuitConfig(**pursuit),
                         learner=ACERConfig(**acer))


@pytest.mark.parametrize("method", ["novelty-pursuit", "bonus", "novelty-pursuit-counts-oracle"])
def test_same_seed_same_visits(method):
    a = explore(small("empty-room", method, steps=1600, seed=5), progress=False)
    b = explore(small("empty-room", method, steps=1600, seed=5), progress=False)
    c = explore(small("empty-room", method, steps=1600, seed=6), progress=False)
    assert np.array_equal(a.visits, b.visits)
    assert not np.array_equal(a.visits, c.visits)
    assert a.visits.sum() == 1600


def test_her_runs_and_differs_from_shaping():
    # torch's RMSProp (ours): the paper's TF1 form, whose mean square starts at 1, moves pi_g too
    # little in 2,400 steps to change one sampled action
    torch_rms = {"rmsprop_form": "torch"}
    her = explore(small("empty-room", "novelty-pursuit", acer=torch_rms, goal_reward="her"), progress=False)
    shaping = explore(small("empty-room", "novelty-pursuit", acer=torch_rms, goal_reward="shaping"), progress=False)
    assert her.goal_attempts > 0 and not np.array_equal(her.visits, shaping.visits)


def test_oracles_spread_visits_far_more_than_random_walks():
    random = explore(small("four-rooms", "random", steps=8000), progress=False)
    oracles = explore(small("four-rooms", "novelty-pursuit-oracles", steps=8000), progress=False)
    assert oracles.goal_successes >= oracles.goal_attempts - 4 > 0  # all but the unfinished episodes
    assert oracles.entropy > random.entropy + 0.5
    assert oracles.summary()["reachable_cells"] == 260
    assert oracles.summary()["visited_cells"] > max(0.95 * 260, random.summary()["visited_cells"])


def test_explore_writes_results_and_heatmap(tmp_path, corridor):
    out = tmp_path / "run"
    result = explore(small(corridor, "novelty-pursuit-planning-oracle", steps=800), out, progress=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["entropy"] == pytest.approx(result.entropy)
    assert summary["reachable_cells"] == 6 and summary["steps"] == 800
    assert (out / "visits.png").stat().st_size > 1000
    rows = (out / "visits.csv").read_text().splitlines()
    assert rows[0] == "x,y,visits" and sum(int(r.split(",")[2]) for r in rows[1:]) == 800


def test_an_exploration_folder_has_every_run_s_layout_and_evaluate_refuses_its_checkpoint(tmp_path, corridor):
    """explore runs under the one driver: metrics.csv of the exploring episodes, TensorBoard,
    summary.json with the queue at the end, checkpoints/final.pt with pi_g's network; a policy
    that pursues goals is no policy for ``evaluate``, which says so in one line."""
    from novelty_pursuit.run.checkpoint import load_checkpoint
    from novelty_pursuit.run.evaluate import evaluate
    from novelty_pursuit.run.run_dir import read_metrics

    out = tmp_path / "run"
    result = explore(small(corridor, "novelty-pursuit", steps=800), out, progress=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["queue_goals"] == result.queue_goals.tolist() and len(summary["queue_goals"]) > 0
    assert summary["queue_errors"] == pytest.approx(result.queue_errors.tolist())
    rows = read_metrics(out / "metrics.csv")
    assert rows and {r["phase"] for r in rows} == {"train"} and {r["policy"] for r in rows} == {"novelty-pursuit"}
    assert list((out / "tensorboard").glob("events.out.tfevents.*"))
    saved = load_checkpoint(out / "checkpoints" / "final.pt")
    assert saved["kind"] == "explore" and saved["step"] == 800 and set(saved["model"]) == {"pi_g"}
    with pytest.raises(NoveltyPursuitError, match="exploration run's networks"):
        evaluate(out / "checkpoints" / "final.pt", episodes=1)


def test_bad_exploration_config():
    for config in (ExploreConfig(method="greedy"), ExploreConfig(steps=-1),
                   ExploreConfig(pursuit=NoveltyPursuitConfig(goal_reward="magic")),
                   ExploreConfig(pursuit=NoveltyPursuitConfig(temperature=0)),
                   ExploreConfig(pursuit=NoveltyPursuitConfig(queue_size=0))):
        with pytest.raises(NoveltyPursuitError):
            explore(config, progress=False)


def test_pi_g_replay_keeps_every_rollout_in_time_order():
    """HER's future goals read the next ring slots as the next rollouts: pi_g stores every
    rollout, those in which no env pursued a goal included."""
    from novelty_pursuit.envs import resolve_task
    from novelty_pursuit.run.exploration import make_explorer

    config = small("empty-room", "novelty-pursuit", goal_reward="her").resolved()
    envs = make_vector_env(config.env, config.learner.num_envs, config.max_episode_steps)
    collector = RolloutCollector(envs, config.learner.rollout_length, seed=0)
    explorer = make_explorer(config, collector, resolve_task(config.env), np.random.default_rng(0),
                             np.random.default_rng(1))
    idle = 0
    for _ in range(30):
        rollout, _ = collector.collect(explorer.act, explorer.after_step)
        idle += not rollout["pursuing"].any()
        explorer.observe(rollout, 0.0)
    replay = explorer.learner.replay
    assert idle >= 1 and replay._size == 30  # the first rollout (no goal yet) is stored too
    positions = replay._storage["obs/achieved_goal"][:30]  # [rollouts, N, T + 1, 2]
    np.testing.assert_array_equal(positions[1:, :, 0], positions[:-1, :, -1])  # each continues the last


def test_pi_g_batch_whose_goal_changes_inside_an_episode_cuts_there_and_bootstraps_the_next_state():
    from novelty_pursuit.envs import resolve_task
    from novelty_pursuit.run.exploration import make_explorer

    config = small("empty-room", "novelty-pursuit", goal_reward="her").resolved()
    envs = make_vector_env(config.env, config.learner.num_envs, config.max_episode_steps)
    collector = RolloutCollector(envs, config.learner.rollout_length, seed=0)
    explorer = make_explorer(config, collector, resolve_task(config.env), np.random.default_rng(0),
                             np.random.default_rng(1))
    rollout, _ = collector.collect(explorer.act, explorer.after_step)
    explorer.observe(rollout, 0.0)
    learner = explorer.learner
    stored = {**rollout, "next_achieved_goal": learner.replay._storage["next_achieved_goal"][0]}
    n, steps = rollout["actions"].shape
    goals = np.zeros((n, steps, 2), np.int64)
    goals[:, :, 0] = np.arange(steps) % 2 + 20  # off the maze, never reached: a new goal every step
    batch = learner.goal_batch(stored, goals)
    ended = (rollout["terminated"] | rollout["truncated"])
    cut = batch["cut"].numpy()
    np.testing.assert_array_equal(cut[:, :-1], ~ended[:, :-1])
    assert not cut[:, -1].any()  # the segment's last step bootstraps from obs[T] under g_{T-1} anyway
    where = np.argwhere(cut)
    for key in ("achieved_goal", "direction", "image"):
        final = batch["final_obs"][key].numpy()
        np.testing.assert_array_equal(final[cut], rollout[f"obs/{key}"][:, 1:][cut])
    np.testing.assert_array_equal(batch["final_obs"]["goal"].numpy()[cut], goals[cut])  # V(s_{t+1}, g_t)
    assert len(where) > 0
    # the goals the rollout was collected with change only at episode ends: nothing is cut
    assert "cut" not in learner.goal_batch(stored, rollout["goal"])


def test_cell_novelty_scored_in_chunks_is_the_whole_batch_s():
    """Figure 7's per-cell novelty is scored a chunk at a time (a 200 x 200 maze needed 2 GB at
    once): the chunks give the numbers of one batch."""
    import numpy as np

    from novelty_pursuit.envs import resolve_task
    from novelty_pursuit.run.exploration import cell_novelty
    from novelty_pursuit.pursuit.novelty import RND

    task = resolve_task("four-rooms")
    rnd = RND(0, inputs="image+position")
    rng = np.random.default_rng(0)
    rnd.update({"image": rng.integers(0, 6, (80, 7, 7, 3)).astype(np.uint8),
                "achieved_goal": rng.integers(1, 18, (80, 2))})
    whole = cell_novelty(rnd, "four-rooms", task.reachable())
    chunked = cell_novelty(rnd, "four-rooms", task.reachable(), chunk=12)
    assert np.isfinite(whole[task.reachable()]).all()
    np.testing.assert_allclose(chunked, whole, rtol=1e-5)
