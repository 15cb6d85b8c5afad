"""``python -m swingspring_mj`` is the ``swingspring`` command."""

import sys

from swingspring_mj.cli import console_main

sys.exit(console_main())
