"""``sweep``: a grid of one's own settings, run and summarised like reproduce's."""

import json

import pytest

from novelty_pursuit.cli import main
from novelty_pursuit.config import ExploreConfig, NoveltyPursuitConfig
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.run.driver import explore
from novelty_pursuit.grids.sweep import load_sweep, run_sweep


def test_each_variant_is_its_settings_merged_into_the_base_and_runs_as_explore_would(tmp_path, corridor):
    spec = tmp_path / "sweep.json"
    spec.write_text(json.dumps({"command": "explore", "seeds": 2,
                                "base": {"env": corridor, "steps": 320, "method": "novelty-pursuit"},
                                "variants": {"shaping": {}, "her": {"pursuit": {"goal_reward": "her"}}}}))
    rows = run_sweep(spec, tmp_path / "out", workers=2, progress=False)
    her = [explore(ExploreConfig(env=corridor, steps=320, seed=s, pursuit=NoveltyPursuitConfig(goal_reward="her")),
                   progress=False).entropy for s in (0, 1)]
    assert rows[1]["variant"] == "her" and rows[1]["entropy_mean"] == pytest.approx(sum(her) / 2, abs=1e-12)
    saved = json.loads((tmp_path / "out" / "runs" / "her" / "seed-1" / "config.json").read_text())
    assert saved["pursuit"]["goal_reward"] == "her" and saved["pursuit"]["queue_size"] == 100  # merged, not replaced
    assert (tmp_path / "out" / "sweep.csv").read_text().splitlines()[0].startswith("variant,seeds,entropy_mean")
    stamp = (tmp_path / "out" / "runs" / "her" / "seed-1" / "summary.json").stat().st_mtime_ns
    assert run_sweep(spec, tmp_path / "out", workers=1, progress=False) == rows  # finished runs reused
    assert (tmp_path / "out" / "runs" / "her" / "seed-1" / "summary.json").stat().st_mtime_ns == stamp
    from novelty_pursuit.report.report import build_report

    section = build_report([tmp_path / "out"]).sections[0]  # report shows a sweep's table too
    assert section.tables[0][2][:3] == ["her", "2", f"{rows[1]['entropy_mean']:.3f} ± {rows[1]['entropy_std']:.3f}"]


@pytest.mark.parametrize(("text", "words"), [
    ("{not json", "not valid JSON"),
    ('{"command": "dance"}', "command must be one of"),
    ('{"variants": {"x": {"pursuit": {"goal_reward": "magic"}}}}', "variant 'x': unknown goal reward"),
    ('{"variants": {"../up": {}}}', "variant names become folders"),
    ('{"seeds": 0}', "seeds"),
    ('{"colour": 1}', "unknown key(s) colour"),
    ('{"variants": {"a\\u0000b": {}}}', "control character"),
    ('{"variants": {"a\\nb": {}}}', "control character"),
    ('{"variants": {"a|b": {}}}', "'|'"),
    ('{"variants": {"' + "x" * 300 + '": {}}}', "longer than 100"),
    ('{"variants": {"x": {"env": ["empty-room"]}}}', "variant 'x': unknown environment ['empty-room']"),
    ('{"variants": {"x": {"pursuit": {"queue_size": [5]}}}}', "variant 'x': "),
    ('{"variants": {"x": {}, "x": {"seed": 1}}}', "appears twice"),
    ('{"seeds": 1000, "variants": {"a": {}, "b": {}}}', "pass --yes"),
])
def test_a_bad_sweep_file_is_one_line_and_writes_nothing(tmp_path, capsys, text, words):
    spec = tmp_path / "sweep.json"
    spec.write_text(text)
    with pytest.raises(NoveltyPursuitError, match=None):
        load_sweep(spec)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err
    assert not (tmp_path / "out").exists()


def test_a_named_variant_is_a_method_of_a_sweep_and_brings_its_settings(tmp_path):
    grid = tmp_path / "grid.json"
    grid.write_text(json.dumps({"command": "train", "seeds": 1, "base": {"env": "empty-room", "steps": 800},
                                "variants": {"paper": {"method": "bonus"},
                                             "ours": {"method": "bonus-achieved-goal"}}}))
    _, configs = load_sweep(grid)
    paper, ours = configs[("paper", 0)], configs[("ours", 0)]
    assert (paper.method, paper.pursuit.bonus_inputs) == ("bonus", "observation")
    assert (ours.method, ours.pursuit.bonus_inputs) == ("bonus", "achieved-goal")


def test_a_sweep_runs_on_a_goal_env_with_the_goal_envs_configs_and_reuses_its_runs(tmp_path):
    """Every env the registry holds: a sweep on a goal env builds its configs (explore's
    ``ExploreConfig``, ``TrainConfig`` on the sphere task and for DDPG + HER),
    runs them as reproduce does and reuses the finished ones; kinds are not mixed."""
    pytest.importorskip("gymnasium_robotics")
    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.config import TrainConfig

    grid = tmp_path / "goal.json"
    grid.write_text(json.dumps({"command": "explore", "seeds": 1,
                                "base": {"env": "gym:FetchReach-v4", "method": "random", "steps": 200},
                                "variants": {"fine": {}, "coarse": {"bin_size": 0.1},
                                             "onehot": {"method": "novelty-pursuit",
                                                        "pursuit": {"rnd_inputs": "position-onehot"}}}}))
    kind, configs = load_sweep(grid)
    assert kind.config is ExploreConfig and configs[("coarse", 0)].bin_size == 0.1
    assert configs[("onehot", 0)].pursuit.rnd_inputs == "position-onehot"
    assert configs[("fine", 0)].pursuit.rnd_inputs == "observation"  # the goal envs' default (A.4)
    rows = run_sweep(grid, tmp_path / "out", workers=1, progress=False)
    assert [r["variant"] for r in rows] == ["fine", "coarse", "onehot"]
    assert rows[1]["entropy_mean"] < rows[0]["entropy_mean"]  # fewer, larger voxels: less entropy
    stamp = (tmp_path / "out" / "runs" / "fine" / "seed-0" / "summary.json").stat().st_mtime_ns
    assert run_sweep(grid, tmp_path / "out", workers=1, progress=False) == rows
    assert (tmp_path / "out" / "runs" / "fine" / "seed-0" / "summary.json").stat().st_mtime_ns == stamp

    for env, command, kind in (("fetch-reach-spheres", "train", TrainConfig),
                               ("gym:FetchReach-v4", "train", TrainConfig)):
        grid.write_text(json.dumps({"command": command, "base": {"env": env}, "variants": {"a": {}}}))
        assert load_sweep(grid)[0].config is kind
    grid.write_text(json.dumps({"command": "explore", "base": {"method": "random"},
                                "variants": {"maze": {}, "arm": {"env": "gym:FetchReach-v4"}}}))
    with pytest.raises(NoveltyPursuitError, match="different kinds"):
        load_sweep(grid)
