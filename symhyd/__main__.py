"""``python -m symhyd``: the command line (:mod:`symhyd.cli`)."""

import sys

from symhyd.cli import main

sys.exit(main())
