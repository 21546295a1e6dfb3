"""The paper's settings (paper.py) are what the rows named after its methods run, on every
family, and ours (novelty-pursuit-plus) is every deviation of docs/methods.md."""

import json
from pathlib import Path

import pytest

from novelty_pursuit.report.methods import methods_markdown
from novelty_pursuit.paper import (FAMILIES, OURS, PAPER, ours_settings, paper_settings,
                                   value_at)
from novelty_pursuit.variants import (FIG4_ROWS, TABLE1_ROWS, deviations, display, footnote_lines, row_note,
                                      variant_label, with_variant)

from test_cli import run_cli

ROOT = Path(__file__).resolve().parents[1]

# one short run per family, as a user types it: (family, command and its options); the options
# given set nothing the paper fixes (budget, evaluation, episode length)
RUNS = {
    "mazes": ("explore", "--env", "empty-room", "--steps", "400"),
    "mario": ("train", "--env", "mario-1-1", "--steps", "320", "--max-episode-steps", "20", "--eval-interval", "320",
              "--eval-episodes", "1", "--final-eval-episodes", "1", "--no-overlap"),
    "goal-envs": ("explore", "--env", "gym:FetchReach-v4", "--steps", "200"),
    "spheres": ("train", "--env", "fetch-reach-spheres", "--steps", "400", "--eval-interval", "400",
                "--eval-episodes", "1"),
}


def test_methods_page_is_generated_from_the_paper_module():
    assert (ROOT / "docs" / "methods.md").read_text() == methods_markdown(), \
        "docs/methods.md is stale: python -m novelty_pursuit.report.methods > docs/methods.md"


def test_every_family_has_settings_and_ours_deviates_somewhere_with_a_reason():
    assert set(PAPER) == set(FAMILIES)
    for family in FAMILIES:
        keys = [s.key for s in PAPER[family]]
        assert len(keys) == len(set(keys)), f"{family}: a setting twice"
        assert all(s.cite for s in PAPER[family])
        assert ours_settings(family), family
        assert all(s.why for s in PAPER[family] if s.deviates), f"{family}: a deviation without its reason"


@pytest.mark.parametrize("family", FAMILIES)
def test_a_run_of_the_paper_row_saves_the_papers_settings(family, tmp_path):
    """The paper's method by its name runs Section 4.2, Table 3, A.3-A.5 as paper.py cites them;
    ours by its name runs every deviation, and each saved config reads back as its row."""
    for label, expected in (("novelty-pursuit", paper_settings(family)),
                            (OURS, {**paper_settings(family), **ours_settings(family)})):
        out = tmp_path / label
        done = run_cli(*RUNS[family], "--method", label, "--no-progress", "--out", str(out))
        assert done.returncode == 0, done.stderr
        config = json.loads((out / "config.json").read_text())
        wrong = {key: (value_at(config, key), value) for key, value in expected.items()
                 if value_at(config, key) != value}
        assert not wrong, f"{label} on {family}: saved (value, expected) {wrong}"
        assert variant_label(config) == label


def test_options_the_user_gives_win_over_ours(tmp_path):
    out = tmp_path / "run"
    done = run_cli("explore", "--method", OURS, "--steps", "400", "--goal-distance", "l2", "--hyperparams", "entropy_coef=0.05",
                   "--no-progress", "--out", str(out))
    assert done.returncode == 0, done.stderr
    config = json.loads((out / "config.json").read_text())
    assert config["pursuit"]["goal_distance"] == "l2" and config["learner"]["entropy_coef"] == 0.05
    assert config["pursuit"]["rnd_inputs"] == ours_settings("mazes")["pursuit.rnd_inputs"]


def test_rows_of_ours_are_marked_and_footnoted_and_the_papers_are_not():
    for label in (*TABLE1_ROWS, *FIG4_ROWS):
        ours = label in (OURS, "bonus-achieved-goal", "novelty-pursuit-min-density")
        assert display(label).endswith(" (ours)") == ours, label
        assert bool(deviations(label, "mazes")) == ours, label
    assert display(f"{OURS}, greedy") == f"{OURS} (ours), greedy"
    rows = ["random", "novelty-pursuit", OURS, "novelty-pursuit-eq3"]
    notes = footnote_lines((display(r), row_note(r, "mazes")) for r in rows)  # as every printed table
    assert [n.split(":")[0] for n in notes[1:]] == [f"{OURS} (ours)", "novelty-pursuit-eq3"]
    assert "goal_reward shaping" in notes[2]


def test_with_variant_refuses_a_row_on_a_family_where_it_is_the_papers_row():
    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.errors import NoveltyPursuitError
    from novelty_pursuit.config import ExploreConfig

    assert with_variant(ExploreConfig(), "novelty-pursuit-eq3").pursuit.goal_reward == "shaping"
    with pytest.raises(NoveltyPursuitError, match="no row"):
        with_variant(ExploreConfig(env="gym:FetchReach-v4"), "novelty-pursuit-eq3")
