"""Reading measured trajectories: plain CSV/TSV tables with a header, and the project's files.

:func:`read_any` opens what ``swingspring measure FILE`` is given: a ``.npz`` written by the
project (:func:`swingspring_mj.core._io.read_trajectory`, parameters and all) or any text table
(:func:`read_tabular`), including the project's own ``.csv`` (``t,x,y,z,vx,vy,vz``) and the
exports of Tracker, OpenCV scripts or motion-capture software.

Text tables
-----------
* **Delimiter**: tab, comma, semicolon or whitespace, taken from the header line (a semicolon
  table may use decimal commas). Lines starting with ``#`` are comments; the header is the last
  non-comment line before the first numeric line (so a Tracker export's extra title line is
  skipped). Quotes around names are removed.
* **Columns**: by default the columns named ``t`` (or ``time``), ``x``, ``y`` and optionally
  ``z`` (case-insensitive, a unit in brackets or after an underscore ignored: ``x (mm)``,
  ``x_mm``, ``Time [s]``). ``columns="time_s,bob_x,bob_y[,bob_z]"`` names the file's columns
  to use as ``t, x, y[, z]`` instead; 1-based numbers (``"1,2,3"``) also work, and then the
  file needs no header.
* **Units**: ``units`` (``mm``, ``cm``, ``m``) for positions and ``time_units`` (``s``, ``ms``);
  when not given, a unit written in the header (``x (mm)``) is used, else metres and seconds.
  A unit given that contradicts the header's (``x (mm)`` with ``units="cm"``) is refused.
* **Missing positions** (empty cells, ``nan``, ``NA``): the row is a dropped frame and is left
  out, with a note carried into the measurement's warnings. A missing *time* is an error, and
  so is a lone ``-`` or ``+`` (a sign without digits: a spreadsheet's accounting zero or a
  cut-off number, never read as missing), as every other cell that is no number.
* **Times** must increase strictly: a duplicate or a step back is an error naming both lines.
* **The camera's centre**: a comment above the first data row
  ``# camera centre x y z m: X Y Z ...`` (what ``swingspring track`` writes when a calibration
  fixes it; m in the rest plane's frame, ``z`` up, whatever ``units`` the positions have) is
  read into ``settings["camera_position_m"]`` (three floats) for ``swingspring fit``; a table
  without it has no such key. A malformed line, or two, is refused with its line.

Every problem is a :class:`swingspring_mj.SwingSpringError` with one line that names the
value and the fix. The result is a :class:`Trajectory` with ``engine="data"``: velocities,
energy and angular momentum NaN (finite differences of noisy positions would mean nothing;
the project's ``.csv`` velocities are kept), ``z`` NaN when the table has none, the times as in
the file (not shifted to 0), and ``settings["params_known"] = False`` - its ``params`` are a
placeholder (the paper's) that the measurement does not use.
"""

from __future__ import annotations

import codecs
import io
import itertools
import os
import re
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._io import (
    MAX_NPZ_BYTES,
    MAX_TABLE_BYTES,
    as_path,
    check_input_file,
    read_input_bytes,
)
from swingspring_mj.core._params import PAPER_PARAMS
from swingspring_mj.core._state import InitialState
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.measure._units import LENGTH_UNITS, TIME_UNITS

__all__ = [
    "CAMERA_CENTRE_COMMENT",
    "DATA_ENGINE",
    "LENGTH_UNITS",
    "TIME_UNITS",
    "read_any",
    "read_tabular",
    "trajectory_from_arrays",
]

DATA_ENGINE = "data"
#: The start of the header comment with the camera's centre (three numbers, m, follow).
CAMERA_CENTRE_COMMENT = "# camera centre x y z m:"
_CAMERA_RE = re.compile(r"^\s*#\s*camera centre x y z m:(?P<rest>.*)$", re.IGNORECASE)
#: Fewest samples with positions a table must hold.
MIN_ROWS = 20
_MISSING = {"", "nan", "na", "n/a", "null", "none"}
#: Cells that are a sign without digits. Not a missing cell: a spreadsheet's accounting format
#: writes 0 as ``-`` and a cut-off export leaves a sign alone, so reading it as a dropped frame
#: would hide a value. It is refused with its line as every other cell that is no number (the
#: table still counts as a row of numbers, so the error names that line, not the header).
_SIGNS = {"-", "+"}
_ALIASES = {
    "t": "t",
    "time": "t",
    "times": "t",
    "timestamp": "t",
    "x": "x",
    "y": "y",
    "z": "z",
    "vx": "vx",
    "vy": "vy",
    "vz": "vz",
}
_UNIT_RE = re.compile(
    r"^(?P<name>.*?)\s*(?:[\(\[]\s*(?P<u1>[a-z]+)\s*[\)\]]|_(?P<u2>mm|cm|m|s|ms))$"
)


def _normalise(name: str) -> tuple[str, str | None]:
    """``'X (mm)' -> ('x', 'mm')``, ``'time_s' -> ('time', 's')``, ``'x' -> ('x', None)``."""
    n = name.strip().strip('"').strip("'").strip().lower()
    m = _UNIT_RE.match(n)
    if m:
        return m.group("name").strip(), m.group("u1") or m.group("u2")
    return n, None


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def _split(line: str, delim: str | None) -> list[str]:
    parts = line.split() if delim is None else line.split(delim)
    return [p.strip().strip('"').strip("'") for p in parts]


def _sniff(line: str) -> str | None:
    for d in ("\t", ";", ","):  # a semicolon table may hold decimal commas
        if d in line:
            return d
    return None


def _read_text(path: Path) -> tuple[bytes, str, str]:
    """The file's bytes, their text and its encoding (UTF-8, a BOM dropped, else Latin-1);
    binary refused."""
    raw = read_input_bytes(path, "trajectory file", MAX_TABLE_BYTES)
    if b"\0" in raw[:4096]:
        raise InputError(
            f"{str(path)!r} is not a trajectory: it is binary, not a text table; give a .npz "
            "written by swingspring or a CSV/TSV with a header such as t,x,y"
        )
    return raw, *_decode(raw)


def _decode(raw: bytes) -> tuple[str, str]:
    try:
        return raw.decode("utf-8-sig"), "utf-8"
    except UnicodeDecodeError:
        return raw.decode("latin-1"), "latin-1"


def _body(lines: list[str], start: int = 0) -> list[tuple[int, str]]:
    """``(line number, line)`` of the lines that are neither blank nor ``#`` comments."""
    return [
        (start + i + 1, ln)
        for i, ln in enumerate(lines)
        if ln.strip() and not ln.lstrip().startswith("#")
    ]


#: Line breaks of :meth:`str.splitlines` that the C reader does not take (``\r`` and ``\r\n``
#: it is given as ``\n``): a table holding one is read line by line.
_OTHER_BREAKS = "\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"


def _other_breaks(raw: bytes, skip: int, encoding: str) -> bool:
    """Whether ``raw[skip:]`` holds one of :data:`_OTHER_BREAKS` (single bytes searched
    first: a search for one byte is many times faster than for a sequence)."""
    if encoding != "utf-8":
        return any(raw.find(c.encode("latin-1"), skip) >= 0 for c in _OTHER_BREAKS[:6])
    if any(raw.find(c.encode(), skip) >= 0 for c in _OTHER_BREAKS[:5]):
        return True
    return any(
        raw.find(c.encode()[:1], skip) >= 0 and raw.find(c.encode(), skip) >= 0
        for c in _OTHER_BREAKS[5:]
    )


#: First chunk of the text searched for the header and the first data row (doubled as needed).
_HEAD_CHARS = 1 << 16


def _head(text: str) -> tuple[list[tuple[int, str]], list[int]]:
    """The body lines (:func:`_body`) of the start of ``text``: up to its first row of numbers
    and at least three lines (what :func:`_locate_table` reads; all lines when that is not
    found earlier), and their offsets in ``text``.

    The start is cut after a ``\n``, so its lines are the first lines of ``text.splitlines()``.
    """
    size = _HEAD_CHARS
    while True:
        end = text.rfind("\n", 0, size) + 1 if size < len(text) else len(text)
        whole = end <= 0 or end >= len(text)
        start = text if whole else text[:end]
        lines = start.splitlines()
        offsets = [0, *itertools.accumulate(len(pc) for pc in start.splitlines(keepends=True))]
        body = _body(lines)
        if whole or (len(body) >= 3 and _scan(body)[2] is not None):
            return body, [offsets[i - 1] for i, _ in body]
        size *= 2


def _header_camera(head: str, path: Path) -> dict[str, Any]:
    """``{"camera_position_m": [x, y, z]}`` from the camera-centre comment among the lines
    ``head`` above the first data row (module docstring), or ``{}`` without one."""
    found: list[tuple[int, list[float]]] = []
    for n, line in enumerate(head.splitlines(), 1):
        m = _CAMERA_RE.match(line)
        if m is None:
            continue
        toks = m.group("rest").split()[:3]
        try:
            xyz = [float(v) for v in toks]
        except ValueError:
            xyz = []
        if len(xyz) != 3 or not all(np.isfinite(xyz)):
            raise InputError(
                f"line {n} of {str(path)!r}: the camera centre {m.group('rest').strip()[:60]!r} "
                "is not three numbers x y z in m; correct the line or delete it (swingspring fit "
                "then takes --camera-position X,Y,Z)"
            )
        found.append((n, xyz))
    if len(found) > 1:
        raise InputError(
            f"lines {found[0][0]} and {found[1][0]} of {str(path)!r} both give a camera centre; "
            "keep the one of the camera that filmed the clip and delete the other"
        )
    return {"camera_position_m": found[0][1]} if found else {}


def _named_column(
    role: str, want: str, header: list[str] | None, norm: list[tuple[str, str | None]], path: Path
) -> int:
    """Index of the column ``want`` (a header name or a 1-based number) chosen for ``role``."""
    shown = ", ".join(header) if header else "(no header)"
    if want.isdigit():
        i = int(want) - 1
        width = len(header) if header is not None else None
        if i < 0 or (width is not None and i >= width):
            raise InputError(
                f"column number {want} for {role} is out of range: {str(path)!r} has {width} "
                f"columns ({shown}); give a number from 1 to {width}",
                parameter="columns",
            )
        return i
    if header is None:
        raise InputError(
            f"the column {want!r} for {role} is named but {str(path)!r} has no header line; "
            "give 1-based column numbers (e.g. 1,2,3) or add a header",
            parameter="columns",
        )
    exact = [j for j, h in enumerate(header) if h.strip() == want]
    loose = [j for j, (n, _) in enumerate(norm) if n == _normalise(want)[0]]
    hits = exact or loose
    if not hits:
        raise InputError(
            f"there is no column {want!r} for {role} in {str(path)!r}; its columns are: {shown}",
            parameter="columns",
        )
    return hits[0]


def _column_names(columns: object) -> list[str]:
    """A sequence of column names or 1-based numbers (``[1, 2, 3]``) as strings."""
    from swingspring_mj.core._validate import is_number

    try:
        items = list(columns)  # type: ignore[call-overload]
    except TypeError:
        items = None
    ok = items is not None and all(
        isinstance(c, str) or (is_number(c) and float(c) == int(c) and int(c) >= 1) for c in items
    )
    if not ok:
        raise InputError(
            f"columns = {columns!r}: give the names (or 1-based numbers) of the t,x,y[,z] "
            "columns, as 't,x,y' or ['t', 'x', 'y'] or [1, 2, 3]",
            parameter="columns",
        )
    return [c if isinstance(c, str) else str(int(c)) for c in items]  # type: ignore[union-attr]


def _resolve_columns(
    header: list[str] | None, columns: Sequence[str] | None, path: Path
) -> tuple[dict[str, int], dict[str, str | None]]:
    """Map roles ``t, x, y[, z, vx, vy, vz]`` to column indices; also the header's units."""
    norm = [_normalise(h) for h in header] if header is not None else []
    units = {}
    roles: dict[str, int] = {}
    if columns is not None:
        names = list(columns)
        if len(names) not in (3, 4):
            raise InputError(
                f"the columns need 3 or 4 names in the order t,x,y[,z]; got {len(names)} "
                f"({','.join(names)})",
                parameter="columns",
            )
        for role, want in zip(("t", "x", "y", "z"), names, strict=False):
            i = _named_column(role, want.strip(), header, norm, path)
            roles[role] = i
            units[role] = norm[i][1] if i < len(norm) else None
        return roles, units
    if header is None:
        raise InputError(
            f"{str(path)!r} has no header line (its first line holds numbers): add a header "
            "such as t,x,y or name the columns by number (e.g. 1,2,3)",
            parameter="columns",
        )
    for j, (n, u) in enumerate(norm):
        role = _ALIASES.get(n)
        if role is not None and role not in roles:
            roles[role] = j
            units[role] = u
    missing = [r for r in ("t", "x", "y") if r not in roles]
    if missing and len(header) == 1:
        raise InputError(
            f"{str(path)!r} has a single column ({header[0]!r}): a trajectory needs a time and "
            "two positions per row; separate the columns by commas, tabs, semicolons or spaces"
        )
    if missing:
        raise InputError(
            f"{str(path)!r} is not a trajectory table: no column named "
            f"{' or '.join(repr(m) for m in missing)} among {', '.join(header)}; name the time "
            "and position columns (e.g. time,bob_x,bob_y)",
            parameter="columns",
        )
    return roles, units


def _scale(
    kind: str,
    given: str | None,
    header_unit: str | None,
    column: str | None = None,
    path: Path | None = None,
) -> tuple[float, str]:
    """Factor to SI and the unit's name of the positions (``kind="length"``) or times.

    A unit given that contradicts the unit the header states for ``column`` (``x (mm)`` read
    with ``units="cm"``) is refused: one of the two is wrong, and which one only the user knows.
    """
    table, parameter = (LENGTH_UNITS, "units") if kind == "length" else (TIME_UNITS, "time_units")
    what = "position" if kind == "length" else "time"
    if given is not None:
        if given not in table:
            raise InputError(
                f"the {what} unit {given!r} is not known; choose one of {', '.join(table)}",
                parameter=parameter,
            )
        if header_unit in table and header_unit != given:
            where = f" of {str(path)!r}" if path is not None else ""
            raise InputError(
                f"the header{where} states the {what} unit {header_unit!r} (column "
                f"{column!r}) but the {what} unit {given!r} was given: leave the unit out to "
                f"use the header's {header_unit!r}, or correct the header",
                parameter=parameter,
            )
        return table[given], given
    if header_unit is not None and header_unit in table:
        return table[header_unit], header_unit
    return 1.0, "m" if kind == "length" else "s"


def _is_row(toks: list[str]) -> bool:
    """A row of numbers (missing cells allowed, at least one number)."""
    return (
        bool(toks)
        and all(_is_number(tok) or tok.lower() in _MISSING or tok in _SIGNS for tok in toks)
        and any(_is_number(tok) for tok in toks)
    )


def _scan(body: list[tuple[int, str]]) -> tuple[str | None, bool, int | None]:
    """Delimiter, decimal comma and index in ``body`` of the first data row (None if none)."""
    # from a line that is data in any layout (a title line above the header has no delimiter)
    delim = _sniff(body[min(2, len(body) - 1)][1])
    decimal_comma = False
    for k, (_, ln) in enumerate(body):
        toks = _split(ln, delim)
        if delim == ";" and any("," in tok for tok in toks):
            decimal_comma = True
            toks = [tok.replace(",", ".") for tok in toks]
        if _is_row(toks):
            return delim, decimal_comma, k
    return delim, decimal_comma, None


def _locate_table(
    body: list[tuple[int, str]], path: Path
) -> tuple[str | None, bool, list[str] | None, int]:
    """Delimiter, decimal comma, header (or None) and index in ``body`` of the first data row."""
    delim, decimal_comma, k = _scan(body)
    if k is not None:
        header = _split(body[k - 1][1], delim) if k > 0 else None
        nfields = len(_split(body[k][1], delim))
        if delim == "," and header is not None and len(header) < nfields <= 2 * len(header):
            # "0,0060,95,125" under "t,x,y": decimal commas in a comma-delimited table,
            # which no reader can split (it read t = 0 on every row)
            raise InputError(
                f"line {body[k][0]} of {str(path)!r} has {nfields} comma-separated fields "
                f"but the header ({body[k - 1][1].strip()[:60]}) names {len(header)}: the "
                "table seems to use the comma both as the delimiter and as the decimal "
                "mark, which cannot be split; export it with a semicolon or tab delimiter "
                "(decimal commas are fine there) or with decimal points"
            )
        return delim, decimal_comma, header, k
    if len(body) == 1:
        raise InputError(
            f"{str(path)!r} holds a header ({body[0][1].strip()[:60]}) but no data rows: give a "
            "table with one row of numbers per frame"
        )
    raise InputError(
        f"{str(path)!r} is not a trajectory: none of its {len(body)} lines is a row of "
        "numbers; give a table with a header (t,x,y) and one row of numbers per frame"
    )


def _parse_rows(
    rows: list[tuple[int, str]],
    roles: dict[str, int],
    delim: str | None,
    decimal_comma: bool,
    path: Path,
) -> dict[str, np.ndarray]:
    """The chosen columns as float arrays (NaN for missing cells), by role."""
    ncol = max(roles.values()) + 1
    order = list(roles)
    data = np.full((len(rows), len(order)), np.nan)
    for r, (lineno, ln) in enumerate(rows):
        toks = _split(ln.replace(",", ".") if decimal_comma else ln, delim)
        if len(toks) < ncol:
            toks = toks + [""] * (ncol - len(toks))
        for c, role in enumerate(order):
            tok = toks[roles[role]]
            if tok.lower() in _MISSING:
                continue
            if tok in _SIGNS:
                raise InputError(
                    f"line {lineno} of {str(path)!r}: {role} = {tok!r} is a sign without "
                    "digits, not a number (a spreadsheet's accounting format writes 0 as '-'; "
                    "a cut-off export leaves a lone sign); write the value, or leave the cell "
                    "empty for a dropped frame"
                )
            try:
                data[r, c] = float(tok)
            except ValueError:
                raise InputError(
                    f"line {lineno} of {str(path)!r}: {role} = {tok!r} is not a number; fix or "
                    "delete that row (empty cells are read as dropped frames)"
                ) from None
    return {role: data[:, c] for c, role in enumerate(order)}


class _NeedLines(Exception):
    """A row must be named by its line number, which the C reader does not keep: the table is
    read again line by line (:func:`_parse_rows`), which raises the error with the lines."""


def _check_times(
    t: np.ndarray, linenos: np.ndarray | None, scale: float, unit: str, path: Path
) -> None:
    """Times that increase strictly (``t`` in s, shown in the file's unit); ``linenos`` the
    rows' line numbers (None: :class:`_NeedLines` instead of an error)."""
    d = np.diff(t)
    if np.any(d <= 0.0) and linenos is None:
        raise _NeedLines
    if np.any(d == 0.0):
        i = int(np.argmax(d == 0.0))
        raise InputError(
            f"duplicate time t = {t[i] / scale:g} {unit} at lines {linenos[i]} and "
            f"{linenos[i + 1]} of {str(path)!r}: remove the repeated frame"
        )
    if np.any(d < 0.0):
        i = int(np.argmax(d < 0.0))
        raise InputError(
            f"the time goes back at line {linenos[i + 1]} of {str(path)!r} (t = "
            f"{t[i + 1] / scale:g} {unit} after {t[i] / scale:g} {unit}): sort the rows by time"
        )


def _frames(
    col: dict[str, np.ndarray], linenos: np.ndarray | None, t_scale: float, path: Path
) -> tuple[np.ndarray, list[str], np.ndarray, list[str]]:
    """Rows with a time and every position: their mask, the position roles, times (s), notes
    (``linenos`` as in :func:`_check_times`)."""
    t = col["t"]
    if not np.all(np.isfinite(t)):
        if linenos is None:
            raise _NeedLines
        bad = int(np.argmax(~np.isfinite(t)))
        raise InputError(
            f"line {linenos[bad]} of {str(path)!r} has no time: every row needs a finite t; "
            "delete rows without a time stamp"
        )
    pos_roles = ["x", "y"] + (["z"] if "z" in col and np.any(np.isfinite(col["z"])) else [])
    notes: list[str] = []
    present = np.isfinite(col[pos_roles[0]])  # column by column: no (n, 3) temporary
    for r in pos_roles[1:]:
        present &= np.isfinite(col[r])
    missing = int((~present).sum())
    if missing:
        notes.append(
            f"{missing} of {present.size} rows of {path.name} have no position "
            "(empty, NaN or infinite cells) and were left out as dropped frames"
        )
    if int(present.sum()) < MIN_ROWS:
        lacking = f" ({missing} rows have a time but no position)" if missing else ""
        raise InputError(
            f"{str(path)!r} has only {int(present.sum())} rows with a time and a position"
            f"{lacking}; the measurement needs at least {MIN_ROWS} (in practice several minutes "
            "of frames)"
        )
    return present, pos_roles, t[present] * t_scale, notes


def read_tabular(
    path: str | os.PathLike,
    *,
    columns: str | Sequence[str] | None = None,
    units: str | None = None,
    time_units: str | None = None,
) -> Trajectory:
    """Read a CSV/TSV table of tracked positions (module docstring) as a :class:`Trajectory`.

    Parameters
    ----------
    path : path-like
        The text table.
    columns : str or sequence of str, optional
        ``"t,x,y[,z]"``: the file's names (or 1-based numbers) of the time and position
        columns. Default: the columns named t/time, x, y, z.
    units : {"mm", "cm", "m"}, optional
        Unit of the positions (default: from the header, else m).
    time_units : {"s", "ms"}, optional
        Unit of the times (default: from the header, else s).
    """
    path = as_path(path, "trajectory file", "path")
    if isinstance(columns, str):
        columns = [c for c in columns.split(",") if c.strip()]
    elif columns is not None:
        columns = _column_names(columns)
    raw, text, encoding = _read_text(path)
    # the header and the first data row from the start of the text (all of it if need be)
    head, offsets = _head(text)
    if not head:
        raise InputError(f"{str(path)!r} is empty: it holds no header and no data rows")
    delim, decimal_comma, header, first = _locate_table(head, path)
    extra = _header_camera(text[: offsets[first]], path)
    roles, header_units = _resolve_columns(header, columns, path)
    names = {
        r: (header[i] if header is not None and i < len(header) else None) for r, i in roles.items()
    }
    t_scale, t_unit = _scale("time", time_units, header_units.get("t"), names.get("t"), path)
    if units is not None:
        _scale("length", units, None)
    # the bytes from the first data row: the encoding's length of the text before it
    skip = len(text[: offsets[first]].encode(encoding))
    if encoding == "utf-8" and raw.startswith(codecs.BOM_UTF8):
        skip += len(codecs.BOM_UTF8)
    del text
    fast = _parse_fast(raw, skip, encoding, roles, delim, decimal_comma)
    if fast is not None:
        del raw  # the columns are all that is needed now (2M rows: 50 MB of text)
        try:
            return _assemble(
                path,
                fast,
                None,
                roles,
                columns,
                header,
                header_units,
                units,
                t_scale,
                t_unit,
                extra,
            )
        except _NeedLines:
            raw = read_input_bytes(path, "trajectory file", MAX_TABLE_BYTES)
    # line by line: every cell checked, empty cells read as missing, bad rows named by line
    rows = _body(_decode(raw)[0].splitlines())[first:]
    del raw
    col = _parse_rows(rows, roles, delim, decimal_comma, path)
    linenos = np.array([ln for ln, _ in rows])
    return _assemble(
        path, col, linenos, roles, columns, header, header_units, units, t_scale, t_unit, extra
    )


def _parse_fast(
    raw: bytes,
    skip: int,
    encoding: str,
    roles: dict[str, int],
    delim: str | None,
    decimal_comma: bool,
) -> dict[str, np.ndarray] | None:
    """The chosen columns from the first data row on (``raw[skip:]``, text in ``encoding``) by
    numpy's C reader, or None when it cannot read them exactly as :func:`_parse_rows` would.

    The C reader converts numbers as ``float()`` does (correctly rounded, ``nan``/``inf``) but
    refuses every cell it cannot convert: empty or ``NA`` cells, quotes, comments and lines of
    blanks inside the table (it skips empty lines, as :func:`_body` does), short rows. Those
    tables, rarer and smaller, are read line by line.
    """
    if _other_breaks(raw, skip, encoding):
        return None
    data = raw[skip:].replace(b",", b".") if decimal_comma else raw
    start = 0 if decimal_comma else skip
    used = sorted(set(roles.values()))
    columns = _parse_pandas(data, start, delim, used)
    if columns is not None:
        return {role: columns[used.index(i)] for role, i in roles.items()}
    stream = io.BytesIO(data)
    stream.seek(start)
    try:
        # universal newlines: \r\n and \r end a line, as for str.splitlines
        arr = np.loadtxt(
            io.TextIOWrapper(stream, encoding=encoding, newline=None),
            delimiter=delim,
            comments=None,
            usecols=used,
            ndmin=2,
            dtype=np.float64,
        )
    except (ValueError, TypeError, IndexError):
        return None
    return {role: arr[:, used.index(i)] for role, i in roles.items()}


#: Tables of at least this many bytes (from the first data row; ~300,000 rows of t,x,y) are
#: read by pandas' C reader where pandas 3.1 or newer is installed (the ``fast`` extra): 5-6x
#: faster than ``np.loadtxt`` (2M rows of t,x,y,z: 0.3 against 1.8 s), less its import (~0.35
#: s), which a smaller table does not repay.
PANDAS_MIN_BYTES = 8 << 20
#: The bytes of a table that both readers read alike: plain numbers and line breaks (the
#: delimiter is added); anything else (spaces, quotes, ``nan``/``NA``, comments) goes to numpy.
_PLAIN_NUMBER_BYTES = b"0123456789.+-eE\r\n"


def _parse_pandas(
    data: bytes, start: int, delim: str | None, used: list[int]
) -> list[np.ndarray] | None:
    """The columns ``used`` (0-based, increasing) of the table ``data[start:]`` by pandas' C
    reader, each shape (rows,); None when pandas is not installed (or older than 3.1), the
    table is smaller than :data:`PANDAS_MIN_BYTES`, holds anything but plain numbers, or does
    not read.

    Identical to the other readers: pandas 3.1 converts every number correctly rounded, as
    ``float()`` does (its ``float_precision`` modes were merged into that one converter;
    ``tests/test_tabular_pandas.py`` checks 200,000 hard numbers), an empty cell or a short
    row is missing (NaN) as in :func:`_parse_rows`, blank lines and ``\r\n`` or ``\r`` line
    ends are skipped as there; a longer row than the first is an error, read by numpy.
    """
    if len(data) - start < PANDAS_MIN_BYTES or delim not in (",", ";", "\t"):
        return None
    try:
        import pandas as pd
    except ImportError:
        return None
    if tuple(int(p) for p in re.findall(r"\d+", pd.__version__)[:2]) < (3, 1):
        return None  # older converters may be 1 ulp off float() (pandas GH 17154)
    plain = _PLAIN_NUMBER_BYTES + delim.encode()
    # what is left of the whole once the plain bytes are deleted is the header's rest alone
    # (no copy of the 50 MB body)
    if len(data.translate(None, plain)) != len(data[:start].translate(None, plain)):
        return None
    stream = io.BytesIO(data)
    stream.seek(start)
    try:
        frame = pd.read_csv(
            stream, header=None, sep=delim, usecols=used, dtype=np.float64, engine="c"
        )
    except (ValueError, TypeError, IndexError, pd.errors.ParserError):
        return None
    if frame.shape[1] != len(used):
        return None
    # column by column: no (rows, columns) copy of the table (2M rows: 0.09 s, 64 MB)
    return [frame[c].to_numpy(dtype=np.float64) for c in frame.columns]


def _assemble(
    path: Path,
    col: dict[str, np.ndarray],
    linenos: np.ndarray | None,
    roles: dict[str, int],
    columns: Sequence[str] | None,
    header: list[str] | None,
    header_units: dict[str, str | None],
    units: str | None,
    t_scale: float,
    t_unit: str,
    extra: dict[str, Any] | None = None,
) -> Trajectory:
    """The :class:`Trajectory` of the parsed columns (``linenos``: as in :func:`_check_times`;
    ``extra``: settings from the header comments, :func:`_header_camera`)."""
    names = {
        r: (header[i] if header is not None and i < len(header) else None) for r, i in roles.items()
    }
    present, pos_roles, t, notes = _frames(col, linenos, t_scale, path)
    _check_times(t, None if linenos is None else linenos[present], t_scale, t_unit, path)
    n = t.size
    pos = np.full((n, 3), np.nan)
    used_units: dict[str, str] = {"t": t_unit}
    extent = []  # the range of x and y, m (of the contiguous columns, not of pos's strided ones)
    for k, role in enumerate(("x", "y", "z")):
        if role in pos_roles:
            s, u = _scale("length", units, header_units.get(role), names.get(role), path)
            c = col[role][present] * s
            pos[:, k] = c
            used_units[role] = u
            if k < 2:
                extent.append(float(np.max(c)) - float(np.min(c)))
            del c
    vel = _nan((n, 3))
    if all(r in col for r in ("vx", "vy", "vz")) and columns is None:
        s, _ = _scale("length", units, header_units.get("x"))
        v = np.column_stack([col["vx"], col["vy"], col["vz"]])[present] * s / t_scale
        if np.all(np.isfinite(v)):
            vel = v
    span = max(extent)
    if span > 5.0:
        notes.append(
            f"the positions of {path.name} span {span:.3g} m: if they are in mm or cm, give "
            "their unit (pixels must be calibrated to lengths first)"
        )
    settings: dict[str, Any] = {
        "source": str(path),
        "params_known": False,
        "has_z": "z" in pos_roles,
        "columns": {r: (header[i] if header is not None else i + 1) for r, i in roles.items()},
        "units": used_units,
        "reader_warnings": notes,
        **(extra or {}),
    }
    col.clear()  # the parsed table (2M rows: 48 MB) is not needed beside the trajectory
    return _data_trajectory(t, pos, vel, settings)


def trajectory_from_arrays(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike | None = None,
    *,
    source: str = "arrays",
) -> Trajectory:
    """A data :class:`Trajectory` (``engine="data"``) from measured arrays, SI units.

    ``t`` (s) and ``x, y[, z]`` (m), shape (n,); no velocities (NaN), ``z`` NaN when not given,
    ``params_known=False``. The arrays are checked when measured, not here.
    """
    cols = {"t": t, "x": x, "y": y, "z": z}
    arrays: dict[str, np.ndarray] = {}
    for name, value in cols.items():
        if value is None and name == "z":
            continue
        try:
            if value is None or isinstance(value, (str, bytes)):
                raise TypeError
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"{name} = {value!r} is not an array of numbers; give {name} as a 1-D array "
                f"({'s' if name == 't' else 'm'})",
                parameter=name,
            ) from None
        if arr.ndim != 1 or arr.shape != np.shape(arrays.get("t", arr)):
            raise InputError(
                f"{name} has shape {arr.shape}; t, x, y (and z) must be 1-D arrays of one "
                f"length (t: {np.shape(arrays.get('t', arr))})",
                parameter=name,
            )
        arrays[name] = arr
    t = arrays["t"]
    n = t.shape[0]
    pos = np.full((n, 3), np.nan)
    pos[:, 0] = arrays["x"]
    pos[:, 1] = arrays["y"]
    if z is not None:
        pos[:, 2] = arrays["z"]
    settings = {"source": source, "params_known": False, "has_z": z is not None}
    return _data_trajectory(t, pos, _nan((n, 3)), settings)


def _nan(shape: tuple[int, ...]) -> np.ndarray:
    """NaN of ``shape``, read-only and without memory per sample (what data do not have)."""
    return np.broadcast_to(np.nan, shape)


def _data_trajectory(
    t: np.ndarray, pos: np.ndarray, vel: np.ndarray, settings: dict[str, Any]
) -> Trajectory:
    """A :class:`Trajectory` of measured data: no energies, the paper's placeholder params."""
    n = t.shape[0]
    p0 = tuple(float(v) if np.isfinite(v) else 0.0 for v in (pos[0] if n else np.zeros(3)))
    return Trajectory(
        t=t,
        pos=pos,
        vel=vel,
        energy=_nan((n,)),
        angular_momentum=_nan((n,)),
        engine=DATA_ENGINE,
        params=PAPER_PARAMS,
        initial_state=InitialState(p0, (0.0, 0.0, 0.0)),
        settings=settings,
        energy_kind="unknown (measured data)",
    )


def read_any(
    path: str | os.PathLike,
    *,
    columns: str | Sequence[str] | None = None,
    units: str | None = None,
    time_units: str | None = None,
) -> Trajectory:
    """Read a project ``.npz`` (parameters included) or any text table (:func:`read_tabular`)."""
    path = as_path(path, "trajectory file", "path")
    if path.suffix.lower() == ".npz":
        given = {"columns": columns, "units": units, "time_units": time_units}
        named = [k for k, v in given.items() if v is not None]
        if named:
            raise InputError(
                f"{str(path)!r} is a .npz trajectory in SI units: column names and units apply "
                "to text tables only; drop them",
                parameter=named[0],
            )
        check_input_file(path, ".npz trajectory", MAX_NPZ_BYTES)
        from swingspring_mj.core._io import read_trajectory

        try:
            return read_trajectory(path)
        except (zipfile.BadZipFile, KeyError, ValueError, OSError, TypeError) as exc:
            if isinstance(exc, SwingSpringError):
                raise
            raise InputError(
                f"{str(path)!r} is not a swingspring .npz trajectory ({type(exc).__name__}: "
                f"{str(exc)[:80]}); give a trajectory the project wrote (write_trajectory) or a "
                "CSV/TSV table"
            ) from None
    return read_tabular(path, columns=columns, units=units, time_units=time_units)
