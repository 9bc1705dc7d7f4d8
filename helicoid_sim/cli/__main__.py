"""``python -m helicoid_sim.cli``: the same as the ``helicoid-sim`` executable."""

import sys

from . import main

sys.exit(main())
