"""``report``'s page: the sections that ``report.build_report`` read from reproduction folders,
as one Markdown file (its images copied beside it) and one self-contained HTML page."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.report.report import DEVIATIONS, Report, Section, build_report
from novelty_pursuit.version import __version__


def settings_line(section: Section) -> str:
    s = section.settings
    skipped = (f"; skipped, config.json unreadable: {', '.join(s['unreadable'])}" if s.get("unreadable") else "")
    if "env" not in s:
        return f"source {section.source}; settings not recorded{skipped}"
    return (f"source {section.source}; env {s['env']}, {s['steps'] if s['steps'] is not None else 'default'} "
            f"steps a run, {s['seeds']} seed(s), runs: {', '.join(s['runs'])}; version {s['version']}; "
            f"machine: {s['machine']}{skipped}")


def deviations_of(section: Section) -> list[str]:
    return DEVIATIONS.get(section.key, [])


def _md(text) -> str:
    """Text from folder, variant and maze names as Markdown shows it: no raw HTML, no broken
    table cells or lines."""
    text = html.escape(str(text), quote=False).replace("\n", " ").replace("\r", " ")
    for mark in "\\`[]|":  # no link, image or code span a name could open; no broken table cell
        text = text.replace(mark, "\\" + mark)
    return text


def to_markdown(report: Report, image_names: dict[Path, str]) -> str:
    out = [f"# novelty-pursuit report\n\nWritten by novelty-pursuit {__version__} from {len(report.sections)} "
           f"table(s) and figure(s).\n"]
    for section in report.sections:
        out.append(f"## {_md(section.title)}\n\n{_md(settings_line(section))}\n")
        for table in section.tables:
            out.append("| " + " | ".join(map(_md, table[0])) + " |\n|" + "---|" * len(table[0]))
            out += ["| " + " | ".join(map(_md, row)) + " |" for row in table[1:]]
            out.append("")
        out += [f"{_md(note)}\n" for note in section.notes]
        out += [f"![{_md(section.title)}]({image_names[image]})\n" for image in section.images]
        deviations = deviations_of(section)
        if deviations:
            out.append("Deviations from the paper's printed setting:\n")
            out += [f"- {d}" for d in deviations]
            out.append("")
    out.append("## Missing\n")
    out += [f"- {title}" for title in report.missing] or ["- nothing: every table and figure of the paper is here"]
    if report.skipped:
        out.append("\n## Skipped folders\n")
        out += [f"- {_md(folder)}: {_md(why)}" for folder, why in report.skipped]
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
                     f"{html.escape(settings_line(section).replace('`', ''))}</p>")  # Markdown's code marks
        parts += [table_html(t) for t in section.tables]
        parts += [f"<p>{html.escape(n)}</p>" for n in section.notes]
        for image in section.images:
            data = base64.b64encode(section.image_data[image]).decode()
            parts.append(f"<img alt='{html.escape(section.title)}' src='data:image/png;base64,{data}'>")
        deviations = deviations_of(section)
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
    names, data = {}, {}
    for i, section in enumerate(report.sections):
        for image in section.images:
            names[image] = f"images/{i:02d}-{image.name}"
            data[image] = section.image_data[image]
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
            (out / name).write_bytes(data[image])
        written.write_text(json.dumps(sorted(Path(n).name for n in names.values())) + "\n")
        for name, text in (("report.md", markdown), ("report.html", page)):
            tmp = out / f".{name}.tmp"
            tmp.write_text(text)
            tmp.replace(out / name)
    except (OSError, ValueError) as exc:
        raise NoveltyPursuitError(f"cannot write the report into {out}: {getattr(exc, 'strerror', None) or exc}") \
            from None
    return report
