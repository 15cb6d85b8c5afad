"""The headless set-up lives in :mod:`swingspring_mj._headless` (the library's renderers need it
too); this name stays for the analysis harness and is the very same module object."""

import sys

from swingspring_mj import _headless as _impl

sys.modules[__name__] = _impl
