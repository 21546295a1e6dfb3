"""Bad input and bad luck, each with the outcome the command line promises: one line and a
non-zero exit (2 for bad input), nothing written; a run that cannot go on stops where it can be
resumed; a finished run exits 0 whatever signal comes after."""

import json
import os
import signal

import pytest

from novelty_pursuit.cli import main
from tests.test_cli import assert_one_line_error, run_cli

TINY = ("--steps", "160", "--max-episode-steps", "20", "--hyperparams", "replay_start=80", "--eval-interval", "80",
        "--no-progress")


@pytest.mark.parametrize("kwargs", ['{"max_episode_steps": 0}', '{"max_episode_steps": -5}',
                                    '{"max_episode_steps": 1e18}', '{"render_mode": "human"}'])
def test_env_kwargs_a_run_cannot_take_are_one_line_and_write_nothing(tmp_path, kwargs):
    out = tmp_path / "out"
    assert_one_line_error(run_cli("explore", "--env", "gym:FetchReach-v4", "--steps", "100", "--env-kwargs", kwargs,
                                  "--out", str(out), "--no-progress"), "--env-kwargs")
    assert not out.exists()


@pytest.mark.parametrize("env, words", [("gym:::", "gymnasium"), ("minigrid:MiniGrid-Empty-5x5-v0@99999999999999999999",
                                                                   "layout seed")])
def test_env_names_gymnasium_cannot_take_are_one_line(env, words):
    assert_one_line_error(run_cli("explore", "--env", env, "--steps", "100", "--no-progress"), words)


def test_a_run_whose_loss_goes_non_finite_stops_in_one_line_naming_the_step(tmp_path, corridor):
    out = tmp_path / "run"
    proc = run_cli("train", "--env", corridor, *TINY, "--hyperparams", "learning_rate=1e18", "--out", str(out))
    assert proc.returncode != 0 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "diverged at step" in proc.stderr
    assert not (out / "complete.json").exists()  # no finished run of NaN weights


def test_report_on_a_ragged_csv_names_the_file(tmp_path, corridor):
    out = tmp_path / "grid"
    assert run_cli("reproduce", "table1", "--env", corridor, "--methods", "random", "--seeds", "1", "--steps", "200",
                   "--out", str(out), "--no-progress", "--workers", "1").returncode == 0
    (out / "figure7.csv").write_text("x,y,visits\n1,2\n3,4,5,6\n")
    proc = run_cli("report", str(out), "--out", str(tmp_path / "report"))
    assert proc.returncode != 0 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "figure7.csv" in proc.stderr


@pytest.mark.parametrize("what", ["device", "fifo", "huge"])
def test_a_maze_that_is_no_regular_small_file_is_one_line(tmp_path, what):
    path = tmp_path / "maze.txt"
    if what == "device":
        path = "/dev/zero"
    elif what == "fifo":
        os.mkfifo(path)  # opened, it would wait for a writer for ever
    else:
        path.write_text("#" * (2**20 + 1))
    assert_one_line_error(run_cli("explore", "--env", f"maze:{path}", "--steps", "100", "--no-progress"),
                          "cannot read maze layout")


def test_a_full_disk_stops_a_run_in_one_line_and_it_resumes_once_there_is_space(tmp_path, corridor, monkeypatch,
                                                                              capsys):
    import errno

    import novelty_pursuit.run.driver as driver

    settings = ["train", "--env", corridor, *TINY, "--checkpoint-interval", "80"]
    assert main([*settings, "--out", str(tmp_path / "whole")]) == 0

    def full(path, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(driver, "write_json", full)  # the disk fills as the run writes its summary
    out = tmp_path / "run"
    assert main([*settings, "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0] and "train --resume --out" in err[0], err
    monkeypatch.undo()  # space freed
    assert main(["train", "--resume", "--out", str(out), "--no-progress"]) == 0
    summary = [{k: v for k, v in json.loads((o / "summary.json").read_text()).items() if k != "wall_time_s"}
               for o in (out, tmp_path / "whole")]
    assert summary[0] == summary[1]


def test_a_signal_after_the_run_has_finished_exits_0(tmp_path, corridor, monkeypatch):
    import novelty_pursuit.cli.commands as commands

    line = commands._train_line

    def interrupted_while_printing(result, wall):
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C once the run's files are complete
        os.kill(os.getpid(), signal.SIGTERM)
        return line(result, wall)

    monkeypatch.setattr(commands, "_train_line", interrupted_while_printing)
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    assert main(["train", "--env", corridor, *TINY, "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "complete.json").exists()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before  # the caller's, back


def test_resume_refuses_a_config_json_edited_since_its_signed_resume_point(tmp_path, corridor, monkeypatch):
    import novelty_pursuit.run.driver as driver

    def stopped(path, data):
        raise KeyboardInterrupt

    monkeypatch.setattr(driver, "write_json", stopped)  # stopped as it writes its summary
    out = tmp_path / "run"
    assert main(["train", "--env", corridor, *TINY, "--checkpoint-interval", "80", "--out", str(out)]) == 130
    monkeypatch.undo()
    assert (out / "checkpoints" / "resume.pt").exists()
    config = json.loads((out / "config.json").read_text())
    config["seed"] = 7
    (out / "config.json").write_text(json.dumps(config))
    assert_one_line_error(run_cli("train", "--resume", "--out", str(out)), "disagrees with the run's signed resume point",
                          "seed")


def test_a_signing_key_that_others_can_read_is_refused(tmp_path, corridor, monkeypatch):
    key = tmp_path / "key"
    key.write_bytes(os.urandom(32))
    key.chmod(0o644)
    monkeypatch.setenv("NOVELTY_PURSUIT_KEY", str(key))
    assert_one_line_error(run_cli("train", "--env", corridor, *TINY, "--checkpoint-interval", "80", "--out",
                                  str(tmp_path / "run")), "can be read or written by others", "chmod 600")


def test_a_folder_name_in_markdown_link_syntax_is_no_link_in_the_report(tmp_path, corridor):
    out = tmp_path / "[x](javascript:alert(1))"
    assert run_cli("reproduce", "table1", "--env", corridor, "--methods", "random", "--seeds", "1", "--steps", "200",
                   "--out", str(out), "--no-progress", "--workers", "1").returncode == 0
    assert run_cli("report", str(out), "--out", str(tmp_path / "report")).returncode == 0
    page = (tmp_path / "report" / "report.md").read_text()
    assert "[x](javascript" not in page and "\\[x\\](javascript" in page
