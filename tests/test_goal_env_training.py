import contextlib

import numpy as np
import pytest

pytest.importorskip("gymnasium_robotics")

from novelty_pursuit.config import NoveltyPursuitConfig  # noqa: E402
from novelty_pursuit.learners.ddpg import DDPGConfig  # noqa: E402
from novelty_pursuit.errors import NoveltyPursuitError  # noqa: E402
from novelty_pursuit.config import TrainConfig  # noqa: E402
from novelty_pursuit.goal_config import GOAL_PURSUIT, SphereTaskConfig  # noqa: E402


def without_task_setting(config: dict, name: str) -> dict:
    """A sphere run's config.json as written before the task's setting ``name`` existed."""
    return {**config, "task": {k: v for k, v in config["task"].items() if k != name}}
from novelty_pursuit.run.driver import train  # noqa: E402


def _config(method, seed=0):
    return TrainConfig(env="fetch-reach-spheres", method=method, steps=800, seed=seed, eval_interval=400, eval_episodes=4,
                           final_eval_episodes=4, learner=DDPGConfig(n_batches=2, hidden=32))


def test_novelty_pursuit_gives_pi_g_every_other_cycle_at_random_until_the_queue_holds_states(tmp_path):
    import csv

    result = train(_config("novelty-pursuit"), tmp_path / "run", progress=False)
    # 4 cycles of 4 envs: 0 pi_g at random (the queue is empty: Algorithm 1 fills it with randomly
    # collected states), 1 pi_e, 2 pi_g pursuing goals, 3 pi_e
    assert result.goal_attempts == 4
    rows = [r for r in csv.DictReader(open(tmp_path / "run" / "metrics.csv")) if r["phase"] == "train"]
    assert [r["policy"] for r in rows] == ["pi_g"] * 4 + ["pi_e"] * 4 + ["pi_g"] * 4 + ["pi_e"] * 4
    assert all(r["goal_reached"] == "" for r in rows[:4])  # no goal yet
    # pi_g's episodes carry how their goal pursuit ended, as on the mazes
    assert sum(int(r["goal_reached"]) for r in rows[8:12]) == result.goal_successes
    assert all(r["goal_reached"] == "" for r in rows if r["policy"] == "pi_e")
    assert [e.step for e in result.evaluations] == [0, 400, 800]
    assert len(result.evaluations[-1].returns) == 4
    assert all(-1.0 - 1e-6 <= r <= 4.0 for e in result.evaluations for r in e.returns)  # the task's range


def test_same_seed_same_weights_and_returns_another_seed_others(tmp_path):
    import torch

    from novelty_pursuit.run.checkpoint import load_checkpoint

    runs = {name: train(_config("bonus", seed), out_dir=tmp_path / name, progress=False)
            for name, seed in (("a", 0), ("b", 0), ("c", 1))}
    weights = {name: load_checkpoint(tmp_path / name / "checkpoints" / "final.pt")["model"]["main"] for name in runs}
    assert all(torch.equal(weights["a"][k], weights["b"][k]) for k in weights["a"])
    assert not all(torch.equal(weights["a"][k], weights["c"][k]) for k in weights["a"])
    assert [e.returns for e in runs["a"].evaluations] == [e.returns for e in runs["b"].evaluations]
    assert train(_config("vanilla"), progress=False).goal_attempts == 0
    summary = (tmp_path / "a" / "summary.json").read_text()
    assert '"final_spheres"' in summary and (tmp_path / "a" / "metrics.csv").is_file()


def test_evaluate_plays_the_saved_pi_e_as_the_final_evaluation_did(tmp_path, capsys):
    from novelty_pursuit.cli import main
    from novelty_pursuit.run.evaluate import evaluate

    run = train(_config("novelty-pursuit"), out_dir=tmp_path / "np", progress=False)
    replay = evaluate(tmp_path / "np", episodes=4)
    assert replay.checkpoint_step == 800 and len(replay.returns) == 4
    # FetchReach's arm starts in one place and the actor is deterministic: the same returns
    np.testing.assert_allclose(sorted(replay.returns), sorted(run.evaluations[-1].returns), atol=1e-5)
    assert main(["evaluate", "--checkpoint", str(tmp_path / "np" / "checkpoints" / "final.pt"), "--episodes", "2"]) == 0
    assert "return" in capsys.readouterr().out


def test_reproduce_fig4_on_the_sphere_task_reuses_finished_runs(tmp_path):
    from novelty_pursuit.grids.reproduce import reproduce_fig4
    from novelty_pursuit.grids.tables import format_final_returns

    out = tmp_path / "f4"
    rows = reproduce_fig4(out, env="fetch-reach-spheres", seeds=1, steps=400, workers=1, methods=("vanilla",),
                          progress=False)
    assert rows[0]["label"] == "vanilla" and "final_spheres_mean" in rows[0]
    assert "spheres caught" in format_final_returns(rows)
    summary = out / "runs" / "vanilla" / "seed-0" / "summary.json"
    written = summary.stat().st_mtime_ns
    reproduce_fig4(out, env="fetch-reach-spheres", seeds=1, steps=400, workers=1, methods=("vanilla",), progress=False)
    assert summary.stat().st_mtime_ns == written  # the finished run was reused, not rerun
    assert (out / "figure4.png").is_file() and (out / "figure4_final.csv").is_file()


@pytest.mark.parametrize("selection", ["novelty", "min-density"])  # the queue, or MEGA's density and cut-off
def test_a_run_stopped_after_a_resume_point_resumes_to_the_uninterrupted_result(tmp_path, monkeypatch, capsys,
                                                                                selection):
    import importlib

    from novelty_pursuit.run.checkpoint import load_checkpoint
    from novelty_pursuit.cli import main

    module = importlib.import_module("novelty_pursuit.run.driver")  # the one driver writes every resume point
    args = ["train", "--env", "fetch-reach-spheres", "--method", "novelty-pursuit", "--steps", "1400",
            "--checkpoint-interval", "400", "--hyperparams", "n_batches=2", "--hyperparams", "hidden=32", "--no-progress",
            "--goal-selection", selection]
    assert main([*args, "--out", str(tmp_path / "whole")]) == 0
    save, saved = module._save_state, []

    def save_then_crash(path, state):  # the process dies right after its second resume point
        save(path, state)
        saved.append(state.total_steps())
        if len(saved) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(module, "_save_state", save_then_crash)
    halted = tmp_path / "halted"
    assert main([*args, "--out", str(halted)]) != 0
    assert saved == [400, 800] and not (halted / "checkpoints" / "final.pt").exists()
    monkeypatch.setattr(module, "_save_state", save)
    capsys.readouterr()
    assert main(["train", "--resume", "--out", str(halted), "--no-progress"]) == 0
    assert "novelty-pursuit on fetch-reach-spheres:" in capsys.readouterr().out  # the run's env, not the default

    def fingerprint(out):
        model = load_checkpoint(out / "checkpoints" / "final.pt")["model"]
        return {k: v.tolist() for k, v in model["main"].items()}, (out / "metrics.csv").read_bytes()

    assert fingerprint(halted) == fingerprint(tmp_path / "whole")
    assert not (halted / "checkpoints" / "resume.pt").exists()
    assert main(["train", "--resume", "--out", str(halted), "--no-progress"]) == 2  # finished: nothing to resume


def test_pi_e_leads_plays_pi_e_s_greedy_actions_first_then_pursues_the_goal():
    from novelty_pursuit.learners.agents import ReplayDDPG
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.pursuit.goal_pursuit import GoalPursuitActor
    from novelty_pursuit.run.collect import EpisodeCollector

    adapter = GoalEnvAdapter("fetch-reach-spheres")
    cfg = DDPGConfig(hidden=32)
    rng = np.random.default_rng

    def learner(goal_conditioned, seed):
        return ReplayDDPG.for_env(adapter, cfg, 0.98, (-1.0, 4.0), rng(seed), rng(seed + 1),
                                  goal_conditioned=goal_conditioned)

    pi_e, pi_g = learner(False, 0), learner(True, 2)
    goals = np.tile([[1.45, 0.5, 0.55]], (4, 1)).astype(np.float32)  # far from the start: not reached early
    has_goal = np.array([True, True, True, False])
    actor = GoalPursuitActor(pi_g.ddpg, adapter, rng(4), leader=pi_e, lead_max=20, lead_rng=rng(5))
    actor.start(goals, has_goal)
    lead = actor.lead.copy()
    assert lead[3] == 0 and lead[:3].max() > 0  # an episode without a goal has no leader
    seen = []
    collector = EpisodeCollector(adapter, 4, seed=0)
    batch, _ = collector.collect(lambda o, ag, g: seen.append(o.copy()) or actor(o, ag, g))
    for t, obs in enumerate(seen):
        greedy = pi_e.act(obs, np.zeros((4, 0)), explore=False)
        for i in range(4):
            # the leader's greedy action exactly while it leads; pi_g's noisy pursuit or random after
            assert np.allclose(batch["actions"][i, t], greedy[i]) == (t < lead[i])
    # lead 0 is the paper's explorer: no leader's action in the episode
    plain = GoalPursuitActor(pi_g.ddpg, adapter, rng(4), leader=pi_e, lead_max=0, lead_rng=rng(5))
    plain.start(goals, has_goal)
    assert not plain.lead.any()
    collector.close()
    adapter.close()
    with pytest.raises(NoveltyPursuitError, match="pi_e_leads"):
        TrainConfig(env="fetch-reach-spheres", method="vanilla", task=SphereTaskConfig(pi_e_leads=10)).validate()


def test_a_ddpg_her_run_cannot_be_resumed_or_plotted_and_says_so_in_one_line(tmp_path):
    from tests.test_cli import assert_one_line_error, run_cli

    out = tmp_path / "her"
    assert run_cli("train", "--env", "gym:FetchReach-v4", "--steps", "400", "--hyperparams", "n_batches=2", "--hyperparams", "hidden=32", "--no-progress", "--out", str(out)).returncode == 0
    assert_one_line_error(run_cli("train", "--resume", "--out", str(out)), "keep no resume point", "--force")
    assert_one_line_error(run_cli("plot", str(out), "--out", str(tmp_path / "c.png")), "DDPG + HER", "success.png")
    # its one method is named as its runs are labelled; another method is refused in one line
    named = tmp_path / "named"
    assert run_cli("train", "--env", "gym:FetchReach-v4", "--method", "ddpg+her", "--steps", "400", "--hyperparams", "n_batches=2", "--hyperparams", "hidden=32", "--no-progress", "--out", str(named)).returncode == 0
    def numbers(run):  # its curve, less the speed
        import csv

        return [{k: v for k, v in row.items() if k != "steps_per_s"}
                for row in csv.DictReader((run / "metrics.csv").open())]

    assert numbers(named) == numbers(out) and len(numbers(out)) > 0  # the same run
    assert_one_line_error(run_cli("train", "--env", "gym:FetchReach-v4", "--method", "vanilla", "--out",
                                  str(tmp_path / "v")), "its one method, ddpg+her")
    assert not (tmp_path / "v").exists()


def test_value_bound_state_caps_pi_e_by_the_spheres_left_plus_what_a_bonus_can_add_and_her_refuses_it(tmp_path, capsys):
    import pickle

    from novelty_pursuit.pursuit.bonus import BONUS_CLIP
    from novelty_pursuit.cli import main
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.run.goal_env_training import GoalRun

    adapter = GoalEnvAdapter("fetch-reach-spheres")
    obs = np.zeros((3, adapter.obs_dim))
    obs[0, -4:], obs[1, -4:] = 1.0, [1.0, 0.0, 0.0, 1.0]  # the flags of the spheres left
    gamma = 1.0 - 1.0 / adapter.horizon
    for method, slack in (("vanilla", 0.0), ("bonus", 0.01 * BONUS_CLIP / (1.0 - gamma))):
        state = GoalRun(TrainConfig(env="fetch-reach-spheres", method=method, learner=DDPGConfig(value_bound="state")), adapter)
        pi_e = pickle.loads(pickle.dumps(state.pi_e))  # as a resume point holds it
        bound = pi_e.return_bound(obs) + pi_e.bound_slack
        np.testing.assert_allclose(bound, np.array([4.0, 2.0, 0.0]) + slack, rtol=1e-6)
    # DDPG + HER learns the goal reward; FetchReach's own return has no bound per state: one line
    # each, nothing written
    out = tmp_path / "refused"
    for command, option, says in (("train", ["--hyperparams", "value_bound=state"], "DDPG + HER learns the goal reward"),
                                  ("train", ["--hyperparams", "n_step=3"], "DDPG + HER learns the goal reward, relabelled"),
                                  ("explore", ["--hyperparams", "n_step=3"], "explore's pi_g learns the goal reward")):
        assert main([command, "--env", "gym:FetchReach-v4", *option, "--steps", "400", "--no-progress",
                     "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and says in err[0], err
    with pytest.raises(NoveltyPursuitError, match="DDPG \\+ HER learns the goal reward"):
        train(TrainConfig(env="gym:FetchReach-v4", learner=DDPGConfig(value_bound="state")), out, progress=False)
    assert not out.exists()


def test_pi_e_learner_td3_nstep_changes_pi_e_s_ddpg_alone_and_is_the_sphere_tasks_option(capsys):
    from novelty_pursuit.cli import main
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.run.goal_env_training import GoalRun

    adapter = GoalEnvAdapter("fetch-reach-spheres")
    for learner, twin, update in (("paper", False, "cycle"), ("td3-nstep", True, "step")):
        for method in ("vanilla", "novelty-pursuit"):
            state = GoalRun(TrainConfig(env="fetch-reach-spheres", method=method, task=SphereTaskConfig(pi_e_learner=learner)), adapter)
            pi_e = state.pi_e.ddpg
            assert (pi_e.config.twin_critics, pi_e.config.target_update) == (twin, update)
            assert pi_e.main.critic2 is not None if twin else pi_e.main.critic2 is None
            assert pi_e.config.action_l2 == 1.0  # baselines' action penalty (A.5) either way
            if method == "novelty-pursuit":  # pi_g keeps A.5's DDPG + HER
                pi_g = state.explorer.pi_g.ddpg.config
                # (its action penalty baselines' 1.0 under the default HER reward; times eps under Eq. 3's)
                assert (pi_g.twin_critics, pi_g.target_update, pi_g.action_l2) == (False, "cycle", 1.0)
    # td3-nstep: TD3 with Q(s') capped by the spheres left and 3-step targets, for pi_e alone
    state = GoalRun(TrainConfig(env="fetch-reach-spheres", method="novelty-pursuit", task=SphereTaskConfig(pi_e_learner="td3-nstep")), adapter)
    pi_e = state.pi_e
    assert (pi_e.ddpg.config.twin_critics, pi_e.ddpg.config.n_step, pi_e.ddpg.config.value_bound) == (True, 3, "state")
    assert pi_e.return_bound is not None
    pi_g = state.explorer.pi_g
    assert (pi_g.ddpg.config.n_step, pi_g.ddpg.config.value_bound, pi_g.return_bound) == (1, "range", None)
    for args in (["train", "--env", "four-rooms"], ["reproduce", "fig4", "--env", "four-rooms"]):
        assert main([*args, "--pi-e-learner", "td3-nstep", "--out", "unused"]) == 2
        assert "--pi-e-learner is the four-sphere task's option, not four-rooms's" in capsys.readouterr().err


def test_td3_nstep_is_the_sphere_task_s_preset_and_older_runs_read_as_a5_s_ddpg():
    """The paper's rows learn pi_e with A.5's DDPG, ours with td3-nstep and the task's action
    penalty; a run written before the learner was a setting (a version, no ``pi_e_learner``) ran
    A.5's DDPG, as do settings given without a version (a sweep's); a 0.6.7 run of ours' settings
    is reused as this version's."""
    from novelty_pursuit.grids.grid import same_numbers
    from novelty_pursuit.variants import with_variant

    assert (TrainConfig(env="fetch-reach-spheres").task.pi_e_learner, TrainConfig(env="fetch-reach-spheres").pi_e_ddpg().n_step) == ("paper", 1)
    ours = with_variant(TrainConfig(env="fetch-reach-spheres", seed=2), "novelty-pursuit-plus")
    assert (ours.task.pi_e_learner, ours.pi_e_ddpg().n_step, ours.task.pi_e_action_l2) == ("td3-nstep", 3, 0.02)
    saved = without_task_setting(ours.to_dict(), "pi_e_learner")
    assert TrainConfig.from_dict({**saved, "version": "0.6.3"}).task.pi_e_learner == "paper"
    assert TrainConfig.from_dict({k: v for k, v in saved.items() if k != "version"}).task.pi_e_learner == "paper"
    wanted = ours.to_dict()
    assert same_numbers({**wanted, "version": "0.6.7"}, wanted)
    assert not same_numbers({**wanted, "version": "0.6.7", "task": {**wanted["task"], "pi_e_learner": "paper"}}, wanted)


def test_the_sphere_task_s_named_variants_set_their_settings_and_are_refused_elsewhere(capsys):
    """pi_e leading pi_g sets ``pi_e_leads`` and pi_g's target schedule (a part's field) and
    leaves pi_e's learner as given; A.5's rows set the learner alone; each saved config reads
    back as its row; on a maze those rows are a one-line refusal, and the sphere task's
    default rows add the pi_e-leads variant."""
    from novelty_pursuit.cli import main
    from novelty_pursuit.cli.commands import target_methods
    from novelty_pursuit.cli.parser import build_parser
    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.variants import FIG4_ROWS, SPHERE_FIG4_ROWS, SPHERE_VARIANTS, variant_label, with_variant

    base = TrainConfig(env="fetch-reach-spheres", seed=1)
    leads = with_variant(base, "novelty-pursuit-pi-e-leads")
    assert (leads.method, leads.task.pi_e_leads, leads.learner.target_update) == ("novelty-pursuit", 25, "step")
    ours = with_variant(base, "novelty-pursuit-plus")
    assert leads.task.pi_e_learner == ours.task.pi_e_learner and ours.learner.target_update == base.learner.target_update == "cycle"
    assert leads.pi_e_ddpg() == ours.pi_e_ddpg()  # pi_e's learner is ours' either way
    paper = with_variant(base, "bonus-paper-ddpg")
    assert (paper.method, paper.task.pi_e_learner, paper.task.pi_e_leads) == ("bonus", "paper", 0)
    for label in (*SPHERE_VARIANTS, "vanilla", "bonus", "novelty-pursuit", "bonus-achieved-goal"):
        config = with_variant(base, label)
        config.validate()
        assert variant_label(TrainConfig.from_dict(config.to_dict()).to_dict()) == label
        with pytest.raises(NoveltyPursuitError, match="no row for four-rooms") if label in SPHERE_VARIANTS else \
                contextlib.nullcontext():
            assert variant_label(with_variant(TrainConfig(env="four-rooms"), label).to_dict()) == label
    assert main(["reproduce", "fig4", "--env", "four-rooms", "--methods", "vanilla-paper-ddpg", "--out",
                 "unused"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "vanilla-paper-ddpg is no row for four-rooms" in err[0], err
    parser = build_parser()
    assert target_methods(parser.parse_args(["reproduce", "fig4", "--env", "fetch-reach-spheres"])) == SPHERE_FIG4_ROWS
    assert target_methods(parser.parse_args(["reproduce", "fig4", "--env", "four-rooms"])) == FIG4_ROWS


def test_one_train_runs_every_env_s_config_to_one_result_with_the_env_s_success(tmp_path):
    """``novelty_pursuit.train`` runs the sphere task's DDPG and DDPG + HER as it runs ACER (one
    driver, one result), each success as its env defines it."""
    import json

    import novelty_pursuit

    spheres = novelty_pursuit.train(_config("vanilla"), tmp_path / "spheres", progress=False)
    assert isinstance(spheres, novelty_pursuit.TrainResult) and spheres.steps == 800
    final = spheres.evaluations[-1]
    assert final.successes == [s > 0 for s in final.spheres]  # a sphere caught
    assert json.loads((tmp_path / "spheres" / "summary.json").read_text())["final_spheres"] == np.mean(final.spheres)
    her = novelty_pursuit.train(TrainConfig(env="gym:FetchReach-v4", steps=200), tmp_path / "her", progress=False)
    tests = her.evaluations[-1]  # the epoch's test episodes: their desired goal reached
    assert her.curve[-1]["test_success"] == tests.success_rate and len(tests.successes) == 4 * 10
    assert json.loads((tmp_path / "her" / "summary.json").read_text())["final_test_success"] == tests.success_rate
    with pytest.raises(NoveltyPursuitError, match="no resume point"):
        novelty_pursuit.train(TrainConfig(env="gym:FetchReach-v4", steps=200), tmp_path / "her", resume=True)


def test_pi_g_reward_shaping_pays_eq_3_with_the_euclidean_distance_in_place_of_the_sparse_reward():
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.run.goal_env_training import GoalRun

    adapter = GoalEnvAdapter("fetch-reach-spheres")
    rng = np.random.default_rng(0)
    runs = {kind: GoalRun(TrainConfig(env="fetch-reach-spheres", method="novelty-pursuit", task=SphereTaskConfig(pi_g_reward=kind), learner=DDPGConfig(hidden=32)),
                          adapter) for kind in ("her", "shaping")}
    T = adapter.horizon
    achieved = np.cumsum(rng.normal(0, 0.02, (2, T + 1, 3)), axis=1) + np.array([1.3, 0.75, 0.55])
    desired = np.repeat(achieved[:, -1:], T, axis=1)  # each pursued the goal it ends at: reached at T
    rewards = rng.choice([-0.02, 0.98], (2, T)).astype(np.float32)  # the env's: a sphere now and then
    obs = rng.normal(size=(2, T + 1, adapter.obs_dim))
    actions = rng.uniform(-1, 1, (2, T, adapter.action_dim))
    batches = {}
    for kind, state in runs.items():
        pi_g = state.explorer.pi_g
        pi_g.store(obs, achieved, desired, actions, rewards)
        batches[kind] = pi_g.replay.sample(512, np.random.default_rng(1), pi_g.replay_k, pi_g.compute_reward,
                                           env_reward_weight=pi_g.env_reward_weight, shaping=pi_g.shaping)
    her, shaped = batches["her"], batches["shaping"]
    e, t = shaped["episode"], shaped["t"]
    d = np.linalg.norm
    eq3 = d(achieved[e, t] - shaped["goal"], axis=-1) - d(achieved[e, t + 1] - shaped["goal"], axis=-1)
    # Eq. 3 and the env's reward (weight 1, A.5), no success reward beside them
    assert np.allclose(shaped["reward"], eq3 + rewards[e, t], atol=1e-5)
    # the same draws under her: the env's sparse goal reward (Fetch's -1/0) where Eq. 3 stood
    assert np.array_equal(her["episode"], e) and np.array_equal(her["t"], t)
    sparse = adapter.compute_reward(achieved[e, t + 1], her["goal"])
    assert set(np.unique(sparse)) == {-1.0, 0.0}
    assert np.allclose(her["reward"], sparse + rewards[e, t], atol=1e-5)
    # undiscounted, an episode's shaping telescopes to how much nearer its goal it ended (A.1)
    shaping = runs["shaping"].explorer.pi_g.shaping
    per_step = shaping(achieved[0, :-1], achieved[0, 1:], desired[0])
    assert per_step.sum() == pytest.approx(d(achieved[0, 0] - desired[0, 0]), abs=1e-4)
    # pi_g's action penalty follows the reward's scale: baselines' 1.0 for -1 a step, 1.0 x eps for distance
    assert runs["her"].explorer.pi_g.ddpg.config.action_l2 == 1.0
    assert runs["shaping"].explorer.pi_g.ddpg.config.action_l2 == pytest.approx(adapter.goal_space.threshold)
    # the critic's targets are bounded by the goal space's diagonal a step, and the sphere's +1
    lo, hi = runs["shaping"].explorer.pi_g.ddpg.clip_range
    assert hi == pytest.approx((shaping.bound + 1.0) / (1 - runs["shaping"].explorer.pi_g.ddpg.gamma))
    adapter.close()
    # MEGA's value cut-off needs a value of arriving, which a shaped pi_g does not learn: off there
    mega = NoveltyPursuitConfig(**{**GOAL_PURSUIT, "goal_selection": "min-density"})
    for kind, cut in (("her", True), ("shaping", False)):
        state = GoalRun(TrainConfig(env="fetch-reach-spheres", task=SphereTaskConfig(pi_g_reward=kind), pursuit=mega, learner=DDPGConfig(hidden=32)), adapter)
        assert (state.explorer.tracker.cutoff is not None) == cut
    adapter.close()


def test_pi_g_reward_is_her_by_default_and_before_the_setting_and_eq_3_a_named_row(capsys):
    from novelty_pursuit.cli import main
    from novelty_pursuit.variants import NAMED_VARIANTS, SPHERE_VARIANTS, with_variant

    assert TrainConfig(env="fetch-reach-spheres").task.pi_g_reward == "her"  # A.5 reports FetchReach's returns with HER
    written = {**without_task_setting(TrainConfig(env="fetch-reach-spheres", seed=3).to_dict(), "pi_g_reward"),
               "version": "0.7.0"}  # a config written before the setting
    assert TrainConfig.from_dict(written) == TrainConfig(env="fetch-reach-spheres", seed=3)  # 0.7.0's runs are the default row's
    # vanilla and bonus have no pi_g: their runs read as today's, so they stay reused
    assert TrainConfig.from_dict({**written, "method": "vanilla"}) == TrainConfig(env="fetch-reach-spheres", seed=3, method="vanilla")
    # 0.8.0's default, Eq. 3, is a row of its own; a run of either keeps its setting when read back
    eq3 = with_variant(TrainConfig(env="fetch-reach-spheres", seed=3), "novelty-pursuit-eq3")
    assert (eq3.method, eq3.task.pi_g_reward) == ("novelty-pursuit", "shaping") and "novelty-pursuit-eq3" in NAMED_VARIANTS
    assert TrainConfig.from_dict({**eq3.to_dict(), "version": "0.8.0"}) == eq3
    assert "novelty-pursuit-her" not in SPHERE_VARIANTS  # the default row is HER's
    assert with_variant(TrainConfig(env="fetch-reach-spheres"), "novelty-pursuit-pi-e-leads").task.pi_g_reward == "her"  # as measured
    assert main(["train", "--env", "fetch-reach-spheres", "--method", "vanilla", "--goal-reward", "her",
                 "--out", "unused"]) == 2
    err = capsys.readouterr().err
    assert "--goal-reward is pi_g's goal reward; vanilla has no pi_g" in err and err.count("\n") == 1
    from novelty_pursuit.cli.commands import goal_config, refuse_unread
    from novelty_pursuit.cli.parser import parse_args
    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.run.kinds import run_kind

    # one option on every family: the sphere task's field and explore's on a goal env
    for command, cls, field, values in (("train", TrainConfig, "pi_g_reward", {"her": "her", "shaping": "shaping"}),
                                        ("explore", ExploreConfig, "pi_g_shaping",
                                         {"her": "none", "shaping": "experience"})):
        for given, held in values.items():
            env = "fetch-reach-spheres" if command == "train" else "gym:FetchReach-v4"
            args = parse_args([command, "--env", env, "--method", "novelty-pursuit", "--goal-reward", given,
                               "--out", "unused"])
            changed = refuse_unread(args, run_kind(command, env))
            config = goal_config(cls, args, changed)
            assert getattr(config.task if command == "train" else config, field) == held



def test_goal_reward_given_with_a_named_row_is_kept_over_the_row_s_setting(tmp_path):
    """ours (novelty-pursuit-plus) shapes explore's pi_g on a goal env; --goal-reward her beside
    it is the user's and wins, as every option given beside a named row does."""
    import json

    from novelty_pursuit.cli import main

    for reward, shaping in (("her", "none"), ("shaping", "experience")):
        out = tmp_path / reward
        assert main(["explore", "--env", "gym:FetchReach-v4", "--method", "novelty-pursuit-plus", "--goal-reward",
                     reward, "--steps", "200", "--hyperparams", "n_batches=1", "hidden=16", "--no-progress",
                     "--out", str(out)]) == 0
        assert json.loads((out / "config.json").read_text())["pi_g_shaping"] == shaping
