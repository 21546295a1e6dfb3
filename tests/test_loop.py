"""The one loop (loop.py): whose turn it is, who learns from what, when it evaluates. Both
families run through it (the maze and goal-env tests, benchmarks/run_hashes.py); here its
contract is checked on its own, with sides that record what the loop asks of them."""

from types import SimpleNamespace

import pytest

from novelty_pursuit.run.collect import Episode
from novelty_pursuit.run.loop import RunCounters, Schedule, run_turns


class RecordingSide:
    def __init__(self, name, clock, log, steps_per_turn=10):
        self.name, self.clock, self.log = name, clock, log
        self.steps_per_turn, self.turns = steps_per_turn, 0

    def collect(self):
        self.turns += 1
        self.clock["steps"] += self.steps_per_turn
        batch = (self.name, self.turns)
        return batch, [Episode(self.clock["steps"], 0, float(self.turns), self.steps_per_turn)]

    def learn(self, batch, progress):
        self.log.append((self.name, "learn", batch, progress))

    def learn_from_other(self, batch, progress):
        self.log.append((self.name, "learn_from_other", batch, progress))

    def goal_outcomes(self):
        return None


def _run(with_pi_e=True, steps=60):
    clock, log = {"steps": 0}, []
    explorer = RecordingSide("pi_g", clock, log)
    pi_e = RecordingSide("pi_e", clock, log) if with_pi_e else None
    schedule = Schedule(steps, eval_interval=20, eval_episodes=2, final_eval_episodes=5)
    state = RunCounters(schedule)
    run_turns(state, lambda: clock["steps"], explorer, pi_e, schedule,
              lambda episodes: SimpleNamespace(step=clock["steps"], episodes=episodes, returns=[], lengths=[]))
    return state, log


def test_turns_alternate_explorer_first_and_each_side_learns_from_the_others_turn():
    state, log = _run()
    acting = [entry[2][0] for entry in log if entry[1] == "learn"]
    assert acting == ["pi_g", "pi_e"] * 3  # half of the interactions each (A.5)
    for own, other in zip(log[::2], log[1::2]):  # every turn: its side learns, then the other side from it
        assert own[1] == "learn" and other[1] == "learn_from_other"
        assert own[2] == other[2] and own[0] != other[0] and own[0] == own[2][0]
    assert [entry[3] for entry in log[::2]] == [1 / 6, 2 / 6, 3 / 6, 4 / 6, 5 / 6, 1.0]  # after the turn's steps
    # the reported policy is pi_e: only its own episodes are the run's
    assert [e.episode_return for e in state.episodes] == [1.0, 2.0, 3.0]


def test_an_explorer_alone_takes_every_turn_and_reports_its_own_episodes():
    state, log = _run(with_pi_e=False, steps=30)
    assert [(entry[0], entry[1]) for entry in log] == [("pi_g", "learn")] * 3
    assert len(state.episodes) == 3


def test_evaluations_at_the_start_at_each_interval_and_a_final_one():
    state, _ = _run()
    assert [(e.step, e.episodes) for e in state.evaluations] == [(0, 2), (20, 2), (40, 2), (60, 5)]


def _adam_steps(optimizer) -> int:
    return int(next(iter(optimizer.state.values()))["step"]) if optimizer.state else 0


def test_rnd_the_queue_and_pi_g_learn_from_pi_g_s_turns_alone_on_a_maze_and_a_goal_env():
    """Section 4.1 and Algorithm 1: pi_g's states go to RND and the queue, and pi_g updates
    with its own steps; pi_e's turns teach them nothing. One rule on every env."""
    import numpy as np

    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.learners.acer import ACERConfig
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.run.goal_env_training import GoalRun
    from novelty_pursuit.run.loop import run_turns as run
    from novelty_pursuit.run.acer_training import ACERRun
    from novelty_pursuit.envs import resolve_task

    # a maze: ACER's turns are rollouts of 20 x 4 steps
    config = TrainConfig(method="novelty-pursuit", steps=1600, learner=ACERConfig(replay_start=400)).resolved()
    state = ACERRun(config, resolve_task(config.env))
    pi_g_side, pi_e_side = state.sides()
    run(state, state.total_steps, pi_g_side, pi_e_side, Schedule(config.steps))
    rnd = state.explorer.tracker.estimator
    pi_g_steps = state.collector.env_steps
    assert pi_g_steps == state.exploit_collector.env_steps == 800
    assert rnd.obs_stats.count == pytest.approx(pi_g_steps, abs=1e-3)
    assert state.explorer.learner.iterations == pi_g_steps // 80 - 1  # the first rollout, at random: stored only
    state.close()

    # the sphere task: DDPG's turns are cycles of one episode per env (4 x 50 steps); pi_g's
    # first cycle acts at random (the queue is empty), then pursues goals
    adapter = GoalEnvAdapter("fetch-reach-spheres")
    try:
        goal = GoalRun(TrainConfig(env="fetch-reach-spheres", method="novelty-pursuit", steps=2000), adapter)
        run(goal, goal.total_steps, goal.explorer, goal.pi_e_side, Schedule(2000))
        assert goal.iteration == 10  # 5 cycles each
        assert goal.explorer.tracker.estimator.rnd.obs_stats.count == pytest.approx(5 * 200, abs=1e-3)
        assert goal.explorer.attempts == 4 * 4  # the four cycles after the first
        assert _adam_steps(goal.explorer.pi_g.ddpg.critic_opt) == 40 * 4  # learns on its own turns alone
        goal.collector.close()
        goal.tester.close()
    finally:
        adapter.close()
    assert np.isfinite(rnd.obs_stats.mean).all()


def test_overlap_collects_the_next_turn_beside_the_learning_with_the_policy_as_it_was_and_resumes(
        tmp_path, monkeypatch, corridor, fingerprint):
    """``--overlap``: the same numbers for a seed whatever the timing, pi_e's rollouts one
    update behind (so not the sequential run's numbers), the budget and the schedule as
    without it, and a run stopped after a resume point (a turn collected ahead held in it)
    resumes to the uninterrupted result."""
    import importlib

    from novelty_pursuit.cli import main

    run = ["train", "--env", corridor, "--method", "novelty-pursuit", "--steps", "960", "--checkpoint-interval",
           "320", "--hyperparams", "replay_start=160", "--eval-interval", "480", "--eval-episodes", "1",
           "--final-eval-episodes", "2", "--no-progress"]
    for name, extra in (("sequential", []), ("whole", ["--overlap"]), ("again", ["--overlap"])):
        assert main([*run, *extra, "--out", str(tmp_path / name)]) == 0
    assert fingerprint(tmp_path / "whole") == fingerprint(tmp_path / "again")
    assert fingerprint(tmp_path / "whole") != fingerprint(tmp_path / "sequential")

    def schedule(name):  # evaluation steps and the last training row's step
        rows = (tmp_path / name / "metrics.csv").read_text().splitlines()[1:]
        return sorted({r.split(",")[0] for r in rows if ",eval," in r}), rows[-1].split(",")[0]
    assert schedule("whole") == schedule("sequential")
    train_module = importlib.import_module("novelty_pursuit.run.driver")
    save_state, saved = train_module._save_state, []

    def save_then_crash(path, state):
        save_state(path, state)
        saved.append(state.ready is not None)
        if len(saved) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(train_module, "_save_state", save_then_crash)
    assert main([*run, "--overlap", "--out", str(tmp_path / "halted")]) != 0
    assert saved == [True, True]  # each resume point held the turn collected ahead
    monkeypatch.setattr(train_module, "_save_state", save_state)
    assert main(["train", "--resume", "--out", str(tmp_path / "halted"), "--no-progress"]) == 0
    assert fingerprint(tmp_path / "halted") == fingerprint(tmp_path / "whole")
