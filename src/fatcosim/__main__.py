"""``python -m fatcosim``: the ``fatcosim`` command line (`fatcosim.cli.main`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
