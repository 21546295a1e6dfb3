"""End-to-end training: seeding, learning on a tiny maze, checkpoints and evaluation."""

import numpy as np
import pytest

from novelty_pursuit import ACERConfig, TrainConfig, evaluate, train
from novelty_pursuit.errors import NoveltyPursuitError


def tiny(env: str, steps: int = 800, seed: int = 0, checkpoint_interval: int = 50_000, **acer) -> TrainConfig:
    acer.setdefault("replay_start", 160)
    return TrainConfig(env=env, steps=steps, seed=seed, max_episode_steps=30,
                       checkpoint_interval=checkpoint_interval, acer=ACERConfig(**acer))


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
    result = train(tiny(corridor, steps=8000, learning_rate=2e-3, replay_start=800), progress=False)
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
                   TrainConfig(acer=ACERConfig(gamma=1.5))):
        with pytest.raises(NoveltyPursuitError):
            train(config, out, progress=False)
    assert not out.exists()


def test_paper_step_budgets():
    assert TrainConfig(env="empty-room").resolved().steps == 200_000
    assert TrainConfig(env="four-rooms").resolved().steps == 500_000
