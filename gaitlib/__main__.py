"""``python -m gaitlib``: the same command line as the ``gaitlib`` console script."""

import sys

from gaitlib.cli import main

sys.exit(main())
