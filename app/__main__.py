"""``python -m app``: start the hybridpm browser application."""

import sys

from .main import main

sys.exit(main())
