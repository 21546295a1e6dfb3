"""--device: networks on a torch device, nothing that needs one. On a machine
without CUDA a CUDA device is refused in one line before anything is written; where CUDA
exists the last tests train on it (they skip here)."""

import numpy as np
import pytest
import torch

from novelty_pursuit.cli import main

CUDA = pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device on this machine")


REFUSED = [
    (["train", "--env", "empty-room"], "sees no CUDA device"),
    (["explore", "--env", "four-rooms"], "sees no CUDA device"),
    (["train", "--env", "fetch-reach-spheres"], "sees no CUDA device"),
    (["explore", "--env", "gym:FetchReach-v4"], "sees no CUDA device"),
    (["reproduce", "fig4", "--env", "empty-room", "--seeds", "1"], "sees no CUDA device"),
    (["reproduce", "table2", "--levels", "1-1", "--seeds", "1"], "sees no CUDA device"),
]


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
@pytest.mark.parametrize(("args", "message"), REFUSED)
def test_a_cuda_device_on_a_machine_without_one_is_one_line_and_writes_nothing(tmp_path, capsys, args, message):
    import importlib.util

    if any(a.startswith(("gym:", "fetch")) for a in args) and importlib.util.find_spec("gymnasium_robotics") is None:
        pytest.skip("the fetch extra is not installed")  # not imported here: its notice is the CLI's to hide
    out = tmp_path / "out"
    assert main([*args, "--device", "cuda", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_a_device_that_is_no_torch_device_is_one_line(tmp_path, capsys):
    assert main(["train", "--env", "empty-room", "--device", "gpu0", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'gpu0' is not a torch device" in err and not (tmp_path / "o").exists()


@CUDA
def test_novelty_pursuit_trains_on_cuda_with_its_networks_there(corridor):
    from novelty_pursuit import ACERConfig, TrainConfig, train

    config = TrainConfig(env=corridor, method="novelty-pursuit", steps=1600, max_episode_steps=30, eval_interval=800,
                         eval_episodes=2, final_eval_episodes=2, device="cuda",
                         learner=ACERConfig(replay_start=160))
    result = train(config, progress=False)
    for agent in result.agents.values():
        assert all(p.is_cuda for p in agent.acer.model.parameters())
    assert result.steps == 1600 and np.isfinite(result.evaluations[-1].mean)


@CUDA
def test_the_sphere_task_trains_on_cuda():
    pytest.importorskip("gymnasium_robotics")
    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.run.driver import train

    config = TrainConfig(env="fetch-reach-spheres", method="novelty-pursuit", steps=800, eval_interval=400, eval_episodes=4,
                             final_eval_episodes=4, device="cuda")
    result = train(config, progress=False)
    assert result.evaluations[-1].step == 800 and np.isfinite(result.evaluations[-1].mean)
