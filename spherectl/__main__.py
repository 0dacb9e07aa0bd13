"""``python -m spherectl``: the ``spherectl`` command line (:func:`spherectl.cli.main`)."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
