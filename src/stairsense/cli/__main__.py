"""``python -m stairsense.cli``: the ``stairsense`` command."""

import sys

from stairsense.cli import main

sys.exit(main())
