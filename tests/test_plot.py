"""``novelty-pursuit plot`` and the grouped curves behind Figures 3 and 4, on synthetic runs."""

import json

import numpy as np
import pytest

from novelty_pursuit.cli import main
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.report.plotting import grouped_curves


def fake_run(root, name, method, goal_reward, evals):
    """A run folder with config.json and metrics.csv holding the given eval returns per step."""
    run = root / name
    run.mkdir(parents=True)
    (run / "config.json").write_text(json.dumps({"method": method, "pursuit": {"goal_reward": goal_reward}}))
    lines = ["step,phase,policy,episode_return,episode_length", "50,train,pi_e,-1.0,190"]
    for step, returns in evals.items():
        lines += [f"{step},eval,pi_e,{r}," for r in returns]
    (run / "metrics.csv").write_text("\n".join(lines) + "\n")
    return run


@pytest.fixture
def runs(tmp_path):
    return [
        fake_run(tmp_path, "a0", "vanilla", "shaping", {0: [-1, -1], 100: [0.0, 0.2]}),   # means -1, 0.1
        fake_run(tmp_path, "a1", "vanilla", "shaping", {0: [-1, -1], 100: [0.4, 0.6]}),   # means -1, 0.5
        fake_run(tmp_path, "b0", "novelty-pursuit", "her", {0: [-1], 100: [0.9], 200: [1.0]}),
        fake_run(tmp_path, "b1", "novelty-pursuit", "her", {0: [-0.5], 100: [0.7]}),  # shorter: common steps
        fake_run(tmp_path, "b2", "novelty-pursuit", "shaping", {0: [0.0], 100: [0.3]}),
    ]


def test_bands_come_from_the_seeds_given(runs):
    curves = grouped_curves(runs, "method")
    # the paper's row with Eq. 3 in place of HER's reward is a row of its own (A.5's other sentence)
    assert set(curves) == {"vanilla", "novelty-pursuit", "novelty-pursuit-eq3"}
    v = curves["vanilla"]
    np.testing.assert_array_equal(v["steps"], [0, 100])
    np.testing.assert_allclose(v["mean"], [-1.0, 0.3])
    np.testing.assert_allclose(v["std"], [0.0, 0.2])
    n = curves["novelty-pursuit"]
    assert len(n["runs"]) == 2
    np.testing.assert_array_equal(n["steps"], [0, 100])  # only steps every seed has
    np.testing.assert_allclose(n["mean"], [-0.75, (0.9 + 0.7) / 2])
    # a subset of seeds gives that subset's band
    only_one = grouped_curves(runs[:1], "method")["vanilla"]
    np.testing.assert_allclose(only_one["std"], [0.0, 0.0])
    by_reward = grouped_curves(runs, "goal_reward")
    assert set(by_reward) == {"vanilla (shaping)", "novelty-pursuit (her)", "novelty-pursuit (shaping)"}


def test_plot_command_writes_png_and_csv(runs, tmp_path, capsys):
    out = tmp_path / "fig.png"
    assert main(["plot", *map(str, runs), "--out", str(out)]) == 0
    assert out.stat().st_size > 1000
    rows = (tmp_path / "fig.csv").read_text().splitlines()
    assert rows[0] == "group,step,mean,std,seeds"
    assert "vanilla,100,0.300000,0.200000,2" in rows
    assert "vanilla: 2 runs" in capsys.readouterr().out
    before = out.read_bytes()
    assert main(["plot", str(runs[0]), "--out", str(out)]) == 2  # no silent overwrite
    assert out.read_bytes() == before
    assert main(["plot", str(runs[0]), "--out", str(out), "--force"]) == 0


def test_plot_bad_input(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(NoveltyPursuitError, match="not a training run folder: it has no config.json"):
        grouped_curves([empty])
    assert main(["plot", str(empty), "--out", str(tmp_path / "x.png")]) == 2
    assert main(["plot", str(empty), "--out", str(tmp_path / "x.txt")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("novelty-pursuit: error:") for line in err)


def test_a_peer_is_drawn_dashed_whatever_mode_its_label_names(tmp_path, monkeypatch):
    """Figure 4 labels a curve with its evaluation mode after the peer mark ("sb3-ppo (peer),
    sampled"); peers stay dashed and ours solid."""
    import matplotlib.axes

    from novelty_pursuit.report.plotting import plot_grouped_curves

    styles = {}
    original = matplotlib.axes.Axes.plot

    def plot(self, x, y, fmt="-", **kwargs):
        styles[kwargs["label"].split(" (5 seeds)")[0]] = fmt
        return original(self, x, y, fmt, **kwargs)

    monkeypatch.setattr(matplotlib.axes.Axes, "plot", plot)
    curve = {"steps": np.array([0, 10]), "mean": np.array([-1.0, 0.5]), "std": np.zeros(2), "runs": [None] * 5}
    plot_grouped_curves({"novelty-pursuit, greedy": curve, "tianshou-ppo-icm (peer), sampled": curve},
                        tmp_path / "f.png", "Figure 4")
    assert styles == {"novelty-pursuit, greedy": "-", "tianshou-ppo-icm (peer), sampled": "--"}


def test_a_sphere_run_of_0_7_0_keeps_its_row_and_a_grid_names_its_runs_rows(tmp_path):
    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.goal_config import SphereTaskConfig

    saved = TrainConfig(env="fetch-reach-spheres", seed=0).to_dict()
    # written before the setting: pi_g pursued with HER's reward
    old = {**saved, "task": {k: v for k, v in saved["task"].items() if k != "pi_g_reward"}, "version": "0.7.0"}
    new = TrainConfig(env="fetch-reach-spheres", seed=0, task=SphereTaskConfig(pi_g_reward="shaping")).to_dict()  # Eq. 3, 0.8.0's default
    for name, config in (("old", old), ("new", new)):
        run = fake_run(tmp_path, name, "novelty-pursuit", "her", {0: [-1.0], 100: [0.0]})
        (run / "config.json").write_text(json.dumps(config))
    curves = grouped_curves([tmp_path / "old", tmp_path / "new"])
    assert set(curves) == {"novelty-pursuit", "novelty-pursuit-eq3"}
    # the rows a grid gives its runs win over what their configs say
    rows = {(tmp_path / "old").resolve(): "row a", (tmp_path / "new").resolve(): "row a"}
    assert list(grouped_curves([tmp_path / "old", tmp_path / "new"], labels=rows)) == ["row a"]
