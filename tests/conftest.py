import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # minigrid imports pygame; no display here

import pytest  # noqa: E402

CORRIDOR = "########\n#S....G#\n########\n"


@pytest.fixture
def corridor(tmp_path):
    """A 1x6 corridor: the shortest path to the exit is 5 forward moves."""
    path = tmp_path / "corridor.txt"
    path.write_text(CORRIDOR)
    return f"maze:{path}"
