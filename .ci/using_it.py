"""The README's "Using it" block, line by line, as ``.ci/wheel_check`` runs it.

Reads the first fenced code block under a heading (default ``## Using it`` of ``README.md``) at
check time, so the document and the check cannot drift, and prints one shell line per line of
the block, in order, each as the check runs it: the ``# comment`` stripped and, by the rules
below, nothing else changed but a shorter duration.

Rules (the only changes to a line):

1. ``--duration D`` with ``D`` above ``LONG_S`` (500 s) runs with ``--duration 500``: enough
   for the 2.5 modulation cycles (167 s each) that ``precession``, ``compare`` and ``measure``
   need, at half the cost of the block's 1000 s; a movie (``render``, ``swing-plane``, whose
   frames are the cost) runs with ``--duration 100`` (``MOVIE_S``) when it asks for more.
2. A ``swingspring sweep`` line that runs a sweep (``--out``) without ``--duration`` gets
   ``--duration 500`` (``SWEEP_S``, the same limit as rule 1): it replaces the sweep file's
   ``[base] duration`` (the README's tuning sweep: 1000 s, 18 runs), long enough for every run
   to be measured (the check requires every run's status to be ``ok``).
3. The viewer line (``python -m mujoco.viewer --mjcf PATH``) needs a display: it is replaced by
   loading the same ``PATH`` (the same shell words, so ``"$(swingspring info --model-path)"``
   is evaluated as in the block) with ``mujoco.MjModel.from_xml_path``.

Usage::

    python .ci/using_it.py [FILE] [--marker HEADING] [--original]

prints the lines (``--original``: as written, comments stripped, no rule applied); exits 1 with
a one-line message if the heading or its block is missing or the block is empty.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

LONG_S = 500.0
MOVIE_S = 100.0
MOVIES = ("render", "swing-plane")
SWEEP_S = 500.0
VIEWER = re.compile(r"^python3? -m mujoco\.viewer --mjcf (?P<path>.+)$")
LOAD = 'python -c "import sys, mujoco; mujoco.MjModel.from_xml_path(sys.argv[1])"'
DURATION = re.compile(r"(?<=--duration )(?P<d>[0-9.eE+-]+)\b")


def block_lines(text: str, marker: str) -> list[str]:
    """The lines of the first fenced block after the heading line ``marker`` (before the next
    heading of the same or a higher level), as written."""
    lines = text.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.strip() == marker)
    except StopIteration:
        raise ValueError(f"no heading {marker!r}") from None
    level = len(marker) - len(marker.lstrip("#"))
    inside: list[str] | None = None
    for line in lines[start + 1 :]:
        if inside is None:
            heading = len(line) - len(line.lstrip("#"))
            if 0 < heading <= level and line[heading : heading + 1] == " ":
                break
            if line.startswith("```"):
                inside = []
        elif line.startswith("```"):
            return inside
        else:
            inside.append(line)
    raise ValueError(f"no complete ``` block under {marker!r}")


def strip_comment(line: str) -> str:
    """``line`` without its shell comment: a ``#`` at the start of a word outside quotes."""
    quote, i = "", 0
    while i < len(line):
        ch = line[i]
        if quote:
            if ch == "\\" and quote == '"':
                i += 1  # the escaped character cannot end the quote
            elif ch == quote:
                quote = ""
        elif ch == "\\":
            i += 1
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip()
        i += 1
    return line.rstrip()


def as_checked(line: str) -> str:
    """The line as the check runs it (rules 1-3 of the module's docstring)."""
    viewer = VIEWER.match(line)
    if viewer:
        return f"{LOAD} {viewer['path']}"

    words = line.split()
    limit = MOVIE_S if words[:2] in (["swingspring", m] for m in MOVIES) else LONG_S

    def shorter(match: re.Match[str]) -> str:
        return f"{limit:g}" if float(match["d"]) > limit else match["d"]

    line = DURATION.sub(shorter, line)
    if words[:2] == ["swingspring", "sweep"] and "--out" in words and "--duration" not in words:
        line = f"{line} --duration {SWEEP_S:g}"
    return line


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("file", nargs="?", default="README.md", help="Markdown file (README.md)")
    p.add_argument("--marker", default="## Using it", help="heading line (## Using it)")
    p.add_argument("--original", action="store_true", help="the lines as written, no rules")
    args = p.parse_args(argv)
    try:
        raw = block_lines(Path(args.file).read_text(encoding="utf-8"), args.marker)
    except (OSError, ValueError) as exc:
        print(f"using_it: {args.file}: {exc}", file=sys.stderr)
        return 1
    lines = [strip_comment(line) for line in raw]
    lines = [line for line in lines if line]
    if not lines:
        print(f"using_it: {args.file}: the block under {args.marker!r} is empty", file=sys.stderr)
        return 1
    for line in lines:
        print(line if args.original else as_checked(line))
    return 0


if __name__ == "__main__":
    sys.exit(main())
