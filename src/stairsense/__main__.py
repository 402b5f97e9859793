"""``python -m stairsense``: the ``stairsense`` command."""

import sys

from stairsense.cli import main

sys.exit(main())
