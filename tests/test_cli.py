"""The command line: each bad input is one stderr line, exit 2, and leaves the disk as it was."""

import os
import subprocess
import sys

import pytest

from novelty_pursuit.cli import main
from novelty_pursuit.errors import NoveltyPursuitError


def run_cli_process(*args: str) -> subprocess.CompletedProcess:
    """The command as a user types it: a fresh interpreter running ``python -m novelty_pursuit.cli``."""
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    return subprocess.run([sys.executable, "-m", "novelty_pursuit.cli", *args], capture_output=True, text=True,
                          env=env, timeout=300)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """``main(args)`` in this process, read as the process would be: its exit status, stdout and
    stderr, with warnings printed to stderr (not recorded by pytest) and any exception that
    escapes ``main`` written as the interpreter would write it (a traceback, exit 1). A fresh
    interpreter per command costs seconds of imports; ``run_cli_process`` keeps one for the
    tests of the entry point itself."""
    import contextlib
    import io
    import traceback
    import warnings

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = lambda message, category, filename, lineno, file=None, line=None: err.write(
            warnings.formatwarning(message, category, filename, lineno, line))
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse: --help (0) and its usage errors (2)
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except BaseException:  # noqa: BLE001  what the interpreter would print and exit with
            traceback.print_exc(file=err)
            code = 1
    return subprocess.CompletedProcess(["novelty-pursuit", *args], code, out.getvalue(), err.getvalue())


def assert_one_line_error(proc: subprocess.CompletedProcess, *words: str) -> None:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for word in words:
        assert word in lines[0], lines[0]


def tree(path):
    return sorted((p.relative_to(path).as_posix(), p.stat().st_size) for p in path.rglob("*"))


TINY = ("--steps", "160", "--max-episode-steps", "20", "--hyperparams", "replay_start=80", "--no-progress")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("--env", "nowhere"), ("unknown environment", "nowhere")),
        (("--method", "magic"), ("unknown method", "magic")),
        (("--steps", "0"), ("--steps must be in [1,",)),
        (("--steps", "-5"), ("--steps must be in [1,",)),
        (("--steps", "ten"), ("invalid int value",)),
        (("--hyperparams", "gamma=1.5"), ("gamma",)),
        (("--env", "maze:/no/such/file.txt"), ("/no/such/file.txt",)),
        (("--vector-env", "threads"), ("unknown vector env", "threads")),
        (("--env", "gym:FetchReach-v4", "--vector-env", "subprocess"), ("--vector-env", "DDPG + HER")),
        (("--env", "fetch-reach-spheres", "--vector-env", "subprocess"), ("--vector-env", "learns with DDPG")),
    ],
)
def test_train_bad_input(tmp_path, args, words):
    out = tmp_path / "out"
    assert_one_line_error(run_cli("train", "--out", str(out), *args), *words)
    assert not out.exists()


def test_malformed_layout_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("#####\n#S.G#\n#.x.#\n#####\n")
    assert_one_line_error(run_cli("train", "--env", f"maze:{bad}", "--out", str(tmp_path / "o")),
                          "bad.txt", "line 3")


def test_out_under_a_regular_file_is_unwritable(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    assert_one_line_error(run_cli("train", "--out", str(blocker / "run"), *TINY), "cannot write", str(blocker))
    assert blocker.read_text() == "keep me"


def test_out_is_a_file(tmp_path):
    target = tmp_path / "file"
    target.write_text("keep me")
    assert_one_line_error(run_cli("train", "--out", str(target), *TINY), "not a folder")
    assert target.read_text() == "keep me"


def test_non_empty_out_needs_force_and_force_keeps_foreign_files(tmp_path, corridor):
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "metrics.csv").write_text("old results")
    before = tree(out)
    assert_one_line_error(run_cli("train", "--env", corridor, "--out", str(out), *TINY), "not empty", "--force")
    assert tree(out) == before
    assert main(["train", "--env", corridor, "--out", str(out), "--force", *TINY]) == 0
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "metrics.csv").read_text().startswith("step,phase,policy,episode_return,episode_length")


def test_train_then_evaluate(tmp_path, corridor, capsys):
    out = tmp_path / "run"
    assert main(["train", "--env", corridor, "--out", str(out), "--seed", "2", *TINY]) == 0
    summary = capsys.readouterr().out
    assert "160 steps" in summary and str(out) in summary
    for name in ("config.json", "metrics.csv", "learning_curve.png", "tensorboard", "checkpoints/final.pt"):
        assert (out / name).exists(), name
    assert main(["evaluate", "--checkpoint", str(out / "checkpoints" / "final.pt"), "--episodes", "3"]) == 0
    line = capsys.readouterr().out
    assert "±" in line and "over 3 episodes" in line


@pytest.mark.parametrize("content", [b"", b"not a checkpoint at all", b"PK\x03\x04garbage"])
def test_corrupted_checkpoint(tmp_path, content):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(content)
    assert_one_line_error(run_cli("evaluate", "--checkpoint", str(bad)), str(bad))
    assert bad.read_bytes() == content


def test_foreign_torch_file_is_not_a_checkpoint(tmp_path):
    import torch

    path = tmp_path / "weights.pt"
    torch.save({"weight": torch.zeros(2)}, path)
    assert_one_line_error(run_cli("evaluate", "--checkpoint", str(path)), "not a novelty-pursuit checkpoint")


def test_missing_checkpoint(tmp_path):
    assert_one_line_error(run_cli("evaluate", "--checkpoint", str(tmp_path / "none.pt")), "does not exist")


def test_evaluate_bad_episodes(tmp_path):
    assert_one_line_error(run_cli("evaluate", "--checkpoint", str(tmp_path / "x.pt"), "--episodes", "0"),
                          "--episodes must be in [1,")


def test_envs_lists_the_paper_mazes(capsys):
    assert main(["envs"]) == 0
    out = capsys.readouterr().out
    assert "empty-room" in out and "289" in out and "190" in out and "5.666" in out
    assert "four-rooms" in out and "500" in out and "maze:PATH" in out
    assert "fetch-reach-spheres" in out and "NoveltyPursuit/FetchReachSpheres-v0" in out and "gym:ID" in out


@pytest.mark.parametrize("command", ["train", "evaluate", "explore", "reproduce", "plot", "envs"])
def test_help(command):
    proc = run_cli(command, "--help")
    assert proc.returncode == 0 and "usage" in proc.stdout


def test_the_installed_command_gives_one_line_errors_and_help():
    # the entry point itself, in a fresh interpreter: what every in-process test above stands for
    assert_one_line_error(run_cli_process("explore", "--env", "nowhere"), "unknown environment", "nowhere")
    proc = run_cli_process("--help")
    assert proc.returncode == 0 and "usage" in proc.stdout


def test_the_hyperparams_command_lists_table_3_s_defaults_and_a_set_one_reaches_the_run():
    text = run_cli("hyperparams").stdout
    for default in ("learning_rate = 0.0007", "gamma = 0.95", "entropy_coef = 0.1", "rollout_length = 20",
                    "actor_lr = 0.0005"):
        assert default in text, default
    from novelty_pursuit.cli.commands import acer_config
    from novelty_pursuit.cli.parser import parse_args
    from novelty_pursuit.config import TrainConfig

    args = parse_args(["train", "--out", "unused", "--hyperparams", "gamma=0.9", "trust_region=false",
                       "--hyperparams", "lr_schedule=constant"])
    acer = acer_config(TrainConfig, args).learner
    assert (acer.gamma, acer.trust_region, acer.lr_schedule) == (0.9, False, "constant")
    assert_one_line_error(run_cli("train", "--out", "unused", "--hyperparams", "gamma"), "NAME=VALUE")
    assert_one_line_error(run_cli("train", "--out", "unused", "--hyperparams", "num_envs=two"), "num_envs=two")
    assert_one_line_error(run_cli("train", "--out", "unused", "--hyperparams", "num_envs=1e9"), "num_envs takes an integer")


def test_train_goal_reward_option_and_novelty_pursuit(tmp_path, corridor, capsys):
    out = tmp_path / "np"
    assert main(["train", "--env", corridor, "--method", "novelty-pursuit", "--goal-reward", "her", "--out", str(out),
                 "--eval-interval", "80", *TINY]) == 0
    import json

    config = json.loads((out / "config.json").read_text())
    assert config["method"] == "novelty-pursuit" and config["pursuit"]["goal_reward"] == "her"
    assert "final evaluation" in capsys.readouterr().out


@pytest.mark.parametrize(("args", "words"), [
    (("--goal-reward", "magic"), "unknown goal reward"),
    (("--eval-interval", "0"), "--eval-interval must be in [1,"),
    (("--eval-episodes", "-2"), "--eval-episodes must be in [1,"),
])
def test_train_bad_pursuit_options(tmp_path, args, words):
    out = tmp_path / "o"
    assert_one_line_error(run_cli("train", "--out", str(out), *args), words)
    assert not out.exists()


@pytest.mark.parametrize("target", ["table1", "fig3", "fig4", "fig7"])
def test_reproduce_bad_seeds(tmp_path, target):
    assert_one_line_error(run_cli("reproduce", target, "--seeds", "0", "--out", str(tmp_path / "r")), "seeds")


@pytest.mark.parametrize("target", ["table1", "fig3", "fig4"])
def test_reproduce_bad_acer_option(tmp_path, target):
    out = tmp_path / "r"
    assert_one_line_error(run_cli("reproduce", target, "--hyperparams", "entropy_coef=-1", "--out", str(out)),
                          "--hyperparams entropy_coef must be non-negative")
    assert not out.exists()


@pytest.mark.parametrize(("target", "args", "words"), [
    ("table1", ("--methods", "random,magic"), "unknown method"),
    ("fig4", ("--methods", "vanilla,magic"), "--methods takes some of"),
])
def test_reproduce_bad_methods(tmp_path, target, args, words):
    out = tmp_path / "r"
    assert_one_line_error(run_cli("reproduce", target, *args, "--out", str(out)), words)
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("explore", "--env", "gym:nosuchmod:Foo-v0", "--steps", "100"), ("nosuchmod", "cannot import its module")),
        (("reproduce", "table1", "--env", "gym:FetchReach-v4", "--seeds", "1", "--methods", "novelty-pursuit-oracles"),
         ("novelty-pursuit-oracles", "random, novelty-pursuit")),
        (("reproduce", "table1", "--env", "gym:FetchReach-v4", "--seeds", "1", "--hyperparams", "num_envs=8"),
         ("ACER", "DDPG + HER")),
        (("explore", "--env", "empty-room", "--hyperparams", "polyak=0.9"), ("--hyperparams polyak=0.9", "ACER's")),
        (("explore", "--env", "gym:FetchReach-v4", "--rnd-inputs", "frame"), ("--rnd-inputs frame", "goal env")),
        (("explore", "--env", "gym:FetchReach-v4", "--max-episode-steps", "9"), ("--max-episode-steps", "env's own")),
        (("explore", "--env", "empty-room", "--bin-size", "0.05"), ("--bin-size", "empty-room")),
        (("explore", "--env", "gym:FetchReach-v4", "--bin-size", "1e9"), ("--bin-size", "must be in")),
        (("explore", "--env", "gym:FetchReach-v4", "--bin-size", "1e-6"), ("--bin-size", "must be in")),
        (("explore", "--env", "gym:FetchReach-v4", "--bin-size", "0.001"), ("1,000,000 voxels",)),
        (("explore", "--env", "gym:PointMaze_UMaze-v3", "--env-kwargs", "{bad"), ("--env-kwargs", "not JSON")),
        (("explore", "--env", "gym:PointMaze_UMaze-v3", "--env-kwargs", "[1]"), ("--env-kwargs", "JSON object")),
        (("explore", "--env", "gym:PointMaze_UMaze-v3", "--env-kwargs", '{"nope": 1}'), ("refuses", "'nope'")),
        (("train", "--env", "gym:FetchReach-v4", "--env-kwargs", '{"nope": 1}'), ("refuses", "'nope'")),
        (("explore", "--env", "empty-room", "--env-kwargs", '{"size": 1}'), ("--env-kwargs", "empty-room")),
        (("train", "--env", "four-rooms", "--env-kwargs", '{"size": 1}'), ("--env-kwargs", "four-rooms")),
        (("explore", "--env", "empty-room", "--shaping-bin-size", "0.1"), ("--shaping-bin-size", "empty-room")),
        (("explore", "--env", "gym:FetchReach-v4", "--goal-reward", "her", "--shaping-bin-size", "0.1"),
         ("--shaping-bin-size", "--goal-reward her")),
        (("explore", "--env", "gym:FetchReach-v4", "--goal-reward", "distance"),
         ("--goal-reward distance", "her or shaping")),
        (("train", "--env", "gym:FetchReach-v4", "--goal-reward", "her"), ("--goal-reward", "ddpg+her")),
        (("explore", "--env", "gym:FetchReach-v4", "--shaping-bin-size", "-1"),
         ("--shaping-bin-size", "positive")),
    ],
)
def test_goal_env_names_and_options_where_they_do_not_belong_are_one_line(tmp_path, args, words):
    out = tmp_path / "out"
    assert_one_line_error(run_cli(*args, "--out", str(out)), *words)
    assert not out.exists()


def test_env_kwargs_reach_the_goal_env_and_its_runs_config(tmp_path):
    import json

    import numpy as np

    from novelty_pursuit.envs.goal_env import GoalEnvAdapter

    # PointMaze's U-maze with the ball's start fixed in one cell ("r") and the goal in another
    fixed = {"maze_map": [[1, 1, 1, 1, 1], [1, "r", 0, 0, 1], [1, 1, 1, 0, 1], [1, "g", 0, 0, 1], [1, 1, 1, 1, 1]]}
    out = tmp_path / "fixed"
    proc = run_cli("explore", "--env", "gym:PointMaze_UMaze-v3", "--method", "random", "--steps", "1200",
                   "--env-kwargs", json.dumps(fixed), "--no-progress", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    saved = json.loads((out / "config.json").read_text())
    assert saved["env_kwargs"] == fixed
    # explore's pi_g moves its targets once per cycle, as baselines' HER (A.5); ours' every step is one option away
    assert (saved["learner"]["target_update"], saved["learner"]["schedule_horizon"]) == ("cycle", 50)
    proc = run_cli("explore", "--env", "gym:PointMaze_UMaze-v3", "--method", "random", "--steps", "1200",
                   "--hyperparams", "target_update=step", "--no-progress", "--out", str(tmp_path / "step"))
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "step" / "config.json").read_text())["learner"]["target_update"] == "step"
    # the adapter makes its envs with them: every reset starts the ball in the r cell, never elsewhere
    adapter = GoalEnvAdapter("gym:PointMaze_UMaze-v3", env_kwargs=fixed)
    env = adapter.make()
    starts = np.array([env.reset(seed=k)[0]["achieved_goal"] for k in range(8)])
    env.close()
    adapter.close()
    assert np.abs(starts - starts[0]).max() < 0.5  # within one cell (PointMaze jitters by 0.25 at most)


def test_a_run_with_no_finished_episode_says_so_and_one_cell_has_entropy_plus_zero(tmp_path):
    from novelty_pursuit.run.measure import visit_entropy

    proc = run_cli("train", "--env", "empty-room", "--steps", "80", "--eval-episodes", "1", "--final-eval-episodes",
                   "1", "--no-progress", "--out", str(tmp_path / "run"))
    assert proc.returncode == 0 and "no training episode finished" in proc.stdout and "nan" not in proc.stdout
    assert f"{visit_entropy(__import__('numpy').array([[0, 7], [0, 0]])):.3f}" == "0.000"


def test_the_maze_constructor_checks_its_step_limit_and_a_layout_may_start_with_a_byte_order_mark(tmp_path):
    import gymnasium as gym

    import novelty_pursuit  # noqa: F401  registers the ids
    from novelty_pursuit.envs.layout import load_layout

    layout = tmp_path / "bom.txt"
    layout.write_text("\ufeff#####\n#S.G#\n#####\n", encoding="utf-8")
    assert load_layout(layout).width == 5
    for bad in (0, -5, 2.5):
        with pytest.raises(NoveltyPursuitError, match="max-steps"):
            gym.make("NoveltyPursuit/Maze-v0", layout=str(layout), max_steps=bad)
    assert gym.make("NoveltyPursuit/Maze-v0", layout=str(layout), max_steps=7).unwrapped.max_steps == 7


def test_a_goal_env_budget_rounded_up_to_whole_cycles_is_said(tmp_path):
    proc = run_cli("explore", "--env", "gym:PointMaze_UMaze-v3", "--steps", "1000", "--no-progress")
    assert proc.returncode == 0
    assert "--steps 1000 ran as 1200" in proc.stderr and "1200 steps" in proc.stdout


def test_mario_s_preset_overlaps_collection_and_an_option_given_at_its_default_overrides_a_preset():
    """Mario's preset sets the run's own ``overlap`` (docs/performance.md) and 8 envs;
    ``--no-overlap`` and ``--num-envs 4`` are seen as given though they equal the fields'
    defaults, so they override the preset; the mazes keep the sequential loop."""
    from novelty_pursuit.cli.commands import acer_config
    from novelty_pursuit.cli.parser import parse_args
    from novelty_pursuit.config import TrainConfig

    def config(*options):
        return acer_config(TrainConfig, parse_args(["train", *options, "--out", "unused"]))

    assert config("--env", "mario-1-1").overlap and config("--env", "mario-1-1").learner.num_envs == 8
    assert not config("--env", "mario-1-1", "--no-overlap").overlap
    assert config("--env", "mario-1-1", "--hyperparams", "num_envs=4").learner.num_envs == 4
    assert not config("--env", "empty-room").overlap and config("--env", "empty-room", "--overlap").overlap
    assert config("--env", "mario-1-1", "--hyperparams", "trust_region=false").learner.trust_region is False
    assert config("--env", "empty-room").learner.trust_region is True  # a switch not given: the field's default


def test_reproduce_table2_s_runs_take_mario_s_overlap_unless_the_command_line_sets_it():
    from novelty_pursuit.cli.parser import parse_args
    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.grids.reproduce import train_configs

    assert parse_args(["reproduce", "table2", "--out", "x"]).overlap is None  # the preset's, on
    assert parse_args(["reproduce", "table2", "--no-overlap", "--out", "x"]).overlap is False
    for settings, overlap in (({}, True), ({"overlap": False}, False)):
        configs = train_configs("mario-1-1", [("vanilla", TrainConfig(method="vanilla", **settings))], 2, 1000, None,
                                tuple(f"run.{k}" for k in settings))
        assert [c.overlap for c in configs.values()] == [overlap, overlap]
        assert all(c.learner.num_envs == 8 for c in configs.values())  # the rest of the preset either way


def test_the_cli_page_is_generated_from_the_parser():
    from pathlib import Path

    from novelty_pursuit.cli.reference import cli_markdown, python

    page = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    if f"{python()}'s argparse" not in page:
        pytest.skip(f"docs/cli.md was printed by another Python's argparse than {python()}'s")
    assert page == cli_markdown(), "docs/cli.md is stale: python -m novelty_pursuit.cli.reference > docs/cli.md"
    assert "## train" in page and "--goal-reward" in page and "### reproduce table1" in page


def test_each_kind_of_run_reads_the_options_its_config_declares():
    """One table of run kinds (run/kinds.py): the env's name picks the kind, the kind's config
    fields are the options it reads, and a goal env's pursuit part reads what its field lists."""
    from novelty_pursuit.config import ExploreConfig, TrainConfig
    from novelty_pursuit.learners.acer import ACERConfig
    from novelty_pursuit.learners.ddpg import DDPGConfig
    from novelty_pursuit.run.kinds import read_settings, run_kind

    for command, env, config, learner in (("explore", "empty-room", ExploreConfig, ACERConfig),
                                          ("explore", "gym:FetchReach-v4", ExploreConfig, DDPGConfig),
                                          ("train", "mario-1-1", TrainConfig, ACERConfig),
                                          ("train", "fetch-reach-spheres", TrainConfig, DDPGConfig),
                                          ("train", "gym:FetchReach-v4", TrainConfig, DDPGConfig),
                                          ("train", "no-such-env", TrainConfig, ACERConfig)):
        kind = run_kind(command, env)
        assert kind.config is config and kind.learner is learner
    explore_goal = read_settings(run_kind("explore", "gym:FetchReach-v4"))
    assert {"queue_size", "rnd_inputs", "ddpg_batch_size", "bin_size"} <= explore_goal
    assert not {"bonus_coef", "entropy_coef", "eval_interval"} & explore_goal  # no bonus, no ACER there
    spheres = read_settings(run_kind("train", "fetch-reach-spheres"))
    assert {"bonus_coef", "env_reward_weight", "pi_e_learner", "eval_interval"} <= spheres
    assert not {"overlap", "goal_distance"} & spheres
    maze = read_settings(run_kind("train", "four-rooms"))
    assert {"goal_distance", "entropy_coef", "overlap"} <= maze and "ddpg_batch_size" not in maze
    assert_one_line_error(run_cli("explore", "--env", "gym:FetchReach-v4", "--bonus-coef", "0.5"),
                          "--bonus-coef", "the queue's and RND's options")
