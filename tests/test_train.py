"""End-to-end training: seeding, learning on a tiny maze, checkpoints and evaluation."""

import numpy as np
import pytest

from novelty_pursuit import ACERConfig, TrainConfig, evaluate, train
from novelty_pursuit.errors import NoveltyPursuitError


def tiny(env: str, steps: int = 800, seed: int = 0, checkpoint_interval: int = 50_000, method: str = "vanilla",
         eval_interval: int = 400, **acer) -> TrainConfig:
    acer.setdefault("replay_start", 160)
    return TrainConfig(env=env, method=method, steps=steps, seed=seed, max_episode_steps=30,
                       checkpoint_interval=checkpoint_interval, eval_interval=eval_interval, eval_episodes=2,
                       final_eval_episodes=2,
                       learner=ACERConfig(**acer))


def test_same_seed_gives_identical_metrics(corridor, tmp_path):
    train(tiny(corridor, seed=3), tmp_path / "a", progress=False)
    train(tiny(corridor, seed=3), tmp_path / "b", progress=False)
    train(tiny(corridor, seed=4), tmp_path / "c", progress=False)
    a, b, c = ((tmp_path / x / "metrics.csv").read_text() for x in "abc")
    assert a.count("\n") > 5  # episodes did end
    assert a == b
    assert a != c


def test_vanilla_acer_learns_the_corridor(corridor):
    # A random policy needs ~85% of the 30-step limit on average (return about -0.85); the
    # 5-step path gives +0.83. lr 2e-3 lets 8K steps suffice (about 4 s).
    # with ours' optimiser and entropy weight (torch's RMSProp, 0.01): TF1's RMSProp and Table 3's 0.10
    # learn too slowly for a test of seconds (docs/methods.md)
    result = train(tiny(corridor, steps=8000, learning_rate=2e-3, replay_start=800, rmsprop_form="torch",
                        entropy_coef=0.01), progress=False)
    first = np.mean([e.episode_return for e in result.episodes[:20]])
    assert first < -0.5
    assert result.final_return() > 0.3


def test_run_folder_contents_and_checkpoint_roundtrip(corridor, tmp_path):
    out = tmp_path / "run"
    result = train(tiny(corridor, steps=1600, checkpoint_interval=800), out, progress=False)
    assert result.steps == 1600
    for name in ("config.json", "metrics.csv", "learning_curve.png", "tensorboard"):
        assert (out / name).exists(), name
    assert any((out / "tensorboard").iterdir())
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == [
        "final.pt", "step_00000800.pt", "step_00001600.pt"]
    a = evaluate(out / "checkpoints" / "final.pt", episodes=4, seed=1)
    b = evaluate(out / "checkpoints" / "final.pt", episodes=4, seed=1)
    assert a.returns == b.returns and a.checkpoint_step == 1600
    assert all(-1.0 <= r <= 1.0 for r in a.returns)


def test_bad_config_raises_before_writing(tmp_path):
    out = tmp_path / "never"
    for config in (TrainConfig(env="nowhere"), TrainConfig(method="magic"), TrainConfig(steps=0),
                   TrainConfig(learner=ACERConfig(gamma=1.5))):
        with pytest.raises(NoveltyPursuitError):
            train(config, out, progress=False)
    assert not out.exists()


def test_paper_step_budgets():
    assert TrainConfig(env="empty-room").resolved().steps == 200_000
    assert TrainConfig(env="four-rooms").resolved().steps == 500_000


def only_maze_rewards(rewards) -> bool:
    allowed = np.array([-1 / 30, 1 - 1 / 30])
    return bool((np.abs(np.asarray(rewards, np.float64)[..., None] - allowed).min(-1) < 1e-6).all())


def test_pi_e_never_receives_goal_rewards(corridor):
    import dataclasses

    from novelty_pursuit.config import NoveltyPursuitConfig

    # Eq. 3's goal rewards (-d, not HER's +1, which a maze's exit reward can equal) tell them apart
    config = dataclasses.replace(tiny(corridor, steps=3200, method="novelty-pursuit"),
                                 pursuit=NoveltyPursuitConfig(goal_reward="shaping"))
    result = train(config, progress=False)
    replay = result.agents["reported"].replay
    n = replay._storage["rewards"].shape[1]
    rewards = np.stack([replay._gather(np.full(n, slot))["rewards"] for slot in range(replay._size)])
    # only the maze's own rewards: -1/30 a step, +1 more at the exit (goal rewards are 0, +-1, -d)
    assert only_maze_rewards(rewards)
    pi_g_rewards = result.agents["pi_g"].replay._storage["rewards"][: result.agents["pi_g"].replay._size]
    assert only_maze_rewards(pi_g_rewards)  # stored raw, too
    # ... while pi_g's batches do carry the goal reward
    batch = result.agents["pi_g"].sample_replay()
    assert not only_maze_rewards(batch["rewards"].numpy())


def test_pi_e_reads_pi_g_rollouts_from_pi_g_replay_instead_of_a_copy(corridor):
    result = train(tiny(corridor, steps=1600, method="novelty-pursuit"), progress=False)
    pi_e, pi_g = result.agents["reported"].replay, result.agents["pi_g"].replay
    borrowed = pi_e._lent[: pi_e._size] >= 0
    assert pi_e._lender is pi_g and borrowed.sum() == pi_e._size // 2 == 10  # every pi_g turn, turns alternate
    assert pi_e._claimed == 10  # its storage holds its own 10 rollouts only
    n = pi_e._storage["actions"].shape[1]
    slot = int(np.nonzero(borrowed)[0][-1])  # pi_g's last rollout, as pi_e reads it and as pi_g stored it
    assert np.array_equal(pi_e._gather(np.full(n, slot))["obs/image"], pi_g._storage["obs/image"][pi_g._size - 1])


def test_interaction_split_is_half_and_half_and_budgets_are_equal(corridor):
    results = {m: train(tiny(corridor, steps=1600, method=m), progress=False) for m in ("vanilla", "bonus",
                                                                                         "novelty-pursuit")}
    assert results["novelty-pursuit"].steps_by_policy == {"pi_g": 800, "pi_e": 800}
    for result in results.values():
        assert result.steps == 1600
        assert result.agents["reported"].iterations == 1600 // 80  # one ACER iteration per rollout of T x N
    # pi_e learns from pi_g's rollouts as well as its own
    assert results["novelty-pursuit"].agents["reported"].replay.num_transitions == 1600


def test_evaluation_changes_neither_training_state_nor_random_streams(corridor, tmp_path):
    import torch

    from novelty_pursuit.run.run_dir import read_metrics

    for method in ("vanilla", "novelty-pursuit"):
        often = train(tiny(corridor, steps=1600, method=method, eval_interval=160), tmp_path / f"{method}-a",
                      progress=False)
        rarely = train(tiny(corridor, steps=1600, method=method, eval_interval=10**9), tmp_path / f"{method}-b",
                       progress=False)
        assert len(often.evaluations) == 11 and len(rarely.evaluations) == 2  # step 0 ... and the end
        rows = [[r for r in read_metrics(tmp_path / f"{method}-{x}" / "metrics.csv") if r["phase"] == "train"]
                for x in "ab"]
        assert rows[0] == rows[1] and rows[0]
        for a, b in zip(often.agents["reported"].acer.model.parameters(),
                        rarely.agents["reported"].acer.model.parameters()):
            assert torch.equal(a, b)
        assert often.evaluations[-1].returns == rarely.evaluations[-1].returns


def test_novelty_pursuit_metrics_and_checkpoint(corridor, tmp_path):
    from novelty_pursuit.run.run_dir import read_metrics

    out = tmp_path / "np"
    result = train(tiny(corridor, steps=1600, method="novelty-pursuit"), out, progress=False)
    rows = read_metrics(out / "metrics.csv")
    assert {r["policy"] for r in rows if r["phase"] == "train"} == {"pi_g", "pi_e"}
    assert {r["policy"] for r in rows if r["phase"] == "eval"} == {"pi_e"}
    assert sorted({r["step"] for r in rows if r["phase"] == "eval"}) == [0, 400, 800, 1200, 1600]
    assert len(result.episodes) == sum(r["phase"] == "train" and r["policy"] == "pi_e" for r in rows)
    evaluated = evaluate(out / "checkpoints" / "final.pt", episodes=2)
    assert evaluated.checkpoint_step == 1600
    # TensorBoard also holds each learner's ACER statistics; the learning rate decays linearly
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(out / "tensorboard"))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"acer/pi_e/grad_norm", "acer/pi_g/loss_q", "eval/pi_e/mean_return"} <= tags
    rates = [e.value for e in events.Scalars("acer/pi_e/learning_rate")]
    assert rates == pytest.approx([7e-4 * (1 - 800 / 1600), 0.0])  # iterations 10 and 20 of 20


def test_pi_g_diagnostics_in_metrics_and_a_final_evaluation_with_a_confidence_interval(corridor, tmp_path):
    from novelty_pursuit.run.run_dir import read_metrics

    config = tiny(corridor, steps=3200, method="novelty-pursuit")
    config.final_eval_episodes = 6
    result = train(config, tmp_path / "run", progress=False)
    rows = read_metrics(tmp_path / "run" / "metrics.csv")
    pi_g = [r for r in rows if r["phase"] == "train" and r["policy"] == "pi_g" and r["goal_reached"] is not None]
    assert len(pi_g) > 10
    for r in pi_g:  # the distance left is 0 exactly when the goal was reached
        assert (r["goal_distance_left"] == 0) == r["goal_reached"]
        assert r["queue_novelty"] > 0
    assert any(r["goal_reached"] for r in pi_g) and not all(r["goal_reached"] for r in pi_g)
    assert all(r["goal_reached"] is None for r in rows if r["policy"] == "pi_e")
    final = result.evaluations[-1]
    assert len(final.returns) == 6 and all(r["episode_length"] for r in rows if r["phase"] == "eval")
    low, high = final.interval
    assert low <= final.mean <= high and min(final.returns) <= low and high <= max(final.returns)


def test_tf1_rmsprop_learns_the_corridor_far_slower_than_torchs(corridor):
    """Why the default is torch's RMSprop (docs/methods.md): TF1's epsilon inside the root
    floors the step's denominator at sqrt(1e-5), which damps the small gradients of the
    mazes' -1/limit rewards; on the same budget only torch's form finds the exit."""
    returns = {form: train(tiny(corridor, steps=8000, learning_rate=2e-3, replay_start=800, rmsprop_form=form),
                           progress=False).final_return() for form in ("torch", "tf1")}
    assert returns["torch"] > 0.3 > -0.5 > returns["tf1"]


def test_every_evaluation_is_recorded_sampled_and_greedy_on_the_same_seeds(tmp_path, corridor):
    """Each policy is evaluated both ways (so that a figure can show each at its better one):
    the greedy rows of the final evaluation are what ``evaluate --greedy`` of the saved
    policy plays on the same reset seeds, and the sampled rows stay the run's own."""
    from novelty_pursuit.run.evaluate import evaluate
    from novelty_pursuit.run.run_dir import read_metrics

    config = TrainConfig(env=corridor, method="vanilla", steps=1600, seed=0, eval_interval=800, eval_episodes=2,
                         final_eval_episodes=8)
    result = train(config, tmp_path / "run", progress=False)
    rows = read_metrics(tmp_path / "run" / "metrics.csv")
    for phase in ("eval", "eval-greedy"):
        assert sorted({r["step"] for r in rows if r["phase"] == phase}) == [0, 800, 1600]
    final = [r["episode_return"] for r in rows if r["phase"] == "eval-greedy" and r["step"] == 1600]
    replayed = evaluate(tmp_path / "run", episodes=8, seed=0, greedy=True).returns
    assert final == pytest.approx(replayed, abs=1e-6)
    last = result.evaluations[-1]
    assert last.by_mode["greedy"] == pytest.approx(final, abs=1e-6) and last.by_mode["sampled"] == last.returns
    assert last.by_mode["greedy"] != last.by_mode["sampled"]  # two modes, two sets of episodes


def test_an_evaluation_s_success_is_its_env_s_own_a_maze_s_exit_even_on_its_last_step_and_mario_s_flag(corridor):
    """Success is what the env's adapter says: a maze's exit (a return of 0 when it is reached
    on the last allowed step: not 'a return > 0'), never a time-limit truncation; Mario's
    ``flag_get``, whatever the return (the score pays nearly every episode)."""
    from novelty_pursuit.envs import resolve_task
    from novelty_pursuit.envs.maze import MazeAction
    from novelty_pursuit.run.evaluate import play
    from novelty_pursuit.registry import discrete_task

    forward = lambda obs: int(MazeAction.forward)  # noqa: E731
    for limit, reached in ((5, True), (4, False), (20, True)):  # the exit is 5 forward moves away
        task = resolve_task(corridor, limit)
        returns, lengths, successes = play(task.make_env(), forward, [0, 1], task.succeeded)
        assert successes == [reached, reached] and lengths == [min(limit, 5)] * 2
        if limit == 5:
            assert returns == pytest.approx([0.0, 0.0], abs=1e-9)  # exited on the last step: 1 - 5 x 1/5
    mario = discrete_task("mario-1-1")
    assert mario.succeeded(0.0, False, {"flag_get": True}) and not mario.succeeded(500.0, True, {"flag_get": False})
