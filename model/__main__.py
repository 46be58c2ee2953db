"""``python -m model``: the golden model's command line (:mod:`model.cli.parser` parses it,
:mod:`model.cli.commands` runs the commands)."""

import sys

from .cli.parser import main

if __name__ == "__main__":
    sys.exit(main())
