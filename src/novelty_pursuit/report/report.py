"""``report``: every table and figure that reproduction folders hold, in one Markdown file and
one self-contained HTML page (images embedded), each beside the paper's numbers where the
paper prints some, with the settings, seeds, budget and version that produced it.

A folder is read as ``reproduce`` or ``sweep`` wrote it: ``table1.json`` and ``figure7.*``
(Table 1, Figure 7), ``figure3_final.csv`` (Figure 3), ``figure4_final.csv`` (Figure 4, one
panel per env), ``sweep.csv`` (a sweep of one's own), ``walls.csv`` (PointMaze with walls,
``benchmarks/walls_explore.py``). The settings come from the runs' own ``config.json``.
Pieces of the paper that no folder holds are listed as missing; a folder that is not a
reproduction, or whose files do not parse (half-written, corrupted), is named and skipped,
never fatal. A folder of reproduction folders (such as ``results/``, one per target) stands for
the reproduction folders directly inside it.
"""

from __future__ import annotations

import csv
import errno
import io
import json
import math
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

from novelty_pursuit.grids.grid import MARKER, is_reproduction
from novelty_pursuit.grids.reproduce import NO_GAP, PAPER_MAX_ENTROPY, PAPER_TABLE1
from novelty_pursuit.grids.sweep import MEASURE_LABELS
from novelty_pursuit.variants import display, footnote_lines, is_peer

# What the paper holds, in its order; a report lists those no folder supplied.
PAPER_PIECES = (
    ("table1", "Table 1: entropy of visited states, Empty Room (Section 5.1)"),
    ("figure7", "Figure 7: the queue against the true exploration boundary (A.2)"),
    ("figure3", "Figure 3: pi_g's goal rewards, Empty Room (Section 5.2)"),
    ("figure4:empty-room", "Figure 4: Empty Room (Section 5.3)"),
    ("figure4:four-rooms", "Figure 4: Four Rooms (Section 5.3)"),
    ("figure4:fetch-reach-spheres", "Figure 4: FetchReach with four spheres (Section 5.3)"),
    ("table2", "Table 2 and Figures 5, 6, 8: SuperMarioBros (Section 5.3, A.2)"),
)
# Where every row of a piece departs from the paper's printed setup (each row's own settings
# are its footnote: the rows named after the paper's methods run them, docs/methods.md)
DEVIATIONS = {
    "table2": ["a budget of this machine's (the table's steps column), not Table 3's 18M steps"],
    "figure4:fetch-reach-spheres": [
        "the paper gives no budget for this task (the table's runs say theirs)",
        "under Eq. 3 (the row novelty-pursuit-eq3) pi_g's action penalty is scaled by eps, baselines' 1.0 x 0.05; "
        "unscaled, pi_g keeps still (docs/methods.md)",
    ],
}


def row_footnotes(rows: list[dict], key: str) -> list[str]:
    """One footnote per row that does not run the paper's settings: the row's own (``note``, as
    reproduce wrote it)."""
    return footnote_lines((display(r.get(key)), r.get("note")) for r in rows)


@dataclass
class Section:
    key: str  # PAPER_PIECES' key this section supplies
    title: str
    source: Path
    settings: dict
    tables: list[list[list[str]]] = field(default_factory=list)  # each: header row, then rows
    notes: list[str] = field(default_factory=list)
    images: list[Path] = field(default_factory=list)
    image_data: dict[Path, bytes] = field(default_factory=dict)  # each image's bytes, as read_folder read them


# rows that are no method of the paper, marked wherever a table holds them
PEER_NOTES = {
    "novelty-pursuit-min-density": ("the row novelty-pursuit-min-density is not the paper's: ours "
                                    "(novelty-pursuit-plus) with MEGA's goal selection (Pitis et al., 2020), the least "
                                    "dense achieved goal under a kernel density estimate in place of the queue "
                                    "(docs/methods.md)"),
    "novelty-pursuit-pi-e-leads": ("the row novelty-pursuit-pi-e-leads is ours, not the paper's: pi_e's policy "
                                   "leads each of pi_g's episodes for 0-25 steps before pi_g pursues its goal, "
                                   "and pi_g's targets move after every gradient step (docs/methods.md)"),
    "novelty-pursuit-eq3": ("the row novelty-pursuit-eq3 is pi_g on A.5's Eq. 3 with the Euclidean distance and the "
                            "env's rewards, the recipe A.5 gives first; A.5 reports FetchReach with HER, "
                            "novelty-pursuit's row (docs/methods.md)"),
    "novelty-pursuit-her": ("the row novelty-pursuit-her is explore's pi_g on HER's reward alone, as A.5 reports the "
                            "goal envs, with ours' other settings; ours (novelty-pursuit-plus) adds Eq. 3's shaping "
                            "over the experienced paths between voxels, as on the grid mazes (docs/methods.md)"),
}


PEER_ROWS = ("rows marked (peer) are other libraries' algorithms (Stable-Baselines3's PPO and A2C, Tianshou's PPO "
             "with ICM) trained by their own loops as their users train them, evaluated as ours (benchmarks/peers.py)")


def _peer_notes(labels) -> list[str]:
    labels = set(labels)
    return [note for label, note in PEER_NOTES.items() if label in labels] + \
        ([PEER_ROWS] if any(is_peer(label) for label in labels) else [])


class FolderError(Exception):
    """A folder's files cannot be read as reproduce writes them."""


READ_LIMIT = 64 * 2**20  # bytes: no file of a reproduction is near it


def read_inside(folder: Path, path: Path) -> bytes:
    """The bytes of ``path``, a regular file inside ``folder`` reached without following any link
    (each part opened relative to the last with ``O_NOFOLLOW``, so nothing swaps a link in between
    check and open), of at most ``READ_LIMIT`` bytes; ``FolderError`` for anything else (a link, a
    FIFO, a device). A report copies what it reads into its page: only its folders' own files."""
    parts = path.relative_to(folder).parts
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            flags = os.O_RDONLY | os.O_NOFOLLOW | (os.O_NONBLOCK if last else os.O_DIRECTORY)
            try:
                child = os.open(part, flags, dir_fd=fd)
            except OSError as exc:  # ELOOP: a link; ENOTDIR: a link or file where a folder should be
                raise FolderError(f"{path.relative_to(folder)} unreadable "
                                  f"({'a link' if exc.errno in (errno.ELOOP, errno.ENOTDIR) else exc.strerror})") \
                    from None
            os.close(fd)
            fd = child
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise FolderError(f"{path.relative_to(folder)} is not a regular file")
        if info.st_size > READ_LIMIT:
            raise FolderError(f"{path.relative_to(folder)} is over {READ_LIMIT // 2**20} MiB")
        with os.fdopen(os.dup(fd), "rb") as handle:
            return handle.read(READ_LIMIT + 1)[:READ_LIMIT]
    finally:
        os.close(fd)


def _read_csv(path: Path) -> list[dict]:
    try:
        rows = list(csv.DictReader(io.StringIO(read_inside(path.parent, path).decode(), newline="")))
    except (csv.Error, UnicodeDecodeError) as exc:
        raise FolderError(f"{path.name} unreadable ({type(exc).__name__})") from None
    if not rows or None in rows[0] or any(None in r.values() for r in rows):
        raise FolderError(f"{path.name} is empty or has ragged rows (half-written?)")
    return rows


def _read_json(path: Path, folder: Path | None = None) -> dict:
    try:
        data = json.loads(read_inside(folder or path.parent, path))
    except (ValueError, UnicodeDecodeError) as exc:
        raise FolderError(f"{path.name} unreadable ({type(exc).__name__})") from None
    if not isinstance(data, dict):
        raise FolderError(f"{path.name} is not a JSON object")
    return data


def _number(row: dict, key: str) -> float:
    try:
        return float(row[key])
    except (KeyError, TypeError, ValueError):
        raise FolderError(f"no number {key!r} in a row") from None


def _short(value: str) -> str:
    """A CSV cell as a table shows it: integers as they are, other numbers to 3 decimals."""
    try:
        number = float(value)
    except ValueError:
        return value
    return value if number.is_integer() and "." not in value else f"{number:.3f}"


def _env(settings: dict) -> str:
    """The env a folder's runs ran on (``run_settings``); a section needs one."""
    if "env" not in settings:
        raise FolderError("holds no readable run (its settings are unknown)")
    return settings["env"]


def env_title(env: str) -> str:
    """How a section title names an env: a maze file by its name (``maze:.../comb.txt`` is
    "the comb maze"), since the path says where it lies, not what it is; any other spec as given."""
    if env.startswith("maze:"):
        return f"the {Path(env[len('maze:'):]).stem} maze"
    return env


def run_settings(folder: Path) -> dict:
    """The settings behind a reproduction: from its runs' ``config.json`` files, what they
    share (env, steps, version) and what they span (methods, seeds)."""
    configs, unreadable = [], []
    for path in sorted((folder / "runs").glob("**/seed-*/config.json")):  # Table 2 nests LEVEL/METHOD
        run = path.parent.relative_to(folder / "runs").as_posix()
        try:
            config = _read_json(path, folder)
        except FolderError:
            config = None
        if not isinstance(config, dict):
            unreadable.append(run)  # named in the section, not dropped silently
            continue
        configs.append((path.parent.parent.relative_to(folder / "runs").as_posix(), config))
    if not configs:
        return {"unreadable": unreadable} if unreadable else {}

    def shared(key):
        values = {json.dumps(c.get(key), sort_keys=True) for _, c in configs}
        return json.loads(values.pop()) if len(values) == 1 else "varies"

    try:
        marker = _read_json(folder / MARKER)
    except FolderError:  # missing, or valid JSON of another shape: as if not recorded
        marker = {}
    return {"unreadable": unreadable, "env": shared("env"), "steps": shared("steps"), "version": shared("version"),
            "runs": sorted({label for label, _ in configs}),
            "seeds": max(sum(1 for label2, _ in configs if label2 == label) for label, _ in configs),
            "machine": marker.get("machine", "not recorded")}


def _table1_section(folder: Path, settings: dict) -> list[Section]:
    rows = _read_json(folder / "table1.json").get("rows")
    if not isinstance(rows, list) or not rows:
        raise FolderError("table1.json holds no rows")
    env = _env(settings)
    paper = env == "empty-room"
    unit = rows[0].get("visit_unit", "cells")
    table = [["method", "entropy (here)", "gap closed", "entropy (paper)", "gap closed (paper)", f"{unit} visited"]]
    for r in rows:
        method = r.get("method", "?")
        mean, std, gap = _number(r, "entropy_mean"), _number(r, "entropy_std"), _number(r, "gap_closed")
        paper_row = PAPER_TABLE1.get(method) if paper else None
        paper_gap = ((paper_row[0] - PAPER_TABLE1["random"][0]) / (PAPER_MAX_ENTROPY - PAPER_TABLE1["random"][0])
                     if paper_row else math.nan)
        table.append([display(method), f"{mean:.3f} ± {std:.3f}", f"{100 * gap:.0f}%" if math.isfinite(gap) else "—",
                      f"{paper_row[0]:.3f} ± {paper_row[1]:.3f}" if paper_row else "—",
                      f"{100 * paper_gap:.0f}%" if paper_row else "—", f"{_number(r, 'visited_cells'):.0f}"])
    key = "table1" if paper else f"table1:{env}"
    title = "Table 1: entropy of visited states" + ("" if paper else f" on {env_title(env)} (not in the paper)")
    h_max = _number(rows[0], "max_entropy")
    notes = [f"maximum entropy ln(reachable cells) = {h_max:.3f}" + (f" (paper {PAPER_MAX_ENTROPY})" if paper else "")
             + "; gap closed = (H - H_random) / (H_max - H_random)" if math.isfinite(h_max) else NO_GAP[unit]]
    notes += _peer_notes(r.get("method") for r in rows)
    notes += row_footnotes(rows, "method")
    sections = [Section(key, title, folder, settings, [table], notes)]
    if (folder / "figure7.csv").is_file() and (folder / "figure7.png").is_file():
        sections.append(_figure7_section(folder, settings, env))
    return sections


def _figure7_section(folder: Path, settings: dict, env: str | None = None) -> Section:
    """Figure 7 from a reproduction of Table 1 or of Figure 7 alone (``reproduce fig7``);
    ``env`` where the caller knows it better than the folder's runs."""
    env = env or _env(settings)
    lines = _read_csv(folder / "figure7.csv")
    seven = Section("figure7" if env == "empty-room" else f"figure7:{env}",
                    f"Figure 7: the queue and the true boundary ({env_title(env)})", folder, settings,
                    images=[folder / "figure7.png"])
    seven.tables.append([list(lines[0]), *[[_short(v) for v in r.values()] for r in lines]])
    return seven


# ---- a row's runs, read back (Figure 3's goal shares; results.py's claims) ----

def row_results(folder: Path, row: str) -> list[dict]:
    """Each seed's summary of one row of a target (``runs/ROW/seed-S``), seeds in order."""
    from novelty_pursuit.run.measure import read_result

    return [read_result(p.parent) for p in sorted((folder / "runs" / row).glob("seed-*/summary.json"))]


def goal_shares(folder: Path) -> dict[str, list[float]]:
    """Per row, each seed's share of the goals pi_g pursued that it reached (its runs' summaries)."""
    rows = sorted(p.name for p in (folder / "runs").iterdir() if p.is_dir()) if (folder / "runs").is_dir() else []
    shares = {row: [r["goal_successes"] / r["goal_attempts"] for r in row_results(folder, row)
                    if r.get("goal_attempts")] for row in rows}
    return {row: values for row, values in shares.items() if values}


def span(values: list[float], percent: bool = False, places: int | None = None) -> str:
    """The lowest and highest seed; ``percent``: a share, in percent; ``places`` decimals (by
    default none for a percentage, three otherwise)."""
    places = (0 if percent else 3) if places is None else places
    shown = [f"{100 * v:.{places}f}%" if percent else f"{v:.{places}f}" for v in (min(values), max(values))]
    return shown[0] if shown[0] == shown[1] else f"{shown[0]} to {shown[1]}"


def _final_returns_section(folder: Path, settings: dict, csv_name: str, figure: str) -> Section:
    rows = _read_csv(folder / csv_name)
    spheres = "final_spheres_mean" in rows[0]
    perturbed = spheres and "perturbed_return_mean" in rows[0]
    head = ["run", "evaluation", "seeds", "final return, mean ± std over seeds", "95% CI over seeds"]
    head += (["spheres caught per episode"] + (["from perturbed starts: return", "spheres"] if perturbed else [])
             if spheres else ["seeds that succeeded", "succeeded at the end"])
    table = [head]
    for r in rows:
        line = [display(r["label"]), r["evaluation"], r["seeds"],
                f"{_number(r, 'final_return_mean'):+.3f} ± {_number(r, 'final_return_std'):.3f}",
                f"{_number(r, 'final_return_ci_low'):+.3f} to {_number(r, 'final_return_ci_high'):+.3f}"]
        if spheres:
            line.append(f"{_number(r, 'final_spheres_mean'):.2f} ± {_number(r, 'final_spheres_std'):.2f}")
            if perturbed:
                line += [f"{_number(r, 'perturbed_return_mean'):+.3f} ± {_number(r, 'perturbed_return_std'):.3f}",
                         f"{_number(r, 'perturbed_spheres_mean'):.2f} ± {_number(r, 'perturbed_spheres_std'):.2f}"]
        else:
            line += [f"{_number(r, 'seeds_succeeded'):.0%}", f"{_number(r, 'seeds_succeeded_at_end'):.0%}"]
        table.append(line)
    env = _env(settings)
    if figure == "figure3":
        key, title = "figure3", f"Figure 3: pi_g's goal rewards on {env_title(env)} (pi_e evaluated)"
        # pi_e's return ties every row on Empty Room at our budget; pi_g's own share of the goals
        # it reached is what Figure 3's rewards change first, so it stands beside the return.
        shares = goal_shares(folder)
        if shares:
            table[0].append("pi_g's goals reached, per seed")
            for line, r in zip(table[1:], rows):
                line.append(span(shares[r["label"]], percent=True, places=1) if r["label"] in shares else "—")
    else:
        key, title = f"figure4:{env}", f"Figure 4: {env_title(env)}"
    notes = [f"final evaluation: {rows[0].get('final_episodes', '?')} episodes per seed"
             + "; each row at its better mode (sampled from pi, or greedy; own: the run's only mode)"
             + ("; perturbed starts: the gripper moved by a seeded offset before each episode" if perturbed else "")
             + "; the paper draws curves only, so there are no printed numbers to set beside these"]
    notes += _peer_notes(r["label"] for r in rows)
    notes += row_footnotes(rows, "label")
    image = folder / csv_name.replace("_final.csv", ".png")
    return Section(key, title, folder, settings, [table], notes, [image] if image.is_file() else [])


def _sweep_section(folder: Path, settings: dict) -> Section:
    rows = _read_csv(folder / "sweep.csv")
    measure = next((k[:-len("_mean")] for k in rows[0] if k.endswith("_mean")), None)
    if measure is None:
        raise FolderError("sweep.csv has no mean column")
    label = MEASURE_LABELS.get(measure, measure)
    table = [["variant", "seeds", f"{label}, mean ± std over seeds", "per seed"]]
    table += [[r["variant"], r["seeds"], f"{_number(r, measure + '_mean'):.3f} ± {_number(r, measure + '_std'):.3f}",
               r["per_seed"]] for r in rows]
    return Section(f"sweep:{folder}", f"Sweep: {folder.name} (not in the paper)", folder, settings, [table])


def _walls_section(folder: Path, settings: dict) -> Section:
    """``benchmarks/walls_explore.py``'s table: PointMaze layouts with walls, each method's entropy
    of visited voxels against random actions' from the same start."""
    rows = _read_csv(folder / "walls.csv")
    table = [["layout", "start", "method", "seeds", "entropy, mean (spread)", "per seed", "minus random",
              "beyond both spreads", "pi_g's goals reached"]]
    for r in rows:
        drawn = r.get("goals_drawn", "")
        goals = f"{int(_number(r, 'goals_reached')):,} of {int(_number(r, 'goals_drawn')):,} " \
                f"({_number(r, 'goals_reached') / max(_number(r, 'goals_drawn'), 1):.0%})" if drawn else "—"
        beyond = r.get("beyond_spreads", "")
        table.append([r["layout"], r["start"], display(r["method"]), r["seeds"],
                      f"{_number(r, 'entropy_mean'):.3f} ({_number(r, 'entropy_spread'):.3f})",
                      ", ".join(f"{float(v):.3f}" for v in r["entropy_per_seed"].split()),
                      f"{_number(r, 'minus_random'):+.3f}" if beyond else "—", beyond or "—", goals])
    notes = ["entropy of the visited voxels (side 0.05) of each run's achieved goals; spread = max - min over seeds; "
             "fixed: the ball starts in the layout's r cell every episode, random: in a random free cell, which "
             "spreads random actions evenly by construction (docs/methods.md)"]
    notes += _peer_notes(r["method"] for r in rows)
    image = folder / "walls.png"
    return Section(f"walls:{folder}", "PointMaze with walls: entropy against random actions (not in the paper)",
                   folder, settings, [table], notes, [image] if image.is_file() else [])


def table2_section(folder: Path, settings: dict) -> Section:
    rows = _read_csv(folder / "table2.csv")
    table = [["level", "method", "seeds", "steps", "reward", "final return (pi_e), mean ± std", "farthest x_pos",
              "of the way to the flag", "paper (18M steps)"]]
    table += [[r["level"], display(r["method"]), r["seeds"], r["steps"], r["reward"],
               f"{_number(r, 'final_return_mean'):+.2f} ± {_number(r, 'final_return_std'):.2f}", r["farthest_x_pos"],
               f"{_number(r, 'level_share'):.0%}" if r.get("level_share") not in (None, "nan") else "—",
               f"{_number(r, 'paper_mean'):.2f} ± {_number(r, 'paper_std'):.2f}"] for r in rows]
    images = [p for pattern in ("figure5-*.png", "figure6-*.png", "figure8-*.png") for p in sorted(folder.glob(pattern))]
    notes = ["x_pos: the left edge of the farthest 16-pixel tile any env step of a method's runs reached; "
             "Figures 6 and 8 draw seed 0's visited tiles over the level, methods in rows; reward: the reading of "
             "SuperMarioBros' reward (score, Section 5's, fits Table 2's scale, or clip, A.3's other reading)"]
    return Section("table2", "Table 2 and Figures 5, 6, 8: SuperMarioBros", folder, settings, [table], notes, images)


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _own_png(folder: Path, image: Path) -> bytes | str:
    """``image``'s bytes, or why it may not go into the report: it must be a PNG file inside
    ``folder`` (``read_inside``: a link could carry any readable file into the page)."""
    try:
        data = read_inside(folder, image)
    except FolderError as exc:
        return str(exc)
    return data if data.startswith(_PNG_SIGNATURE) else "not a PNG file"


def read_folder(folder: Path) -> list[Section]:
    """The sections one reproduction folder supplies; ``FolderError`` if it cannot be read."""
    if not folder.is_dir():
        raise FolderError("not a folder")
    if not is_reproduction(folder):
        raise FolderError("not a reproduction folder (no reproduction.json or runs/)")
    settings = run_settings(folder)
    sections = []
    if (folder / "table1.json").is_file():
        sections += _table1_section(folder, settings)
    elif (folder / "figure7.csv").is_file() and (folder / "figure7.png").is_file():
        sections.append(_figure7_section(folder, settings))
    if (folder / "figure3_final.csv").is_file():
        sections.append(_final_returns_section(folder, settings, "figure3_final.csv", "figure3"))
    if (folder / "figure4_final.csv").is_file():
        sections.append(_final_returns_section(folder, settings, "figure4_final.csv", "figure4"))
    if (folder / "sweep.csv").is_file():
        sections.append(_sweep_section(folder, settings))
    if (folder / "table2.csv").is_file():
        sections.append(table2_section(folder, settings))
    if (folder / "walls.csv").is_file():
        sections.append(_walls_section(folder, settings))
    if not sections:
        raise FolderError("holds no finished table or figure (still running, or interrupted before its tables)")
    for section in sections:
        kept = []
        for image in section.images:
            data = _own_png(folder, image)
            if isinstance(data, bytes):
                kept.append(image)
                section.image_data[image] = data  # the page gets these bytes: the file is not opened again
            else:
                section.notes.append(f"image {image.name} left out: {data}")
        section.images = kept
    return sections


@dataclass
class Report:
    sections: list[Section]
    skipped: list[tuple[Path, str]]
    missing: list[str]


def _expand(folder: Path) -> list[Path]:
    """``folder``, or the reproduction folders directly inside it where it is not one itself
    (``results/`` holds one per target beside its index): the files beside them are no
    reproduction, so they are not named as skipped."""
    if folder.is_dir() and not is_reproduction(folder):
        inside = sorted(p for p in folder.iterdir() if p.is_dir() and is_reproduction(p))
        if inside:
            return inside
    return [folder]


def paper_order(groups: list[list[Section]]) -> list[list[Section]]:
    """Folders' sections in the paper's order (PAPER_PIECES) of the first piece each supplies,
    folders of no piece of the paper after them, each folder's sections kept together."""
    rank = {key: i for i, (key, _) in enumerate(PAPER_PIECES)}
    return sorted(groups, key=lambda group: min((rank.get(s.key, len(rank)) for s in group), default=len(rank)))


def build_report(folders: list[str | Path]) -> Report:
    sections, skipped = [], []
    for given in map(Path, folders):
        groups = []
        for folder in _expand(given):
            try:
                groups.append(read_folder(folder))
            except FolderError as exc:
                skipped.append((folder, str(exc)))
        # a folder of targets reads in the paper's order; folders named one by one, as named
        for group in paper_order(groups):
            sections += group
    have = {s.key for s in sections}
    missing = [title for key, title in PAPER_PIECES if key not in have]
    return Report(sections, skipped, missing)
