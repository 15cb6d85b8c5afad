"""Griffe extension for the API reference: one numpydoc parameter entry per name.

The docstrings group parameters numpydoc's way, ``duration, sample_dt : float`` or
``state, params : InitialState, SpringParams``. Griffe gives every name of such a group the
default value (and, without a type, the annotation) of the first name, so the reference would
show ``sample_dt`` as required and ``params`` defaulting to ``PAPER_STATE``. Before the docstring
is parsed this extension rewrites each group of a Parameters section into one entry per name,
with that name's own type when the group lists one type per name, so griffe takes each default
from the signature. The source files are not touched.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

_ENTRY = re.compile(r"^(?P<indent>\s*)(?P<names>\*{0,2}\w+(?:, \*{0,2}\w+)+)(?: : (?P<type>.+))?$")
_SECTIONS = {"Parameters", "Other Parameters"}


def _split_types(type_text: str | None, count: int) -> list[str | None]:
    """One type per name when the group lists exactly that many plain type names, else the
    whole text for every name (``ndarray, shape (n,)`` is one type); none without a type
    (griffe then takes each name's annotation from the signature)."""
    if type_text is None:
        return [None] * count
    parts = [p.strip() for p in type_text.split(",")]
    if len(parts) == count and all(re.fullmatch(r"[\w.\[\] |]+", p) for p in parts):
        return parts
    return [type_text] * count


def split_parameter_groups(text: str) -> str:
    """``text`` with every grouped entry of its Parameters sections split into one per name."""
    lines = text.splitlines()
    out: list[str] = []
    section, entry_indent = "", 0
    i = 0
    while i < len(lines):
        line = lines[i]
        underline = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if underline and set(underline) == {"-"} and len(underline) >= 3:
            section = line.strip()
            entry_indent = len(line) - len(line.lstrip())  # entries sit at the header's indent
            out += [line, lines[i + 1]]
            i += 2
            continue
        match = _ENTRY.match(line) if section in _SECTIONS else None
        if not match or len(match["indent"]) != entry_indent:
            out.append(line)
            i += 1
            continue
        # the entry's description: the following lines indented deeper than the entry
        indent = len(match["indent"])
        j = i + 1
        while j < len(lines) and (
            not lines[j].strip() or len(lines[j]) - len(lines[j].lstrip()) > indent
        ):
            j += 1
        while j > i + 1 and not lines[j - 1].strip():
            j -= 1  # blank lines before the next entry stay between the entries
        description = lines[i + 1 : j]
        names = match["names"].split(", ")
        for name, type_text in zip(names, _split_types(match["type"], len(names)), strict=True):
            out.append(f"{match['indent']}{name}" + (f" : {type_text}" if type_text else ""))
            out += description
        i = j
    return "\n".join(out)


class SplitParameterGroups(griffe.Extension):
    """Split grouped numpydoc parameters of every function before its docstring is parsed."""

    def on_function_instance(self, *, func: griffe.Function, **kwargs: Any) -> None:
        if func.docstring is not None:
            func.docstring.value = split_parameter_groups(func.docstring.value)

    def on_class_instance(self, *, cls: griffe.Class, **kwargs: Any) -> None:
        # a class's docstring documents its __init__ (merge_init_into_class)
        if cls.docstring is not None:
            cls.docstring.value = split_parameter_groups(cls.docstring.value)
