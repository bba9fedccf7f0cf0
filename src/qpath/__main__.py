"""``python -m qpath``: the ``qpath`` command."""

import sys

from .cli import main

sys.exit(main())
