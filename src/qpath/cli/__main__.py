"""``python -m qpath.cli ARGS``: the same as ``qpath ARGS``."""

import sys

from . import main

sys.exit(main())
