"""``python -m optocell.cli`` (same as the ``optocell`` command)."""

import sys

from . import main

sys.exit(main())
