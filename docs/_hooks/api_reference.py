"""MkDocs hook: the API reference pages list the names each namespace really exports.

``swingspring_mj``, ``swingspring_mj.theory`` and ``swingspring_mj.measure`` re-export their
names lazily (a module ``__getattr__`` over an ``_EXPORTS`` table), which a static reader such as
griffe cannot follow. A page holding the marker ``<!-- api: swingspring_mj.theory -->`` gets one
mkdocstrings block per exported name, documented where it is implemented and headed by its
public name, so the reference stays complete when a name is added to a table. A name that the
top-level namespace also exports is documented once, on the top-level page, and linked from the
sub-namespace's page.
"""

from __future__ import annotations

import importlib
import re

_MARKER = re.compile(r"<!--\s*api:\s*([\w.]+)\s*-->")
_TOP = "swingspring_mj"


def _exports(namespace: str) -> dict[str, str]:
    return dict(importlib.import_module(namespace)._EXPORTS)


def _order(name: str) -> tuple[bool, str]:
    # classes and constants first, then functions, each alphabetical
    return (not name[0].isupper(), name.lower())


def _blocks(namespace: str) -> str:
    exports = _exports(namespace)
    top = _exports(_TOP) if namespace != _TOP else {}
    shared = sorted((n for n in exports if top.get(n) == exports[n]), key=_order)
    lines = []
    if shared:
        links = ", ".join(f"[`{n}`][{exports[n]}.{n}]" for n in shared)
        lines += [f"Also exported at the top level and documented there: {links}.", ""]
    for name in sorted(exports, key=_order):
        if name in shared:
            continue
        lines += [f"::: {exports[name]}.{name}", "    options:", "      heading_level: 2", ""]
    return "\n".join(lines)


def on_page_markdown(markdown: str, **kwargs: object) -> str:
    """Replace every API marker by the mkdocstrings blocks of that namespace's names."""
    return _MARKER.sub(lambda m: _blocks(m.group(1)), markdown)
