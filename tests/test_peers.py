"""benchmarks/peers.py: Stable-Baselines3's PPO trained as a user's ``learn()`` trains it, its
evaluations (greedy and sampled) on a generator of their own."""


import pytest
import torch

pytest.importorskip("stable_baselines3")


def test_the_evaluation_schedule_does_not_change_what_ppo_learns(tmp_path, benchmark_module):
    """A run that evaluates every 1,000 steps ends with the policy a plain ``learn()`` of its
    seed gives (evaluations draw from no generator training reads); each evaluation is
    recorded sampled and greedy."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from novelty_pursuit.envs import make_env
    from novelty_pursuit.run.run_dir import read_metrics

    peers = benchmark_module("peers")
    for interval in (1000,):
        out = tmp_path / f"every-{interval}"
        summary = peers.run_one("ppo", "empty-room", 0, 8192, interval, str(out))
        assert {"final_return_sampled", "final_return_greedy"} <= set(summary)
        rows = read_metrics(out / "metrics.csv")
        for phase in ("eval", "eval-greedy"):
            steps = {r["step"] for r in rows if r["phase"] == phase}
            assert len(steps) == -(-8192 // interval) + 1  # the periodic ones and the final one
    plain = PPO("MlpPolicy", make_vec_env(lambda: peers._policy_view(make_env("empty-room"), False), n_envs=4,
                                          seed=0), gamma=0.95, seed=0, verbose=0, device="cpu")
    plain.learn(total_timesteps=8192)
    for interval in (1000,):
        trained = PPO.load(tmp_path / f"every-{interval}" / "model.zip", device="cpu").policy.state_dict()
        assert all(torch.equal(trained[k], v) for k, v in plain.policy.state_dict().items())


def test_tianshou_s_ppo_with_icm_trains_with_curiosity_on_and_records_its_visits(tmp_path, benchmark_module):
    """The curiosity peer: Tianshou's PPO under its ICM wrapper at the ICM reference
    implementation's reward scale (not the example scripts' 0, which is off); its visits are
    the cells of its training steps, one per step, so Table 1 can take their entropy; the same
    seed gives the same run."""
    pytest.importorskip("tianshou")
    import json

    import numpy as np

    from novelty_pursuit.run.measure import read_visits_csv, visit_entropy
    from novelty_pursuit.run.run_dir import read_metrics

    peers = benchmark_module("peers")
    assert peers.ICM["reward_scale"] > 0 and peers.ICM["forward_loss_weight"] == 0.2
    first = peers.run_one("ppo-icm", "empty-room", 0, 4000, 2000, str(tmp_path / "a"))
    again = peers.run_one("ppo-icm", "empty-room", 0, 4000, 2000, str(tmp_path / "b"))
    assert first["method"] == "tianshou-ppo-icm" and first["steps"] == 4000
    for key in ("final_return_sampled", "final_return_greedy", "entropy", "visited_cells"):
        assert first[key] == again[key]
    counts = read_visits_csv(tmp_path / "a" / "visits.csv")[:, 2]  # x, y, visits of every reachable cell
    assert counts.sum() == 4000 and first["entropy"] == pytest.approx(visit_entropy(counts))
    rows = read_metrics(tmp_path / "a" / "metrics.csv")
    assert {r["step"] for r in rows if r["phase"] == "eval-greedy"} == {0, 2000, 4000}
    assert sum(r["episode_length"] for r in rows if r["phase"] == "train") <= 4000
    config = json.loads((tmp_path / "a" / "config.json").read_text())
    assert config["library"] == "tianshou" and config["icm"]["reward_scale"] == 0.01
    state = __import__("torch").load(tmp_path / "a" / "model.pt")
    assert any(k.startswith("model.") for k in state) and np.isfinite(first["final_return"])


def test_table1_and_figure4_take_the_peers_found_in_their_folder_whatever_their_library(tmp_path,
                                                                                      benchmark_module):
    """``reproduce table1`` puts a peer's visit entropy beside the explorers' (its row marked
    as a peer), and ``reproduce fig4`` finds Tianshou's peer as it finds SB3's."""
    pytest.importorskip("tianshou")
    from novelty_pursuit.grids.reproduce import peer_runs, format_table1, reproduce_table1

    peers = benchmark_module("peers")
    out = tmp_path / "t1"
    rows = reproduce_table1(out, seeds=1, steps=2000, workers=1, methods=("random",), progress=False)
    assert [r["method"] for r in rows] == ["random"]
    summary = peers.run_one("ppo-icm", "empty-room", 0, 2000, 1000, str(out / "runs" / "tianshou-ppo-icm" / "seed-0"))
    rows = reproduce_table1(out, seeds=1, steps=2000, workers=1, methods=("random",), progress=False)
    assert [r["method"] for r in rows] == ["random", "tianshou-ppo-icm (peer)"]
    assert rows[1]["entropy_mean"] == summary["entropy"] and rows[1]["visited_cells"] == summary["visited_cells"]
    assert "tianshou-ppo-icm (peer)" in format_table1(rows)
    assert list(peer_runs(out, "empty-room", 2000, 1)) == [out / "runs" / "tianshou-ppo-icm" / "seed-0"]
    assert not peer_runs(out, "empty-room", 4000, 1)  # another budget's peer is not this figure's


def test_a_peer_reads_the_maze_observation_flat_in_the_order_it_always_has(benchmark_module):
    """The one-hot direction, then the 7x7x3 view, then the achieved goal's coordinates: the
    order SB3's and Tianshou's peers have read since they were first run, whatever the keys
    are called, so that their networks and documented numbers stay as they were."""
    import numpy as np

    from novelty_pursuit.envs import make_env

    peers = benchmark_module("peers")
    flat, _ = peers._policy_view(make_env("four-rooms"), False).reset(seed=1)
    raw, _ = make_env("four-rooms").reset(seed=1)
    assert flat.shape == (4 + 7 * 7 * 3 + 2,)
    np.testing.assert_array_equal(flat[:4], np.eye(4, dtype=np.int64)[raw["direction"]])
    np.testing.assert_array_equal(flat[4:-2], raw["image"].ravel())
    np.testing.assert_array_equal(flat[-2:], raw["achieved_goal"])


def test_the_command_makes_its_folder_holds_its_lock_and_reuses_a_run_only_once_its_record_holds(
        tmp_path, benchmark_module, monkeypatch, corridor):
    """As the README's main job runs it: into a folder that does not exist yet (made, one
    reproduction folder); the finished run's record is written last, so a second call reuses
    it, and a run whose record is gone (stopped while writing) runs again."""
    import sys

    peers = benchmark_module("peers")
    out = tmp_path / "not" / "yet"
    argv = ["peers.py", "--env", corridor, "--algos", "ppo", "--seeds", "1", "--steps", "256", "--eval-interval",
            "1000", "--workers", "1", "--out", str(out)]
    monkeypatch.setattr(sys, "argv", argv)
    assert peers.main() == 0
    run = out / "runs" / "sb3-ppo" / "seed-0"
    assert (out / "reproduction.json").is_file() and (run / "complete.json").is_file()
    assert not any(p.name.startswith(".lock") for p in out.iterdir())  # released
    stamp = (run / "summary.json").stat().st_mtime_ns
    assert peers.main() == 0 and (run / "summary.json").stat().st_mtime_ns == stamp  # reused
    (run / "complete.json").unlink()
    assert peers.main() == 0 and (run / "summary.json").stat().st_mtime_ns != stamp  # unfinished: run again
