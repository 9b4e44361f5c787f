"""``python -m ascent_opt``: the ``ascent-opt`` command line (see :mod:`ascent_opt.cli`)."""

from ascent_opt.cli import run

if __name__ == "__main__":
    run()
