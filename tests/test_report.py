"""``report`` over small real reproductions: its tables carry the runs' numbers."""

import csv
import json

import pytest

from novelty_pursuit.cli import main
from novelty_pursuit.report.report import Section, build_report, paper_order
from novelty_pursuit.report.report_page import write_report
from novelty_pursuit.grids.reproduce import reproduce_fig4, reproduce_table1
from novelty_pursuit.run.run_dir import write_record


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    import os

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    root = tmp_path_factory.mktemp("report")
    maze = root / "corridor.txt"
    maze.write_text("########\n#S....G#\n########\n")
    table = root / "table1"
    reproduce_table1(table, seeds=2, steps=320, workers=1, env=f"maze:{maze}", methods=("random", "novelty-pursuit"),
                     progress=False)
    fig4 = root / "fig4"
    reproduce_fig4(fig4, env=f"maze:{maze}", seeds=2, steps=320, workers=1, methods=("vanilla",), progress=False)
    return root, table, fig4


def test_the_report_holds_each_folders_numbers_and_names_what_is_missing(folders, tmp_path):
    root, table, fig4 = folders
    broken = root / "broken"  # a reproduction whose table was cut off mid-write
    (broken / "runs").mkdir(parents=True)
    (broken / "reproduction.json").write_text('{"format": "novelty-pursuit-reproduction"}')
    (broken / "table1.json").write_text('{"rows": [{"method": "random", "entropy_me')
    report = write_report([table, fig4, broken, root / "nowhere"], tmp_path / "r")
    text = (tmp_path / "r" / "report.md").read_text()
    rows = json.loads((table / "table1.json").read_text())["rows"]
    for row in rows:  # every method's entropy, as the reproduction wrote it
        assert f"| {row['method']} | {row['entropy_mean']:.3f} ± {row['entropy_std']:.3f} |" in text
    final = list(csv.DictReader((fig4 / "figure4_final.csv").open()))[0]
    # each row at its better evaluation mode (sampled or greedy), which the row names
    assert final["evaluation"] in ("sampled", "greedy")
    assert (f"| vanilla | {final['evaluation']} | 2 | {float(final['final_return_mean']):+.3f} ± "
            f"{float(final['final_return_std']):.3f} |") in text
    assert "320 steps a run, 2 seed(s)" in text
    assert {str(f) for f, _ in report.skipped} == {str(broken), str(root / "nowhere")}
    assert f"{broken}: table1.json unreadable" in text  # the broken folder is named with its reason
    missing = "\n".join(report.missing)
    assert "Table 1: entropy of visited states, Empty Room" in missing  # a corridor is not the paper's maze
    assert "Table 2" in missing and "Figure 3" in missing
    page = (tmp_path / "r" / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 2  # Figure 7 and Figure 4, embedded
    assert (tmp_path / "r" / "images").is_dir()


def test_report_refuses_to_overwrite_and_reports_nothing_to_report(folders, tmp_path, capsys):
    root, table, _ = folders
    assert main(["report", str(table), "--out", str(tmp_path / "r")]) == 0
    before = (tmp_path / "r" / "report.md").read_text()
    assert main(["report", str(table), "--out", str(tmp_path / "r")]) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "r" / "report.md").read_text() == before
    assert main(["report", str(root / "nowhere"), "--out", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nothing to report" in err
    assert not (tmp_path / "empty").exists()


def test_the_marker_of_a_new_reproduction_names_its_machine(folders):
    _, table, _ = folders
    marker = json.loads((table / "reproduction.json").read_text())
    assert "cores" in marker["machine"] and "torch" in marker["machine"]
    assert build_report([table]).sections[0].settings["machine"] == marker["machine"]


def test_a_figure7_reproduction_is_a_section_of_its_own(folders, tmp_path):
    root, _, _ = folders
    maze = root / "corridor.txt"
    seven = root / "fig7"
    reproduce_table1(seven, seeds=1, steps=320, workers=1, env=f"maze:{maze}", methods=("random",),
                     figure7_only=True, progress=False)
    assert not (seven / "table1.json").exists() and (seven / "figure7.csv").exists()
    report = build_report([seven])
    assert report.skipped == [] and [s.title for s in report.sections] == [
        "Figure 7: the queue and the true boundary (the corridor maze)"]
    assert report.sections[0].settings["env"] == f"maze:{maze}"  # the full spec stays in the settings line
    row = next(csv.DictReader((seven / "figure7.csv").open()))
    assert report.sections[0].tables[0][1][0] == row["seed"]


def test_table2s_section_names_each_rows_reward_reading(tmp_path):
    from novelty_pursuit.report.report import table2_section

    columns = ["level", "method", "seeds", "steps", "final_return_mean", "final_return_std", "farthest_x_pos",
               "level_share", "paper_mean", "paper_std"]
    row = ["1-1", "vanilla", "3", "60000", "78.47", "14.47", "3152", "0.997", "8.43", "0.14"]
    for name, extra, reading in (("clip", {"reward": "clip"}, "clip"), ("score", {"reward": "score"}, "score")):
        folder = tmp_path / name
        folder.mkdir()
        with open(folder / "table2.csv", "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(columns + list(extra))
            writer.writerow(row + list(extra.values()))
        table = table2_section(folder, {}).tables[0]
        assert table[0][4] == "reward" and table[1][4] == reading


def test_force_replaces_only_the_images_a_report_wrote_and_links_out_of_a_folder_are_left_out(folders, tmp_path):
    import shutil

    root, table, fig4 = folders
    out = tmp_path / "r"
    write_report([table], out)
    mine = out / "images" / "01-my-own-plot.png"
    mine.write_bytes(b"\x89PNG\r\n\x1a\n mine")
    # a folder whose figure4.png is a link to a file outside it, and one whose figure is no PNG
    linked, fake = tmp_path / "linked", tmp_path / "fake"
    shutil.copytree(fig4, linked)
    shutil.copytree(fig4, fake)
    secret = tmp_path / "secret.txt"
    secret.write_text("not for the report")
    (linked / "figure4.png").unlink()
    (linked / "figure4.png").symlink_to(secret)
    (fake / "figure4.png").write_text("<script>")
    report = write_report([table, linked, fake], out, force=True)
    assert mine.read_bytes().endswith(b" mine")  # the user's own file survives --force
    page = (out / "report.html").read_text()
    assert "not for the report" not in page and "<script>" not in page
    notes = [n for s in report.sections if s.source in (linked, fake) for n in s.notes]
    assert any("a link" in n for n in notes) and any("not a PNG file" in n for n in notes)


@pytest.mark.parametrize("what", ["csv-link", "json-link", "runs-link", "fifo", "huge"])
def test_report_reads_only_regular_files_inside_its_folders(folders, tmp_path, what):
    """No file reaches the page through a link (a CSV, a JSON or a folder on the way), no FIFO
    (which would hang the read) and nothing over 64 MiB."""
    import os
    import shutil

    root, table, fig4 = folders
    folder = tmp_path / "downloaded"
    shutil.copytree(table, folder)
    secret = tmp_path / "secret"
    secret.mkdir()
    (secret / "figure7.csv").write_text("x,y,visits\nSECRET-LINE,1,2\n")
    (secret / "table1.json").write_text(json.dumps({"rows": [{"method": "SECRET-ROW"}]}))
    if what == "csv-link":
        (folder / "figure7.csv").unlink()
        (folder / "figure7.csv").symlink_to(secret / "figure7.csv")
    elif what == "json-link":
        (folder / "table1.json").unlink()
        (folder / "table1.json").symlink_to(secret / "table1.json")
    elif what == "runs-link":  # a folder on the way: the runs' config.json files come from elsewhere
        shutil.copytree(folder / "runs", secret / "runs")
        for config in (secret / "runs").glob("*/seed-*/config.json"):
            config.write_text(json.dumps({**json.loads(config.read_text()), "env": "SECRET-ENV"}))
        shutil.rmtree(folder / "runs")
        (folder / "runs").symlink_to(secret / "runs")
    elif what == "fifo":
        (folder / "figure7.csv").unlink()
        os.mkfifo(folder / "figure7.csv")
    else:
        with open(folder / "table1.json", "r+b") as f:
            f.truncate(64 * 2**20 + 1)
    out = tmp_path / "report"
    write_report([folder, fig4], out)  # returns: a FIFO is not waited on
    page = (out / "report.md").read_text() + (out / "report.html").read_text()
    assert "SECRET" not in page


def test_odd_markers_corrupted_run_configs_and_html_in_names(folders, tmp_path):
    import shutil

    root, table, _ = folders
    odd = tmp_path / "<b>odd|name</b>"
    shutil.copytree(table, odd)
    (odd / "reproduction.json").write_text("[1, 2]")  # valid JSON, not an object
    (odd / "runs" / "random" / "seed-1" / "config.json").write_text("{cut")
    report = write_report([odd], tmp_path / "r")
    assert report.skipped == [] and report.sections[0].settings["machine"].startswith("not recorded")
    text = (tmp_path / "r" / "report.md").read_text()
    assert "skipped, config.json unreadable: random/seed-1" in text
    assert "<b>" not in text and "&lt;b&gt;odd\\|name&lt;/b&gt;" in text


def test_a_folder_without_readable_runs_is_skipped_not_guessed(folders, tmp_path):
    """The settings of a section come from its runs: a reproduction whose runs are gone is named
    and skipped, never given an env or the paper's numbers by guess."""
    import shutil

    _, table, _ = folders
    kept = tmp_path / "kept"
    shutil.copytree(table, kept, ignore=shutil.ignore_patterns("runs"))
    (kept / "runs").mkdir()
    report = build_report([kept])
    assert report.sections == [] and report.skipped == [(kept, "holds no readable run (its settings are unknown)")]


def test_a_tables_csv_holds_its_numbers_exactly_so_the_report_rounds_once(tmp_path):
    """A std of 0.75052 is 0.751 in the report, as the run printed it: a CSV cut to four
    decimals (0.7505) would be read back and rounded again, to 0.750."""
    import numpy as np

    from novelty_pursuit.grids.tables import write_rows_csv

    rows = [{"label": "sb3-ppo (peer)", "seeds": 5, "final_return_std": np.float64(0.75052),
             "final_return_mean": 0.148123456789}]
    write_rows_csv(rows, tmp_path / "t.csv")
    read = list(csv.DictReader((tmp_path / "t.csv").open()))[0]
    assert float(read["final_return_std"]) == 0.75052 and float(read["final_return_mean"]) == 0.148123456789
    assert f"{float(read['final_return_std']):.3f}" == "0.751" and read["seeds"] == "5"


def test_a_run_written_before_1_0_is_refused_in_one_line_not_read_by_guess(folders, tmp_path):
    """Before 0.11.0 a run's config held ACER's part as "acer" and its summary said "exit" for
    every env's success; 1.0 reads no such file (results/ holds 1.0's): a folder of then is a
    run of other settings, refused in one line with what differs, and runs again with --force."""
    import shutil

    from novelty_pursuit.errors import NoveltyPursuitError

    root, _, fig4 = folders
    old = tmp_path / "fig4"
    shutil.copytree(fig4, old)
    for path in (old / "runs").rglob("config.json"):
        config = json.loads(path.read_text())
        config["acer"] = config.pop("learner")
        path.write_text(json.dumps(config))
        write_record(path.parent)
    maze = root / "corridor.txt"
    with pytest.raises(NoveltyPursuitError, match="--force"):
        reproduce_fig4(old, env=f"maze:{maze}", seeds=2, steps=320, workers=1, methods=("vanilla",), progress=False)


def test_a_folder_of_reproductions_stands_for_the_reproductions_inside_it(folders, tmp_path):
    import shutil

    _, table, fig4 = folders
    results = tmp_path / "results"  # as results/ is: one folder per target beside an index
    for folder in (table, fig4):
        shutil.copytree(folder, results / folder.name)
    (results / "index.md").write_text("# Results\n")
    (results / "notes").mkdir()  # a folder that is no reproduction is not one of them
    whole, parts = build_report([results]), build_report([results / "fig4", results / "table1"])
    assert [s.title for s in whole.sections] == [s.title for s in parts.sections] and whole.sections
    assert whole.skipped == [] and whole.missing == parts.missing


def test_a_folder_of_targets_reads_in_the_papers_order_each_folders_sections_together(tmp_path):
    def folder(*keys):
        return [Section(key, key, tmp_path, {}) for key in keys]

    groups = [folder("table1:maze:comb.txt", "figure7:maze:comb.txt"), folder("table2"), folder("figure3"),
              folder("table1", "figure7"), folder("figure4:four-rooms")]
    ordered = [[s.key for s in group] for group in paper_order(groups)]
    assert ordered == [["table1", "figure7"], ["figure3"], ["figure4:four-rooms"], ["table2"],
                       ["table1:maze:comb.txt", "figure7:maze:comb.txt"]]


def test_figure3s_section_gives_pi_gs_share_of_goals_reached_per_row(folders):
    from novelty_pursuit.grids.reproduce import reproduce_fig3
    from novelty_pursuit.run.measure import read_result

    root, _, _ = folders
    fig3 = root / "fig3"
    reproduce_fig3(fig3, seeds=1, steps=640, workers=1, env=f"maze:{root / 'corridor.txt'}",
                   goal_rewards=("her", "distance"), progress=False)
    section = build_report([fig3]).sections[0]
    table = section.tables[0]
    assert section.key == "figure3" and table[0][-1] == "pi_g's goals reached, per seed"
    for line in table[1:]:  # each row's share from its own run's counts, not another row's
        summary = read_result(fig3 / "runs" / line[0] / "seed-0")
        assert summary["goal_attempts"] > 0
        assert line[-1] == f"{100 * summary['goal_successes'] / summary['goal_attempts']:.1f}%"
