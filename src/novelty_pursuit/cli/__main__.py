"""``python -m novelty_pursuit.cli``: the ``novelty-pursuit`` command."""

import sys

from novelty_pursuit.cli import main

sys.exit(main())
