"""``python -m gaitlib``: the same command line as the ``gaitlib`` console script."""

import sys

from gaitlib.cli import main

if __name__ == "__main__":  # importing the module (tools that import every module) runs nothing
    sys.exit(main())
