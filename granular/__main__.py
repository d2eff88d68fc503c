"""``python -m granular``: see :mod:`granular.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
