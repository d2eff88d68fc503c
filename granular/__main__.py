"""``python -m granular``: see :mod:`granular.study.cli`."""

import sys

from granular.study.cli import main

if __name__ == "__main__":
    sys.exit(main())
