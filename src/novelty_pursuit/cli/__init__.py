"""``novelty-pursuit``: a thin command line over the library.

Every subcommand parses its options into the library's config dataclasses (``parser.py``) and
calls one library function (``commands.py``). Bad input ends in one line on stderr and exit
status 2, never a traceback.
"""

from __future__ import annotations

import signal
import sys
import threading

from novelty_pursuit.cli import commands
from novelty_pursuit.cli.parser import parse_args
from novelty_pursuit.errors import NoveltyPursuitError, NoveltyPursuitInterrupted


def main(argv: list[str] | None = None) -> int:
    # called with argv (from Python, the tests), the caller's signal handlers come back after it
    handlers_before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)} if argv is not None else {}
    try:
        return _main(argv)
    finally:
        if threading.current_thread() is threading.main_thread():
            for number, handler in handlers_before.items():
                signal.signal(number, handler)


def _main(argv: list[str] | None) -> int:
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
    except OSError as exc:  # a full disk, a folder gone: what the system said, in one line
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"novelty-pursuit: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 1
    return 0
