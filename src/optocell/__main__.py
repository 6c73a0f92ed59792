"""``python -m optocell`` (same as the ``optocell`` command)."""

import sys

from .cli import main

sys.exit(main())
