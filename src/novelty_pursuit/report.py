"""``report``: every table and figure that reproduction folders hold, in one Markdown file and
one self-contained HTML page (images embedded), each beside the paper's numbers where the
paper prints some, with the settings, seeds, budget and version that produced it.

A folder is read as ``reproduce`` or ``sweep`` wrote it: ``table1.json`` and ``figure7.*``
(Table 1, Figure 7), ``figure3_final.csv`` (Figure 3), ``figure4_final.csv`` (Figure 4, one
panel per env), ``sweep.csv`` (a sweep of one's own). The settings come from the runs' own
``config.json``. Pieces of the paper that no folder holds are listed as missing; a folder
that is not a reproduction, or whose files do not parse (half-written, corrupted), is named
and skipped, never fatal.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.grid import MARKER, is_reproduction
from novelty_pursuit.reproduce import PAPER_MAX_ENTROPY, PAPER_TABLE1
from novelty_pursuit.version import __version__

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
# Where ours departs from the paper's printed setting, per piece (the docs say why).
DEVIATIONS = {
    "table1": [
        "RND scores the achieved goal as one one-hot vector per coordinate, not A.4's view "
        "(docs/exploration.md, Figure 7)",
        "pi_g's shaping uses the experienced-path distance and sees g and g - ag (docs/exploration.md)",
        "pi_g reads its facing direction; the random baseline is 4.535 here against the paper's 5.129 "
        "(docs/exploration.md)",
    ],
    "figure4:maze": [
        "pi_e, vanilla and bonus learn at entropy 0.01, not Table 3's 0.10, with which none finds the exit "
        "here (docs/training.md)",
        "the bonus baseline's RND shares novelty-pursuit's inputs (from 0.4.0 one-hot positions, nearly a visit "
        "count), where the paper's bonus [7] scores observations (docs/training.md)",
    ],
    "table2": [
        "a budget of this machine's (the table's steps column), not Table 3's 18M steps",
        "RND scores Mario's 16-pixel tile (one-hot) by default, not frames with A.4's CNN (--rnd-inputs frame; "
        "docs/mario.md)",
    ],
    "figure4:fetch-reach-spheres": [
        "the paper gives no budget for this task; pi_e's action penalty is 0.02, not baselines' 1.0 "
        "(docs/goal-envs.md)",
    ],
}


@dataclass
class Section:
    key: str  # PAPER_PIECES' key this section supplies
    title: str
    source: Path
    settings: dict
    tables: list[list[list[str]]] = field(default_factory=list)  # each: header row, then rows
    notes: list[str] = field(default_factory=list)
    images: list[Path] = field(default_factory=list)


class FolderError(Exception):
    """A folder's files cannot be read as reproduce writes them."""


def _read_csv(path: Path) -> list[dict]:
    try:
        with path.open(newline="") as handle:
            rows = list(csv.DictReader(handle))
    except (OSError, csv.Error, UnicodeDecodeError) as exc:
        raise FolderError(f"{path.name} unreadable ({type(exc).__name__})") from None
    if not rows or None in rows[0] or any(None in r.values() for r in rows):
        raise FolderError(f"{path.name} is empty or has ragged rows (half-written?)")
    return rows


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError, UnicodeDecodeError) as exc:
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


def run_settings(folder: Path) -> dict:
    """The settings behind a reproduction: from its runs' ``config.json`` files, what they
    share (env, steps, version) and what they span (methods, seeds)."""
    configs, unreadable = [], []
    for path in sorted((folder / "runs").glob("**/seed-*/config.json")):  # Table 2 nests LEVEL/METHOD
        run = path.parent.relative_to(folder / "runs").as_posix()
        try:
            config = json.loads(path.read_text())
        except (OSError, ValueError):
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

    marker = {}
    try:
        marker = json.loads((folder / MARKER).read_text())
    except (OSError, ValueError):
        pass
    if not isinstance(marker, dict):  # valid JSON of another shape: as if not recorded
        marker = {}
    return {"unreadable": unreadable, "env": shared("env"), "steps": shared("steps"), "version": shared("version"),
            "runs": sorted({label for label, _ in configs}),
            "seeds": max(sum(1 for label2, _ in configs if label2 == label) for label, _ in configs),
            "machine": marker.get("machine", "not recorded (reproductions written before the report existed)")}


def _table1_section(folder: Path, settings: dict) -> list[Section]:
    rows = _read_json(folder / "table1.json").get("rows")
    if not isinstance(rows, list) or not rows:
        raise FolderError("table1.json holds no rows")
    env = settings.get("env", "empty-room")
    paper = env == "empty-room"
    table = [["method", "entropy (ours)", "gap closed", "entropy (paper)", "gap closed (paper)", "cells visited"]]
    for r in rows:
        method = r.get("method", "?")
        mean, std, gap = _number(r, "entropy_mean"), _number(r, "entropy_std"), _number(r, "gap_closed")
        paper_row = PAPER_TABLE1.get(method) if paper else None
        paper_gap = ((paper_row[0] - PAPER_TABLE1["random"][0]) / (PAPER_MAX_ENTROPY - PAPER_TABLE1["random"][0])
                     if paper_row else math.nan)
        table.append([method, f"{mean:.3f} ± {std:.3f}", f"{100 * gap:.0f}%" if math.isfinite(gap) else "—",
                      f"{paper_row[0]:.3f} ± {paper_row[1]:.3f}" if paper_row else "—",
                      f"{100 * paper_gap:.0f}%" if paper_row else "—", f"{_number(r, 'visited_cells'):.0f}"])
    key = "table1" if paper else f"table1:{env}"
    title = "Table 1: entropy of visited states" + ("" if paper else f" on {env} (not in the paper)")
    h_max = _number(rows[0], "max_entropy")
    notes = [f"maximum entropy ln(reachable cells) = {h_max:.3f}" + (f" (paper {PAPER_MAX_ENTROPY})" if paper else "")
             + "; gap closed = (H - H_random) / (H_max - H_random)" if math.isfinite(h_max) else
             "a new layout every episode: the entropy is over the grid's cells, with no map to take a maximum "
             "from, so no gap closed"]
    sections = [Section(key, title, folder, settings, [table], notes)]
    if (folder / "figure7.csv").is_file() and (folder / "figure7.png").is_file():
        sections.append(_figure7_section(folder, settings))
    return sections


def _figure7_section(folder: Path, settings: dict) -> Section:
    """Figure 7 from a reproduction of Table 1 or of Figure 7 alone (``reproduce fig7``)."""
    env = settings.get("env", "empty-room")
    lines = _read_csv(folder / "figure7.csv")
    seven = Section("figure7" if env == "empty-room" else f"figure7:{env}",
                    f"Figure 7: the queue and the true boundary ({env})", folder, settings,
                    images=[folder / "figure7.png"])
    seven.tables.append([list(lines[0]), *[[_short(v) for v in r.values()] for r in lines]])
    return seven


def _final_returns_section(folder: Path, settings: dict, csv_name: str, figure: str) -> Section:
    rows = _read_csv(folder / csv_name)
    spheres = "final_spheres_mean" in rows[0]
    perturbed = spheres and "perturbed_return_mean" in rows[0]
    modes = "evaluation" in rows[0]  # 0.6.0 on: each row at its better evaluation mode
    head = ["run", *(["evaluation"] if modes else []), "seeds", "final return, mean ± std over seeds",
            "95% CI over seeds"]
    head += (["spheres caught per episode"] + (["from perturbed starts: return", "spheres"] if perturbed else [])
             if spheres else ["seeds that reached the exit", "exit at the end"])
    table = [head]
    for r in rows:
        line = [r["label"], *([r["evaluation"]] if modes else []), r["seeds"],
                f"{_number(r, 'final_return_mean'):+.3f} ± {_number(r, 'final_return_std'):.3f}",
                f"{_number(r, 'final_return_ci_low'):+.3f} to {_number(r, 'final_return_ci_high'):+.3f}"]
        if spheres:
            line.append(f"{_number(r, 'final_spheres_mean'):.2f} ± {_number(r, 'final_spheres_std'):.2f}")
            if perturbed:
                line += [f"{_number(r, 'perturbed_return_mean'):+.3f} ± {_number(r, 'perturbed_return_std'):.3f}",
                         f"{_number(r, 'perturbed_spheres_mean'):.2f} ± {_number(r, 'perturbed_spheres_std'):.2f}"]
        else:
            line += [f"{_number(r, 'seeds_reached_exit'):.0%}", f"{_number(r, 'seeds_exit_at_end'):.0%}"]
        table.append(line)
    env = settings.get("env", "?")
    if figure == "figure3":
        key, title = "figure3", f"Figure 3: pi_g's goal rewards on {env} (pi_e evaluated)"
    else:
        key, title = f"figure4:{env}", f"Figure 4: {env}"
    notes = [f"final evaluation: {rows[0].get('final_episodes', '?')} episodes per seed"
             + ("; each row at its better mode (sampled from pi, or greedy; own: the run's only mode)" if modes else "")
             + ("; perturbed starts: the gripper moved by a seeded offset before each episode" if perturbed else "")
             + "; the paper draws curves only, so there are no printed numbers to set beside these"]
    image = folder / csv_name.replace("_final.csv", ".png")
    return Section(key, title, folder, settings, [table], notes, [image] if image.is_file() else [])


def _sweep_section(folder: Path, settings: dict) -> Section:
    rows = _read_csv(folder / "sweep.csv")
    measure = next((k[:-len("_mean")] for k in rows[0] if k.endswith("_mean")), None)
    if measure is None:
        raise FolderError("sweep.csv has no mean column")
    label = "entropy" if measure == "entropy" else "pi_e's final return"
    table = [["variant", "seeds", f"{label}, mean ± std over seeds", "per seed"]]
    table += [[r["variant"], r["seeds"], f"{_number(r, measure + '_mean'):.3f} ± {_number(r, measure + '_std'):.3f}",
               r["per_seed"]] for r in rows]
    return Section(f"sweep:{folder}", f"Sweep: {folder.name} (not in the paper)", folder, settings, [table])


def _table2_section(folder: Path, settings: dict) -> Section:
    rows = _read_csv(folder / "table2.csv")
    table = [["level", "method", "seeds", "steps", "reward", "final return (pi_e), mean ± std", "farthest x_pos",
              "of the way to the flag", "paper (18M steps)"]]
    # a table2.csv of 0.4.0 has no reward column: every run then read clip
    table += [[r["level"], r["method"], r["seeds"], r["steps"], r.get("reward") or "clip",
               f"{_number(r, 'final_return_mean'):+.2f} ± {_number(r, 'final_return_std'):.2f}", r["farthest_x_pos"],
               f"{_number(r, 'level_share'):.0%}" if r.get("level_share") not in (None, "nan") else "—",
               f"{_number(r, 'paper_mean'):.2f} ± {_number(r, 'paper_std'):.2f}"] for r in rows]
    images = [p for pattern in ("figure5-*.png", "figure6-*.png", "figure8-*.png") for p in sorted(folder.glob(pattern))]
    notes = ["x_pos: the left edge of the farthest 16-pixel tile any env step of a method's runs reached; "
             "Figures 6 and 8 draw seed 0's visited tiles over the level, methods in rows; reward: the reading of "
             "SuperMarioBros' reward (score, Section 5's, fits Table 2's scale; clip was 0.4.0's default)"]
    return Section("table2", "Table 2 and Figures 5, 6, 8: SuperMarioBros", folder, settings, [table], notes, images)


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _own_png(folder: Path, image: Path) -> str | None:
    """Why ``image`` may not go into the report, or None: it must be a PNG file inside
    ``folder`` (a link to anywhere else could carry any readable file into the page)."""
    try:
        inside = image.resolve().is_relative_to(folder.resolve())
        with open(image, "rb") as f:
            png = f.read(len(_PNG_SIGNATURE)) == _PNG_SIGNATURE
    except OSError as exc:
        return f"unreadable ({exc.strerror or exc})"
    if not inside:
        return "a link that leaves its folder"
    return None if png else "not a PNG file"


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
        sections.append(_table2_section(folder, settings))
    if not sections:
        raise FolderError("holds no finished table or figure (still running, or interrupted before its tables)")
    for section in sections:
        kept = []
        for image in section.images:
            why = _own_png(folder, image)
            if why is None:
                kept.append(image)
            else:
                section.notes.append(f"image {image.name} left out: {why}")
        section.images = kept
    return sections


@dataclass
class Report:
    sections: list[Section]
    skipped: list[tuple[Path, str]]
    missing: list[str]


def build_report(folders: list[str | Path]) -> Report:
    sections, skipped = [], []
    for folder in map(Path, folders):
        try:
            sections += read_folder(folder)
        except FolderError as exc:
            skipped.append((folder, str(exc)))
    have = {s.key for s in sections}
    missing = [title for key, title in PAPER_PIECES if key not in have]
    return Report(sections, skipped, missing)


def _settings_line(section: Section) -> str:
    s = section.settings
    skipped = (f"; skipped, config.json unreadable: {', '.join(s['unreadable'])}" if s.get("unreadable") else "")
    if "env" not in s:
        return f"source `{section.source}`; settings not recorded{skipped}"
    return (f"source `{section.source}`; env {s['env']}, {s['steps'] if s['steps'] is not None else 'default'} "
            f"steps a run, {s['seeds']} seed(s), runs: {', '.join(s['runs'])}; version {s['version']}; "
            f"machine: {s['machine']}{skipped}")


def _deviations(section: Section) -> list[str]:
    if section.key.startswith("figure4:") and section.key != "figure4:fetch-reach-spheres":
        return DEVIATIONS["figure4:maze"]  # ACER on a maze (the paper's two, or one's own)
    return DEVIATIONS.get(section.key, [])


def _md(text) -> str:
    """Text from folder, variant and maze names as Markdown shows it: no raw HTML, no broken
    table cells or lines."""
    return html.escape(str(text), quote=False).replace("|", "\\|").replace("\n", " ").replace("\r", " ")


def to_markdown(report: Report, image_names: dict[Path, str]) -> str:
    out = [f"# novelty-pursuit report\n\nWritten by novelty-pursuit {__version__} from {len(report.sections)} "
           f"table(s) and figure(s).\n"]
    for section in report.sections:
        out.append(f"## {_md(section.title)}\n\n{_md(_settings_line(section))}\n")
        for table in section.tables:
            out.append("| " + " | ".join(map(_md, table[0])) + " |\n|" + "---|" * len(table[0]))
            out += ["| " + " | ".join(map(_md, row)) + " |" for row in table[1:]]
            out.append("")
        out += [f"{_md(note)}\n" for note in section.notes]
        out += [f"![{_md(section.title)}]({image_names[image]})\n" for image in section.images]
        deviations = _deviations(section)
        if deviations:
            out.append("Deviations from the paper's printed setting:\n")
            out += [f"- {d}" for d in deviations]
            out.append("")
    out.append("## Missing\n")
    out += [f"- {title}" for title in report.missing] or ["- nothing: every table and figure of the paper is here"]
    if report.skipped:
        out.append("\n## Skipped folders\n")
        out += [f"- `{_md(folder)}`: {_md(why)}" for folder, why in report.skipped]
    return "\n".join(out) + "\n"


def to_html(report: Report) -> str:
    def table_html(table):
        head = "".join(f"<th>{html.escape(str(c))}</th>" for c in table[0])
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in table[1:])
        return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"

    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>novelty-pursuit report</title><style>"
             "body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.25em .6em}"
             "th{background:#eee}img{max-width:100%}.settings{color:#555;font-size:.9em}</style></head><body>",
             f"<h1>novelty-pursuit report</h1><p>Written by novelty-pursuit {html.escape(__version__)} from "
             f"{len(report.sections)} table(s) and figure(s).</p>"]
    for section in report.sections:
        parts.append(f"<h2>{html.escape(section.title)}</h2><p class='settings'>"
                     f"{html.escape(_settings_line(section))}</p>")
        parts += [table_html(t) for t in section.tables]
        parts += [f"<p>{html.escape(n)}</p>" for n in section.notes]
        for image in section.images:
            data = base64.b64encode(image.read_bytes()).decode()
            parts.append(f"<img alt='{html.escape(section.title)}' src='data:image/png;base64,{data}'>")
        deviations = _deviations(section)
        if deviations:
            parts.append("<p>Deviations from the paper's printed setting:</p><ul>"
                         + "".join(f"<li>{html.escape(d)}</li>" for d in deviations) + "</ul>")
    parts.append("<h2>Missing</h2><ul>" + ("".join(f"<li>{html.escape(t)}</li>" for t in report.missing)
                                           or "<li>nothing</li>") + "</ul>")
    if report.skipped:
        parts.append("<h2>Skipped folders</h2><ul>" + "".join(
            f"<li><code>{html.escape(str(f))}</code>: {html.escape(w)}</li>" for f, w in report.skipped) + "</ul>")
    parts.append("</body></html>")
    return "\n".join(parts)


WRITTEN = ".report-images.json"  # the images a report wrote, which --force may replace


def write_report(folders: list[str | Path], out_dir: str | Path, force: bool = False) -> Report:
    """Write ``report.md`` (with its images copied beside it) and ``report.html`` into
    ``out_dir``; an existing report there is replaced only with ``force``."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise NoveltyPursuitError(f"output path {out} exists and is not a folder")
    if (out / "report.md").exists() and not force:
        raise NoveltyPursuitError(f"{out} already holds a report; pass --force to replace it")
    report = build_report(folders)
    if not report.sections:
        why = "; ".join(f"{f}: {w}" for f, w in report.skipped) or "no folders given"
        raise NoveltyPursuitError(f"nothing to report ({why})")
    names = {}
    for i, section in enumerate(report.sections):
        for image in section.images:
            names[image] = f"images/{i:02d}-{image.name}"
    markdown, page = to_markdown(report, names), to_html(report)
    written = out / WRITTEN
    try:
        (out / "images").mkdir(parents=True, exist_ok=True)
        # the replaced report's images, as it listed them: never a file of the user's own
        earlier = json.loads(written.read_text()) if force and written.is_file() else []
        for name in earlier if isinstance(earlier, list) else []:
            stale = out / "images" / Path(str(name)).name
            if stale.is_file() and not stale.is_symlink():
                stale.unlink()
        for image, name in names.items():
            (out / name).write_bytes(image.read_bytes())
        written.write_text(json.dumps(sorted(Path(n).name for n in names.values())) + "\n")
        for name, text in (("report.md", markdown), ("report.html", page)):
            tmp = out / f".{name}.tmp"
            tmp.write_text(text)
            tmp.replace(out / name)
    except (OSError, ValueError) as exc:
        raise NoveltyPursuitError(f"cannot write the report into {out}: {getattr(exc, 'strerror', None) or exc}") \
            from None
    return report


__all__ = ["Report", "Section", "build_report", "write_report", "PAPER_PIECES"]
