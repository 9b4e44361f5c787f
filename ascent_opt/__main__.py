"""``python -m ascent_opt``: the ``ascent-opt`` command line (see :mod:`ascent_opt.cli`)."""

import sys

from ascent_opt.cli import main

if __name__ == "__main__":
    sys.exit(main())
