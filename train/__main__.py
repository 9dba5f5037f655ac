"""``python -m flexbase.train``: same as ``flexbase-train``."""

import sys

from .cli import main

sys.exit(main())
