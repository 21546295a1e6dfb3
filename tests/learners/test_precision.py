"""``--precision bf16``: the forward passes under bfloat16 autocast, the weights, optimiser state
and losses in float32; float32 (the default) is the runs before it, bit for bit
(``benchmarks/run_hashes.py``)."""

import json

import numpy as np
import pytest
import torch

from novelty_pursuit.learners.acer import ACER, ACERConfig
from novelty_pursuit.learners.ddpg import DDPG, DDPGConfig
from novelty_pursuit.learners.networks import MazeNet
from novelty_pursuit.pursuit.novelty import RND


def _maze_batch(n=4, t=5, seed=0):
    rng = np.random.default_rng(seed)

    def obs(steps):
        return {"image": torch.as_tensor(rng.integers(0, 8, (n, steps, 7, 7, 3)), dtype=torch.uint8),
                "achieved_goal": torch.as_tensor(rng.integers(0, 15, (n, steps, 2))),
                "direction": torch.as_tensor(rng.integers(0, 4, (n, steps)))}
    return {"obs": obs(t + 1), "actions": torch.as_tensor(rng.integers(0, 4, (n, t))),
            "rewards": torch.as_tensor(rng.standard_normal((n, t)), dtype=torch.float32),
            "behaviour_probs": torch.full((n, t, 4), 0.25), "terminated": torch.zeros(n, t, dtype=torch.bool),
            "truncated": torch.zeros(n, t, dtype=torch.bool).index_fill_(1, torch.tensor([t - 1]), True),
            "final_obs": obs(t)}


def _acer(precision):
    torch.manual_seed(0)
    return ACER(MazeNet(4, 16.0), ACERConfig(precision=precision))


def test_a_bf16_acer_update_computes_in_bfloat16_but_keeps_float32_weights_and_optimiser_state():
    batch = _maze_batch()
    fp32, bf16 = _acer("fp32"), _acer("bf16")
    stats = {p: learner.update(batch, 1e-3) for p, learner in (("fp32", fp32), ("bf16", bf16))}
    assert all(np.isfinite(v) for v in stats["bf16"].values())
    for name in ("loss_q", "mean_q_ret"):  # the same update, to bfloat16's 8 bits of mantissa
        assert stats["bf16"][name] == pytest.approx(stats["fp32"][name], rel=0.05, abs=1e-3)
    assert stats["bf16"] != stats["fp32"]  # and not float32's: the forward passes ran in bfloat16
    for p in (*bf16.model.parameters(), *bf16.average_model.parameters()):
        assert p.dtype == torch.float32
    state = [v for s in bf16.optimizer.state.values() for v in s.values() if torch.is_tensor(v) and v.dim()]
    assert state and all(v.dtype == torch.float32 for v in state)
    convs = [m for m in bf16.model.modules() if isinstance(m, torch.nn.Conv2d)]
    assert convs and all(m.weight.is_contiguous(memory_format=torch.channels_last) for m in convs)


def test_bf16_rnd_and_ddpg_give_float32_prediction_errors_and_weights_near_float32s():
    rng = np.random.default_rng(1)
    cells = {"achieved_goal": rng.integers(0, 17, (64, 2))}
    errors = {p: RND(0, inputs="position-onehot", grid=(17, 17), precision=p).novelty(cells) for p in ("fp32", "bf16")}
    assert errors["bf16"].dtype == np.float64 and not np.array_equal(errors["bf16"], errors["fp32"])
    np.testing.assert_allclose(errors["bf16"], errors["fp32"], rtol=0.1)
    batch = {k: torch.as_tensor(rng.standard_normal((32, d)), dtype=torch.float32)
             for k, d in (("obs", 5), ("next_obs", 5), ("goal", 2), ("action", 2))}
    batch["reward"] = -torch.ones(32)
    losses = {}
    for p in ("fp32", "bf16"):
        torch.manual_seed(0)
        learner = DDPG(5, 2, 2, 1.0, DDPGConfig(hidden=16, precision=p), 0.98, (-1.0, 0.0), np.random.default_rng(0))
        losses[p] = learner.update(batch)["critic_loss"]
        assert all(w.dtype == torch.float32 for w in learner.main.parameters())
    assert losses["bf16"] != losses["fp32"] and losses["bf16"] == pytest.approx(losses["fp32"], rel=0.05)


def test_precision_is_a_recorded_setting_of_the_run_and_an_unknown_one_is_one_line(tmp_path, corridor, capsys):
    from novelty_pursuit.cli import main

    run = ["train", "--env", corridor, "--method", "vanilla", "--steps", "160", "--eval-episodes", "1",
           "--final-eval-episodes", "1", "--no-progress"]
    assert main([*run, "--hyperparams", "precision=bf16", "--out", str(tmp_path / "bf16")]) == 0
    assert json.loads((tmp_path / "bf16" / "config.json").read_text())["learner"]["precision"] == "bf16"
    capsys.readouterr()
    assert main([*run, "--hyperparams", "precision=fp16", "--out", str(tmp_path / "fp16")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fp16" in err[0] and not (tmp_path / "fp16").exists()
