"""``python -m paper_repro.cli``: the same as the ``paper-repro`` console script."""

import sys

from . import main

sys.exit(main())
