"""ASCII maze layouts: ``#`` wall, ``.`` floor, ``S`` start, ``G`` exit.

The paper's two mazes ship as such files (``layouts/``); any other maze is one more file.
Coordinates follow minigrid: ``(x, y)`` with ``x`` the column and ``y`` the row, both
counted from the top-left corner of the file, walls included.
"""

from __future__ import annotations

import math
import os
import stat
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from novelty_pursuit.errors import NoveltyPursuitError

LAYOUT_DIR = Path(__file__).parent / "layouts"
_KNOWN = {"#", ".", "S", "G"}


class LayoutError(NoveltyPursuitError):
    """A malformed maze layout; the message names the file, the line and the problem."""


@dataclass(frozen=True)
class Layout:
    walls: np.ndarray  # bool [height, width], True where a wall stands
    start: tuple[int, int]  # (x, y)
    exit: tuple[int, int]  # (x, y)
    name: str = "maze"

    @property
    def width(self) -> int:
        return self.walls.shape[1]

    @property
    def height(self) -> int:
        return self.walls.shape[0]

    def reachable_cells(self) -> list[tuple[int, int]]:
        """Every floor cell reachable from the start (4-connected: the agent turns in place)."""
        return list(shortest_distances(self.walls, self.start))


def default_episode_limit(layout: Layout) -> int:
    """A custom maze's episode step limit: 5 steps per move of the longest shortest path
    from the start (a turn costs a step; 5 leaves room for a walk that errs), at least Empty
    Room's 190 (A.3), rounded up to a multiple of 10. 190 for both paper mazes' shapes, 390
    for the shipped serpentine, 550 for the spiral (docs/environments.md)."""
    farthest = max(shortest_distances(layout.walls, layout.start).values())
    return max(190, 10 * math.ceil(5 * farthest / 10))


def default_step_budget(episode_limit: int) -> int:
    """A custom maze's default step budget: about 1,000 episodes, as Table 3's budgets are
    (200K steps of 190, 500K of 500), rounded up to a multiple of 50K."""
    return 50_000 * math.ceil(1000 * episode_limit / 50_000)


def shortest_distances(walls: np.ndarray, source: tuple[int, int]) -> dict[tuple[int, int], int]:
    """Breadth-first distances in grid moves from ``source`` to every reachable floor cell."""
    dist = {source: 0}
    frontier = deque([source])
    while frontier:
        x, y = frontier.popleft()
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            nxt = (x + dx, y + dy)
            if nxt not in dist and not walls[nxt[1], nxt[0]]:
                dist[nxt] = dist[(x, y)] + 1
                frontier.append(nxt)
    return dist


def parse_layout(text: str, source: str = "<layout>") -> Layout:
    """Parse a layout, raising :class:`LayoutError` naming the first problem and its line."""
    lines = text.removeprefix("\ufeff").replace("\r\n", "\n").split("\n")  # a UTF-8 byte-order mark is no cell
    while lines and lines[-1].strip() == "":
        lines.pop()
    if not lines:
        raise LayoutError(f"{source}: layout is empty")

    width = len(lines[0])
    starts: list[tuple[int, int]] = []
    exits: list[tuple[int, int]] = []
    for y, row in enumerate(lines):
        where = f"{source} line {y + 1}"
        if len(row) != width:
            raise LayoutError(
                f"{where}: row has {len(row)} characters but line 1 has {width} (rows must be equally long)"
            )
        for x, ch in enumerate(row):
            if ch not in _KNOWN:
                raise LayoutError(
                    f"{where}, column {x + 1}: unknown character {ch!r} (use '#' wall, '.' floor, 'S' start, 'G' exit)"
                )
            on_border = y in (0, len(lines) - 1) or x in (0, width - 1)
            if on_border and ch != "#":
                raise LayoutError(f"{where}, column {x + 1}: the outer border must be wall '#', found {ch!r}")
            if ch == "S":
                starts.append((x, y))
            elif ch == "G":
                exits.append((x, y))

    for label, char, found in (("start", "S", starts), ("exit", "G", exits)):
        if not found:
            raise LayoutError(f"{source}: no {label} '{char}' in the layout")
        if len(found) > 1:
            raise LayoutError(
                f"{source} line {found[1][1] + 1}: a second {label} '{char}' (the first is on line {found[0][1] + 1})"
            )

    walls = np.array([[ch == "#" for ch in row] for row in lines], dtype=bool)
    start, exit_ = starts[0], exits[0]
    if exit_ not in shortest_distances(walls, start):
        raise LayoutError(
            f"{source} line {exit_[1] + 1}: the exit 'G' cannot be reached from the start 'S' on line {start[1] + 1}"
        )
    name = Path(source).stem if source != "<layout>" else "maze"
    return Layout(walls=walls, start=start, exit=exit_, name=name)


LAYOUT_MAX_BYTES = 2**20  # a 1,000 x 1,000 maze; /dev/zero or a FIFO is no layout


def read_layout_text(path: str | Path) -> str:
    """A layout file's text: a regular file of at most ``LAYOUT_MAX_BYTES`` (a device would be read
    for ever or into all memory, a FIFO waited on), else a :class:`LayoutError`."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO opens at once, and is refused below
        with os.fdopen(fd, "rb") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise LayoutError(f"cannot read maze layout {path}: not a regular file")
            if info.st_size > LAYOUT_MAX_BYTES:
                raise LayoutError(f"cannot read maze layout {path}: over {LAYOUT_MAX_BYTES // 2**20} MiB")
            return f.read(LAYOUT_MAX_BYTES + 1).decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise LayoutError(f"cannot read maze layout {path}: {reason}") from None


def load_layout(path: str | Path) -> Layout:
    """Read and parse a layout file; a missing or unreadable file is a :class:`LayoutError` too."""
    return parse_layout(read_layout_text(path), source=str(path))
