"""``python -m secplan``: the ``secplan`` command line."""

import sys

from secplan.reports.cli import main

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
