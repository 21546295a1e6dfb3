"""docs/cli.md, generated from the parser: every command's ``--help`` as the command line prints
it, at a fixed width (``python -m novelty_pursuit.cli.reference > docs/cli.md``; a test fails
when the page is stale)."""

from __future__ import annotations

import argparse
import os
import sys

WIDTH = "100"  # argparse wraps to $COLUMNS: a fixed width gives the same page on every terminal


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:  # argparse keeps its subparsers only here
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def python() -> str:
    """The Python whose argparse printed the page (its layout differs between versions)."""
    return f"Python {sys.version_info.major}.{sys.version_info.minor}"


def cli_markdown() -> str:
    from novelty_pursuit.cli.parser import build_parser

    previous = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = WIDTH
    try:
        parser = build_parser()
        lines = ["# Command line reference", "",
                 "Generated from the parser by `python -m novelty_pursuit.cli.reference > docs/cli.md`; a test",
                 "fails when this page is stale. Each command's `--help`, as it prints with "
                 f"{python()}'s argparse.", "",
                 "```text", parser.format_help().rstrip(), "```", ""]
        for name, command in _subcommands(parser).items():
            targets = _subcommands(command)
            lines += [f"## {name}", "", "```text", command.format_help().rstrip(), "```", ""]
            for target, sub in targets.items():
                lines += [f"### {name} {target}", "", "```text", sub.format_help().rstrip(), "```", ""]
    finally:
        if previous is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = previous
    return "\n".join(lines)


if __name__ == "__main__":
    print(cli_markdown(), end="")
