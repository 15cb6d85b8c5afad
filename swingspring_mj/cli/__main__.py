"""``python -m swingspring_mj.cli`` is the ``swingspring`` command."""

import sys

from swingspring_mj.cli import console_main

sys.exit(console_main())
