"""results/index.md, docs/reproducing.md's claims and the README's headline are generated from
the folders in results/: stale text fails here. The claims are checked on every seed."""

from __future__ import annotations

import csv
import json
import shlex
from pathlib import Path

import pytest

from novelty_pursuit.report.results import (TARGETS, above, above_each, at_budget, claims, generated, goal_shares,
                                            order, read_manifest, splice, walls_entropies)
from novelty_pursuit.variants import PEER_MARK, TABLE1_ROWS

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("path", [p.relative_to(ROOT).as_posix() for p in generated(ROOT)])
def test_generated_texts_are_current(path):
    wanted = generated(ROOT)[ROOT / path]
    assert (ROOT / path).read_text() == wanted, \
        f"{path} is stale: python -m novelty_pursuit.report.results results --write"


def test_above_needs_every_seed_above_every_seed():
    assert above([2.0, 3.0], [1.0, 1.9])
    assert not above([2.0, 3.0], [1.0, 2.5])  # overlapping seeds: no claim of "above"
    assert not above([2.0, 2.0], [2.0])  # a tie is no "above"
    assert not above([], [1.0])


def test_an_order_names_the_pair_that_breaks_it():
    values = {"a": [3.0, 3.1], "b": [2.0, 2.9], "c": [2.5, 2.6]}
    assert order(values, ("a", "b"))[0] == "holds"
    verdict, numbers = order(values, ("a", "b", "c"))
    assert verdict == "does not hold" and "b and c overlap" in numbers
    verdict, numbers = order(values, ("c", "a"))
    assert verdict == "does not hold" and "a above c" in numbers
    assert order(values, ("a", "d"))[0] == "not measured"
    # at a fraction of the paper's budget a failed order is no finding against the paper
    assert at_budget(order(values, ("a", "b", "c")), " at 60K")[0] == "not measurable at our budget"
    assert at_budget(order(values, ("a", "b")), " at 60K")[0] == "holds"


def test_ours_above_each_of_the_papers_rows_needs_no_order_among_them():
    values = {"ours": [3.0, 3.1], "b": [2.0, 2.9], "c": [2.5, 2.6], "d": [3.05, 3.2]}
    verdict, numbers = above_each(values, "ours", ("b", "c"))  # b and c overlap: no matter for ours
    assert verdict == "holds" and numbers.count("ours") == 1
    verdict, numbers = above_each(values, "ours", ("b", "d"))
    assert verdict == "does not hold" and "ours and d overlap" in numbers
    assert above_each(values, "ours", ("e",))[0] == "not measured"


def test_every_folder_in_results_is_a_target_with_its_manifest():
    names = {t.name for t in TARGETS}
    assert len(names) == len(TARGETS)
    for folder in sorted(p for p in (ROOT / "results").iterdir() if (p / "MANIFEST").is_file()):
        assert folder.name in names
        manifest = read_manifest(folder)
        for key in ("command", "version", "commit", "machine", "seeds", "steps", "runs", "wall time"):
            assert manifest.get(key), f"{folder.name}/MANIFEST has no {key}"
        assert any((folder / "runs").iterdir())


def test_claims_of_a_regenerated_folder_are_verdicts_not_owed():
    for claim in claims(ROOT / "results"):
        regenerated = (ROOT / "results" / claim.target / "MANIFEST").is_file()
        if regenerated:  # a folder that is there gives a verdict; only a missing one is owed
            assert "owed" not in (claim.paper[0], claim.ours[0]), claim
        elif "owed" not in (claim.paper[0], claim.ours[0]):  # or a claim no target runs
            assert claim.paper[0] == claim.ours[0] == "not measurable at our budget", claim


def test_goal_shares_are_each_seeds_goals_reached_of_those_pursued(tmp_path):
    for row, counts in {"her": [(2, 8), (0, 4)], "distance": [(5, 10)]}.items():
        for seed, (reached, tried) in enumerate(counts):
            run = tmp_path / "runs" / row / f"seed-{seed}"
            run.mkdir(parents=True)
            (run / "summary.json").write_text(json.dumps({"goal_successes": reached, "goal_attempts": tried}))
    assert goal_shares(tmp_path) == {"her": [0.25, 0.0], "distance": [0.5]}
    verdict, numbers = order(goal_shares(tmp_path), ("distance", "her"), percent=True, places=1)
    assert verdict == "holds" and numbers == "distance 50.0% (1 seeds); her 0.0% to 25.0% (2 seeds)"


def test_the_main_job_prints_the_rows_of_results_table1():
    """The README's main job runs Table 1's default rows and the peers it names first: the rows of
    results/table1-empty-room, in its order."""
    folder = ROOT / "results" / "table1-empty-room"
    if not (folder / "MANIFEST").is_file():
        pytest.skip("results/table1-empty-room not regenerated yet")
    readme = (ROOT / "README.md").read_text()
    main_job = next(line for line in readme.splitlines() if line.startswith("bash setup.sh && ") and "reproduce" in line)
    peers = []
    for part in main_job.split(" && "):
        argv = shlex.split(part)
        if argv[1:2] == ["benchmarks/peers.py"]:
            algos = argv[argv.index("--algos") + 1].split(",")
            peers += [{"ppo-icm": "tianshou-ppo-icm"}.get(a, f"sb3-{a}") + PEER_MARK for a in algos]
        if "reproduce" in argv:
            assert "--methods" not in argv  # the default rows
    with (folder / "table1.csv").open() as f:
        rows = [r["method"] for r in csv.DictReader(f)]
    assert rows == [*TABLE1_ROWS, *peers]


def test_splice_replaces_only_between_its_markers():
    text = "a\n<!-- x:begin -->\nold\n<!-- x:end -->\nb\n"
    assert splice(text, "x", "new\n") == "a\n<!-- x:begin -->\nnew\n<!-- x:end -->\nb\n"
    with pytest.raises(ValueError):
        splice("no markers", "x", "new\n")


def test_every_kept_run_is_in_1_0_s_files():
    """No reader of files of before 1.0.0 is left, so every run kept in results/ must be in 1.0's
    files: its config reads back as this version writes it, and its summary is summary.json."""
    import json

    from novelty_pursuit.run.kinds import run_kind

    runs = sorted((ROOT / "results").glob("*/runs/**/complete.json"))
    for record in runs:
        run = record.parent
        config = json.loads((run / "config.json").read_text())
        summary = json.loads((run / "summary.json").read_text())
        assert not (run / "result.json").exists()
        if config.get("peer"):
            continue
        kind = "train" if "final_return" in summary else "explore"
        written = json.loads(json.dumps(run_kind(kind, config["env"]).config.from_dict(config).to_dict()))
        # every setting as this version writes it (a goal env's config also records what it derived)
        assert all(config.get(k) == v for k, v in written.items() if k != "version"), run


def test_pointmazes_entropies_are_each_layouts_seeds_from_the_start_asked(tmp_path):
    rows = [("u-maze", "fixed", "random", "6.6 6.5"), ("u-maze", "random", "random", "9.0 9.1"),
            ("u-maze", "fixed", "novelty-pursuit-plus", "7.1 7.2"), ("pillar", "fixed", "random", "7.7 7.6")]
    with (tmp_path / "walls.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["layout", "start", "method", "entropy_per_seed"])
        writer.writerows(rows)
    found = walls_entropies(tmp_path)
    assert list(found) == ["u-maze", "pillar"]  # the table's order
    assert found["u-maze"] == {"random": [6.6, 6.5], "novelty-pursuit-plus": [7.1, 7.2]}  # random starts left out
    assert walls_entropies(tmp_path, "random") == {"u-maze": {"random": [9.0, 9.1]}}
    assert walls_entropies(tmp_path / "none") == {}
