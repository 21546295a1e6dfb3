import json

import pytest

from novelty_pursuit.cli import main
from novelty_pursuit.variants import TABLE1_ROWS
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.config import EXPLORE_METHODS
from novelty_pursuit.grids.reproduce import PAPER_TABLE1, reproduce_table1
from novelty_pursuit.run.run_dir import write_record


def test_table1_runs_every_variant_and_resumes(tmp_path, corridor):
    out = tmp_path / "t1"
    rows = reproduce_table1(out, seeds=2, steps=320, workers=2, env=corridor, progress=False)
    assert [r["method"] for r in rows] == list(TABLE1_ROWS)
    assert set(EXPLORE_METHODS) < set(TABLE1_ROWS)
    assert all(r["seeds"] == 2 for r in rows)
    # the named variant: the bonus method with the achieved goal's RND, a folder and row of its own
    for label, inputs in (("bonus", "observation"), ("bonus-achieved-goal", "achieved-goal")):
        config = json.loads((out / "runs" / label / "seed-0" / "config.json").read_text())
        assert (config["method"], config["pursuit"]["bonus_inputs"]) == ("bonus", inputs)
    assert rows[0]["gap_closed"] == pytest.approx(0.0)  # random closes none of its own gap
    for name in ("table1.csv", "table1.md", "table1.json", "figure7.png"):
        assert (out / name).exists(), name
    results = sorted(out.glob("runs/*/seed-*/summary.json"))
    assert len(results) == 2 * len(TABLE1_ROWS)
    stamps = {p: p.stat().st_mtime_ns for p in results}

    # an interrupted reproduction: one run lost its result; only it runs again
    lost = out / "runs" / "novelty-pursuit" / "seed-1" / "summary.json"
    lost.unlink()
    again = reproduce_table1(out, seeds=2, steps=320, workers=1, env=corridor, progress=False)
    assert lost.exists()
    assert all(p.stat().st_mtime_ns == t for p, t in stamps.items() if p != lost)
    assert [r["entropy_mean"] for r in again] == [r["entropy_mean"] for r in rows]  # same seeds, same numbers
    assert [r["entropy_std"] for r in again] == [r["entropy_std"] for r in rows]

    # different settings are not mistaken for finished runs, nor replaced without force
    with pytest.raises(NoveltyPursuitError, match="other settings"):
        reproduce_table1(out, seeds=1, steps=400, workers=2, env=corridor, progress=False)
    reproduce_table1(out, seeds=1, steps=400, workers=2, env=corridor, progress=False, force=True)
    assert json.loads((out / "runs" / "random" / "seed-0" / "summary.json").read_text())["steps"] == 400


def test_table1_bad_input(tmp_path):
    with pytest.raises(NoveltyPursuitError, match="seeds"):
        reproduce_table1(tmp_path / "x", seeds=0)
    with pytest.raises(NoveltyPursuitError, match="unknown environment"):
        reproduce_table1(tmp_path / "x", env="nowhere")
    blocker = tmp_path / "file"
    blocker.write_text("keep")
    with pytest.raises(NoveltyPursuitError, match="not a folder"):
        reproduce_table1(blocker, seeds=1)
    assert blocker.read_text() == "keep"


def test_explore_cli_json(capsys, corridor):
    assert main(["explore", "--env", corridor, "--method", "random", "--steps", "400", "--seed", "1", "--json",
                 "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("entropy", "max_entropy", "visited_cells", "reachable_cells", "steps", "method", "env", "seed"):
        assert key in summary
    assert summary["steps"] == 400 and summary["reachable_cells"] == 6 and summary["seed"] == 1


@pytest.mark.parametrize(("args", "words"), [
    (("--method", "greedy"), "unknown method"),
    (("--goal-reward", "magic"), "unknown goal reward"),
    (("--temperature", "0"), "temperature must be positive"),
    (("--queue-size", "-1"), "--queue-size must be in [1,"),
    (("--steps", "0"), "--steps must be in [1,"),
    (("--goal-distance", "manhattan"), "unknown goal distance"),
    (("--goal-input", "sideways"), "unknown goal input"),
    (("--rnd-inputs", "pixels"), "unknown rnd inputs"),
    (("--goal-entropy-coef", "-1"), "goal-entropy-coef must be non-negative"),
    (("--hyperparams", "rmsprop_form=adam"), "unknown rmsprop form"),
])
def test_explore_cli_bad_input(capsys, args, words):
    assert main(["explore", "--no-progress", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]


def test_explore_cli_refuses_a_non_empty_out(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.json").write_text("mine")
    assert main(["explore", "--steps", "80", "--out", str(out), "--no-progress"]) == 2
    assert (out / "summary.json").read_text() == "mine"


@pytest.mark.parametrize("version", [None, "0.2.0"])
def test_a_run_written_by_another_version_is_not_reused(tmp_path, corridor, version):
    from novelty_pursuit import __version__

    out, run = tmp_path / "t1", tmp_path / "t1" / "runs" / "random" / "seed-0"
    kwargs = dict(seeds=1, steps=160, workers=1, env=corridor, methods=("random",), progress=False)
    reproduce_table1(out, **kwargs)
    saved = json.loads((run / "config.json").read_text())
    assert saved["version"] == __version__
    stamp = (run / "summary.json").stat().st_mtime_ns
    reproduce_table1(out, **kwargs)
    assert (run / "summary.json").stat().st_mtime_ns == stamp  # this version's run is reused
    if version is None:
        del saved["version"]  # as versions before 0.3.0 wrote it
    else:
        saved["version"] = version
    (run / "config.json").write_text(json.dumps(saved))
    with pytest.raises(NoveltyPursuitError, match="other settings .*version"):
        reproduce_table1(out, **kwargs)  # never taken as current, never replaced unasked
    reproduce_table1(out, **kwargs, force=True)
    assert (run / "summary.json").stat().st_mtime_ns != stamp
    assert json.loads((run / "config.json").read_text())["version"] == __version__


def test_a_run_saved_before_a_setting_was_added_is_reused_at_the_value_every_run_has(tmp_path, corridor):
    out, run = tmp_path / "t1", tmp_path / "t1" / "runs" / "novelty-pursuit" / "seed-0"
    kwargs = dict(seeds=1, steps=160, workers=1, env=corridor, methods=("novelty-pursuit",), progress=False)
    reproduce_table1(out, **kwargs)
    saved = json.loads((run / "config.json").read_text())
    stamp = (run / "summary.json").stat().st_mtime_ns
    del saved["pursuit"]["her_relabel_prob"]  # as if written before the setting existed
    (run / "config.json").write_text(json.dumps(saved))
    write_record(run)  # as that version finished it
    reproduce_table1(out, **kwargs)
    assert (run / "summary.json").stat().st_mtime_ns == stamp  # reused, not run again
    saved["pursuit"]["her_unit"] = "piece"  # a setting this version has not (one dropped before 1.0)
    (run / "config.json").write_text(json.dumps(saved))
    write_record(run)
    with pytest.raises(NoveltyPursuitError, match="other settings"):
        reproduce_table1(out, **kwargs)


def test_fig4_passes_acer_options_to_every_run_and_resumes(tmp_path, corridor, capsys):
    out = tmp_path / "f4"
    args = ["reproduce", "fig4", "--env", corridor, "--seeds", "1", "--steps", "320", "--workers", "1",
            "--out", str(out), "--no-progress", "--hyperparams", "entropy_coef=0.01"]
    assert main(args) == 0
    configs = {m: json.loads((out / "runs" / m / "seed-0" / "config.json").read_text())
               for m in ("vanilla", "bonus", "novelty-pursuit")}
    assert {m: c["learner"]["entropy_coef"] for m, c in configs.items()} == dict.fromkeys(configs, 0.01)
    assert (out / "figure4.png").exists() and (out / "figure4_final.csv").exists()
    stamps = {m: (out / "runs" / m / "seed-0" / "summary.json").stat().st_mtime_ns for m in configs}
    assert main(args) == 0
    assert {m: (out / "runs" / m / "seed-0" / "summary.json").stat().st_mtime_ns for m in configs} == stamps
    assert "novelty-pursuit" in capsys.readouterr().out


def test_paper_table1_is_quoted_as_printed():
    # Table 1 of the paper, mean ± std over 5 seeds
    printed = {"random": (5.129, 0.021), "bonus": (5.138, 0.085), "novelty-pursuit": (5.285, 0.073),
               "novelty-pursuit-planning-oracle": (5.513, 0.077), "novelty-pursuit-counts-oracle": (5.409, 0.059),
               "novelty-pursuit-oracles": (5.627, 0.001)}
    assert PAPER_TABLE1 == printed


def test_the_papers_numbers_stand_only_beside_its_own_maze(tmp_path, corridor):
    rows = reproduce_table1(tmp_path / "t", seeds=1, steps=160, workers=1, env=corridor, methods=("random",),
                            progress=False)
    assert all(r["paper_mean"] != r["paper_mean"] for r in rows)  # NaN: the paper has no corridor
    assert "5.129" not in (tmp_path / "t" / "table1.md").read_text()


def test_fig4_draws_and_lists_peer_runs_of_the_same_env_budget_and_version(tmp_path, corridor):
    """A folder as benchmarks/peers.py writes it joins Figure 4 as "(peer)", also when an
    older version whose peer numbers were the same wrote it; one of another budget, or of a
    version before the peers' numbers last changed (NUMBERS_SINCE), does not."""
    from novelty_pursuit.grids.reproduce import reproduce_fig4
    from novelty_pursuit.run.run_dir import MetricsWriter, write_json
    from novelty_pursuit.version import NUMBERS_SINCE

    out = tmp_path / "f4"
    since = NUMBERS_SINCE["peers"]
    for seed, steps, final, version in ((0, 320, 0.5, since), (1, 999, -1.0, since), (2, 320, 1.0, "0.5.0")):
        run = out / "runs" / "sb3-ppo" / f"seed-{seed}"
        run.mkdir(parents=True)
        write_json(run / "config.json", {"method": "sb3-ppo", "env": corridor, "seed": seed, "steps": steps,
                                         "peer": True, "version": version})
        writer = MetricsWriter(run)
        writer.evaluation(0, [-1.0, -1.0], [30, 30], "sb3-ppo")
        writer.evaluation(320, [final, final], [10, 10], "sb3-ppo")
        writer.close()
        write_json(run / "summary.json", {"method": "sb3-ppo", "seed": seed, "final_return": final,
                                          "final_success_rate": float(final > 0), "ever_succeeded": final > 0,
                                          "final_episodes": 2, "peer": True})
    rows = reproduce_fig4(out, env=corridor, seeds=3, steps=320, workers=2, methods=("vanilla",), progress=False)
    peer = next(r for r in rows if r["label"] == "sb3-ppo (peer)")
    assert peer["seeds"] == 1 and peer["final_return_mean"] == 0.5  # not the 999-step run, nor 0.2.0's
    assert "sb3-ppo (peer)" in (out / "figure4.csv").read_text()


def test_grid_progress_counts_finished_runs_and_the_steps_of_running_ones(tmp_path, corridor):
    from tqdm import tqdm

    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.grids.grid import GridProgress, steps_so_far
    from novelty_pursuit.run.run_dir import read_metrics
    from novelty_pursuit.run.driver import train

    run = tmp_path / "run"
    train(TrainConfig(env=corridor, steps=400, eval_episodes=1, final_eval_episodes=1), out_dir=run, progress=False)
    last = read_metrics(run / "metrics.csv")[-1]["step"]
    assert steps_so_far(run) == last
    text = (run / "metrics.csv").read_text()
    cut = text.rstrip("\n").rfind("\n") + 5  # the last row half written: the one before it counts
    (run / "metrics.csv").write_text(text[:cut])
    assert steps_so_far(run) == int(text[:cut].splitlines()[-2].split(",")[0])
    assert steps_so_far(tmp_path / "nothing") == 0

    import io

    bar = tqdm(total=3, file=io.StringIO())
    progress = GridProgress(bar, [(("a", 1), None, run)], {("b", 0): {"steps": 1000}})
    assert progress.env_steps() == 1000 + steps_so_far(run)
    progress.finished(("a", 1), {"steps": 400})
    assert progress.env_steps() == 1400 and bar.n == 1 and "env_steps=1,400" in bar.postfix


def test_a_finished_run_is_reused_whatever_its_vector_env_but_not_at_other_settings(tmp_path, corridor):
    import dataclasses

    from novelty_pursuit import ACERConfig, TrainConfig
    from novelty_pursuit.grids.grid import run_all, run_train

    base = TrainConfig(env=corridor, steps=160, max_episode_steps=20, eval_interval=80, eval_episodes=1,
                       final_eval_episodes=1, learner=ACERConfig(replay_start=80))

    def grid(config):
        return run_all(tmp_path / "grid", {("vanilla", 0): config}, run_train, 1, False, "t",
                       slow_first=lambda key: 0)

    first = grid(base)
    summary = tmp_path / "grid" / "runs" / "vanilla" / "seed-0" / "summary.json"
    stamp = summary.stat().st_mtime_ns
    # where the envs step changes no number (tests/reliability/test_run_folders.py): reused
    assert grid(dataclasses.replace(base, vector_env="subprocess")) == first
    assert summary.stat().st_mtime_ns == stamp
    with pytest.raises(NoveltyPursuitError, match="other settings"):
        grid(dataclasses.replace(base, seed=1, learner=ACERConfig(replay_start=40)))


def test_a_version_that_changes_one_family_s_numbers_keeps_the_others_finished_runs(tmp_path, corridor, monkeypatch):
    import novelty_pursuit.run.run_record as run_record
    import novelty_pursuit.version as version

    out = tmp_path / "t1"
    reproduce_table1(out, seeds=1, steps=320, workers=1, env=corridor, methods=("random",), progress=False)
    result = out / "runs" / "random" / "seed-0" / "summary.json"
    stamp = result.stat().st_mtime_ns
    # a later version whose changes altered SuperMarioBros' numbers only: the maze run stays
    written = version.__version__
    later = ".".join(map(str, (*version.version_tuple(written)[:-1], version.version_tuple(written)[-1] + 1)))
    monkeypatch.setattr(version, "__version__", later)
    monkeypatch.setattr(run_record, "__version__", later)
    monkeypatch.setattr(version, "NUMBERS_SINCE", {**version.NUMBERS_SINCE, "mario": later})
    reproduce_table1(out, seeds=1, steps=320, workers=1, env=corridor, methods=("random",), progress=False)
    assert result.stat().st_mtime_ns == stamp
    # one that altered the mazes' numbers: the run is of other numbers, refused without --force
    monkeypatch.setattr(version, "NUMBERS_SINCE", {**version.NUMBERS_SINCE, "mazes": later})
    with pytest.raises(NoveltyPursuitError, match=f"version {written}"):
        reproduce_table1(out, seeds=1, steps=320, workers=1, env=corridor, methods=("random",), progress=False)
    assert version.numbers_current("goal-envs", later) and not version.numbers_current("mazes", written)


def test_a_train_run_in_an_explore_runs_slot_is_not_replaced_without_force(tmp_path, corridor):
    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.run.driver import train

    out = tmp_path / "t1"
    reproduce_table1(out, seeds=1, steps=320, workers=1, env=corridor, methods=("random",), progress=False)
    slot = out / "runs" / "random" / "seed-0"
    train(TrainConfig(env=corridor, steps=160, eval_episodes=1, final_eval_episodes=1), slot, force=True,
          progress=False)
    with pytest.raises(NoveltyPursuitError, match="a finished run of other settings"):
        reproduce_table1(out, seeds=1, steps=320, workers=1, env=corridor, methods=("random",), progress=False)
    assert (slot / "summary.json").is_file() or (slot / "checkpoints" / "final.pt").is_file()


def test_fetch_runs_keep_their_family_apart_from_other_goal_envs():
    from novelty_pursuit import version
    from novelty_pursuit.grids.grid import numbers_of

    families = {env: numbers_of({"env": env}) for env in
                ("gym:FetchReach-v4", "fetch-reach-spheres", "gym:PointMaze_UMaze-v3", "gym:AntMaze_UMaze-v5",
                 "four-rooms", "mario-1-1")}
    assert families == {"gym:FetchReach-v4": "fetch", "fetch-reach-spheres": "fetch",
                        "gym:PointMaze_UMaze-v3": "goal-envs", "gym:AntMaze_UMaze-v5": "goal-envs",
                        "four-rooms": "mazes", "mario-1-1": "mario"}
    # a sphere-task run written at 0.6.1 keeps its numbers; a PointMaze run of 0.6.1 took fewer updates
    assert version.numbers_current("fetch", "0.6.1") and not version.numbers_current("goal-envs", "0.6.1")
