"""No file names a module to import: an env string read from a checkpoint, a run's config.json,
a sweep file or a reproduce folder runs no code (gymnasium imports MODULE of ``gym:MODULE:ID``
and ``minigrid:MODULE:ID``) unless the user types the same name as ``--env``.

The module lies on ``sys.path``, as a ``.py`` shipped beside a downloaded run folder does under
``python -m novelty_pursuit.cli`` (the working directory is on the path)."""

import itertools
import json
import sys

import pytest
import torch

from tests.test_cli import assert_one_line_error, run_cli

MINIGRID = "MiniGrid-Empty-5x5-v0"
_names = itertools.count()


@pytest.fixture
def payload(tmp_path, monkeypatch):
    """A module that writes a marker file when imported: (its env name, the marker)."""
    name = f"downloaded_payload_{next(_names)}"
    marker = tmp_path / f"{name}-ran"
    folder = tmp_path / "download"
    folder.mkdir()
    (folder / f"{name}.py").write_text(f"open({str(marker)!r}, 'w').write('ran')\n")
    monkeypatch.syspath_prepend(str(folder))
    yield f"minigrid:{name}:{MINIGRID}", marker
    sys.modules.pop(name, None)


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("stored") / "run"
    assert run_cli("train", "--env", f"minigrid:{MINIGRID}", "--steps", "400", "--checkpoint-interval", "200",
                   "--eval-interval", "200", "--eval-episodes", "1", "--final-eval-episodes", "1", "--out", str(out),
                   "--no-progress").returncode == 0
    return out


def _with_env(path, env):
    data = json.loads(path.read_text())
    data["env"] = env
    path.write_text(json.dumps(data))


def test_evaluate_makes_a_checkpoint_s_env_that_imports_a_module_only_when_the_user_names_it(
        finished_run, payload, tmp_path):
    env, marker = payload
    state = torch.load(finished_run / "checkpoints" / "final.pt", weights_only=True)
    state["config"]["env"] = env
    crafted = tmp_path / "final.pt"
    torch.save(state, crafted)
    assert_one_line_error(run_cli("evaluate", "--checkpoint", str(crafted), "--episodes", "1"),
                          "import the module", f"--env {env}")
    assert not marker.exists()
    assert_one_line_error(run_cli("evaluate", "--checkpoint", str(crafted), "--env", f"minigrid:{MINIGRID}"),
                          "is of the env")
    assert not marker.exists()
    # the user's own word: the checkpoint is played, its module imported
    assert run_cli("evaluate", "--checkpoint", str(crafted), "--episodes", "1", "--env", env).returncode == 0
    assert marker.exists()


def test_train_resume_refuses_a_config_json_whose_env_imports_a_module(finished_run, payload, tmp_path):
    import shutil

    env, marker = payload
    out = tmp_path / "run"
    shutil.copytree(finished_run, out)
    (out / "checkpoints" / "final.pt").unlink()  # as if stopped after its last resume point
    (out / "complete.json").unlink()
    _with_env(out / "config.json", env)
    assert_one_line_error(run_cli("train", "--resume", "--out", str(out)), "import the module", f"--env {env}")
    assert_one_line_error(run_cli("train", "--resume", "--out", str(out), "--env", "empty-room"), "is of the env")
    assert not marker.exists()


def test_a_sweep_file_whose_env_imports_a_module_is_refused_unless_the_user_names_it(payload, tmp_path):
    env, marker = payload
    sweep = tmp_path / "sweep.json"
    sweep.write_text(json.dumps({"command": "explore", "base": {"env": env, "steps": 100, "method": "random"},
                                 "variants": {"a": {}}}))
    assert_one_line_error(run_cli("sweep", str(sweep), "--out", str(tmp_path / "out"), "--no-progress"),
                          "import the module", f"--env {env}")
    assert not marker.exists() and not (tmp_path / "out").exists()
    # another trusted name trusts nothing else
    assert_one_line_error(run_cli("sweep", str(sweep), "--out", str(tmp_path / "out"), "--env", "gym:x:y"),
                          "import the module")
    assert not marker.exists()


def test_reproduce_and_report_over_a_run_whose_config_json_imports_a_module_run_no_code(payload, tmp_path):
    env, marker = payload
    out = tmp_path / "grid"
    grid = ("reproduce", "table1", "--env", f"minigrid:{MINIGRID}", "--methods", "random", "--seeds", "1",
            "--steps", "200", "--out", str(out), "--no-progress", "--workers", "1")
    assert run_cli(*grid).returncode == 0
    [config] = out.glob("runs/*/seed-0/config.json")
    _with_env(config, env)
    # the run's settings are no longer those asked for: refused, its env never made
    assert_one_line_error(run_cli(*grid), "other settings")
    assert run_cli("report", str(out), "--out", str(tmp_path / "report")).returncode == 0
    assert not marker.exists()
