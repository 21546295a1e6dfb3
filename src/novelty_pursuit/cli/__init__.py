"""``novelty-pursuit``: a thin command line over the library.

Every subcommand parses its options into the library's config dataclasses (``parser.py``) and
calls one library function (``commands.py``). Bad input ends in one line on stderr and exit
status 2, never a traceback.
"""

from __future__ import annotations

import sys

from novelty_pursuit.cli import commands
from novelty_pursuit.cli.parser import parse_args
from novelty_pursuit.errors import NoveltyPursuitError, NoveltyPursuitInterrupted


def main(argv: list[str] | None = None) -> int:
    handlers = {"train": commands.cmd_train, "evaluate": commands.cmd_evaluate, "explore": commands.cmd_explore,
                "reproduce": commands.cmd_reproduce, "plot": commands.cmd_plot, "envs": commands.cmd_envs,
                "report": commands.cmd_report, "sweep": commands.cmd_sweep,
                "hyperparams": commands.cmd_hyperparams}
    try:
        args = parse_args(argv)  # --hyperparams' errors are one line too
        handlers[args.command](args)
    except NoveltyPursuitError as exc:
        print(f"novelty-pursuit: error: {exc}", file=sys.stderr)
        return 2
    except NoveltyPursuitInterrupted as exc:
        print(f"novelty-pursuit: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("novelty-pursuit: interrupted", file=sys.stderr)
        return 130
    return 0
