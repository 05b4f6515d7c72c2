"""``python -m fxshade.sim.cli``: the ``fxshade`` command, for an environment without its
script on PATH."""

import sys

from fxshade.sim.cli import main

sys.exit(main())
