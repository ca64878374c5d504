"""``python -m swimopt``: the command line (:mod:`swimopt.app.cli`)."""

import sys

from swimopt.app.cli import main

sys.exit(main())
