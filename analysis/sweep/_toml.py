"""The TOML text of a sweep file: its keys' line numbers and the typed reading of its values.

Every refusal names the file, the line and the key (``bad.toml: line 5: [base] mass: ...``).
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from typing import Any

from swingspring_mj.core._errors import InputError, SwingSpringError

__all__ = ["SweepFile"]

KeyPath = tuple[str, ...]


class _Lines:
    """Line numbers of the keys of a TOML text (tomllib gives none): scans the source.

    Records ``[table]`` headers, ``key = value`` lines (dotted keys too) and the keys of inline
    tables on the same line; :meth:`line` returns the line of a key path or of its nearest
    recorded parent.
    """

    _HEADER = re.compile(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
    _KEY = re.compile(
        r"^\s*((?:[A-Za-z0-9_\-]+|\"[^\"]*\"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_\-]+|\"[^\"]*\"|'[^']*'))*)\s*="
    )
    _INLINE_KEY = re.compile(r"[{,]\s*([A-Za-z0-9_\-]+)\s*=")

    def __init__(self, text: str) -> None:
        self.where: dict[KeyPath, int] = {}
        table: KeyPath = ()
        for n, line in enumerate(text.splitlines(), 1):
            m = self._HEADER.match(line)
            if m:
                table = self._split(m.group(1))
                self.where.setdefault(table, n)
                continue
            m = self._KEY.match(line)
            if m:
                path = table + self._split(m.group(1))
                self.where.setdefault(path, n)
                rest = line[m.end() :]
                for key in self._INLINE_KEY.findall(rest):
                    self.where.setdefault((*path, key), n)

    @staticmethod
    def _split(dotted: str) -> KeyPath:
        return tuple(p.strip().strip("\"'") for p in dotted.split("."))

    def line(self, path: KeyPath) -> int | None:
        for i in range(len(path), 0, -1):
            if path[:i] in self.where:
                return self.where[path[:i]]
        return None


class SweepFile:
    """A parsed sweep file: its data, the lines of its keys, and checks that name them."""

    def __init__(self, text: str, source: str) -> None:
        self.source = source
        self.lines = _Lines(text)
        try:
            self.data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(
                f"{source}: not a valid TOML file: {exc}; see sweeps/README.md for the format"
            ) from None
        except RecursionError:  # tomllib parses nested arrays and tables recursively
            raise InputError(
                f"{source}: its arrays or inline tables are nested too deeply to parse (far "
                "deeper than a sweep file needs; see sweeps/README.md for the format)"
            ) from None

    # ------------------------------------------------------------------ messages
    def where(self, path: KeyPath) -> str:
        key = f"[{path[0]}]" + (f" {'.'.join(path[1:])}" if len(path) > 1 else "")
        line = self.lines.line(path)
        return f"{self.source}: line {line}: {key}" if line else f"{self.source}: {key}"

    def fail(self, path: KeyPath, message: str) -> SwingSpringError:
        return InputError(f"{self.where(path)}: {message}")

    # ------------------------------------------------------------------ types
    def number(self, path: KeyPath, value: Any, *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(path, f"{value!r} is a {type(value).__name__}; give a number")
        v = float(value)
        if not math.isfinite(v):
            raise self.fail(path, f"{value!r} is not finite; give a finite number")
        if positive and v <= 0.0:
            raise self.fail(path, f"{value!r} is not allowed: it must be positive")
        return v

    def whole(self, path: KeyPath, value: Any, *, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(path, f"{value!r}: give a whole number >= {minimum}")
        return value

    def string(self, path: KeyPath, value: Any, choices: tuple[str, ...] | None = None) -> str:
        if not isinstance(value, str):
            raise self.fail(path, f"{value!r} is a {type(value).__name__}; give a string")
        if choices is not None and value not in choices:
            raise self.fail(path, f"{value!r} is not allowed; choose one of {', '.join(choices)}")
        return value

    def table(self, name: str) -> dict[str, Any]:
        value = self.data.get(name, {})
        if not isinstance(value, dict):
            raise self.fail((name,), f"must be a table ([{name}]), not a {type(value).__name__}")
        return value

    def unknown(self, table: str, keys: dict[str, Any], allowed: set[str] | dict) -> None:
        for key in keys:
            if key not in allowed:
                close = difflib.get_close_matches(key, list(allowed), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise self.fail(
                    (table, key),
                    f"unknown key {key!r}{hint}; allowed in [{table}]: "
                    + ", ".join(sorted(allowed)),
                )
