"""``python -m walking.cli``: the same as the ``rotto`` command."""

import sys

from walking.cli import main

sys.exit(main())
