"""``python -m prescribed.cli``: the command line (as ``prescribed``)."""

import sys

from . import main

sys.exit(main())
