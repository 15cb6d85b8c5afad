"""The C reader of text tables (numpy's) gives exactly what the line-by-line reader gives, and
hands every table it cannot read exactly to the line-by-line reader (issue 24.3)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from swingspring_mj.core._errors import SwingSpringError
from swingspring_mj.measure import _tabular
from swingspring_mj.measure._tabular import read_tabular

N = 60


def _rows(sep: str = ",", dec: str = ".") -> list[str]:
    t = np.arange(N) * 0.0333
    x = 20.0 * np.cos(t * 4.9) + 0.123456789
    y = 5.0 * np.sin(t * 4.9) - 1e-7
    return [
        sep.join(f"{v:.9g}".replace(".", dec) for v in row) for row in zip(t, x, y, strict=True)
    ]


def _table(head: str, rows: list[str], nl: str = "\n") -> str:
    return nl.join([head, *rows]) + nl


CASES = {
    "plain": _table("t,x,y", _rows()),
    "crlf": _table("t,x,y", _rows(), "\r\n"),
    "cr": _table("t,x,y", _rows(), "\r"),
    "title and comments": "# tracker export\ntitle line\n" + _table("t,x (mm),y (mm)", _rows()),
    "tab": _table("time\tx\ty", _rows("\t")),
    "spaces": _table("t x y", _rows(" ")),
    "decimal comma": _table("t;x;y", _rows(";", ",")),
    "empty cells": _table(
        "t,x,y", [r if i % 7 else r.rsplit(",", 1)[0] + "," for i, r in enumerate(_rows())]
    ),
    "NA cells": _table(
        "t,x,y", [r if i % 5 else r.rsplit(",", 1)[0] + ",NA" for i, r in enumerate(_rows())]
    ),
    "nan cells": _table(
        "t,x,y", [r if i % 5 else r.rsplit(",", 1)[0] + ",nan" for i, r in enumerate(_rows())]
    ),
    "quoted": _table('"t","x","y"', ['"' + r.replace(",", '","') + '"' for r in _rows()]),
    "comment inside": _table("t,x,y", [*_rows()[:30], "# pause", *_rows()[30:]]),
    "blank line inside": _table("t,x,y", [*_rows()[:30], "", "   ", *_rows()[30:]]),
    "form feed": _table("t,x,y", _rows()).replace("\n", "\x0c", 5),
    "extra column": _table("t,x,y,note", [r + ",7" for r in _rows()]),
    "short row": _table("t,x,y", [*_rows()[:30], _rows()[30].rsplit(",", 1)[0], *_rows()[31:]]),
    "underscore digits": _table("t,x,y", [*_rows()[:10], "0.34,1_0,2", *_rows()[11:]]),
    "bom": "\ufeff" + _table("t,x,y", _rows()),
    "latin-1 header": _table("t,x,y,b\xe9b\xe9", [r + ",1" for r in _rows()]),
}


def _read(path, slow: bool, monkeypatch, **kw):
    with monkeypatch.context() as m:
        if slow:
            m.setattr(_tabular, "_parse_fast", lambda *a, **k: None)
        return read_tabular(path, **kw)


@pytest.mark.parametrize("name", sorted(CASES))
def test_fast_reader_equals_line_by_line(name, tmp_path, monkeypatch):
    text = CASES[name]
    path = tmp_path / "table.csv"
    path.write_bytes(text.encode("latin-1" if "latin" in name else "utf-8"))
    fast = _read(path, False, monkeypatch, units="mm")
    slow = _read(path, True, monkeypatch, units="mm")
    assert np.array_equal(fast.t, slow.t)
    assert np.array_equal(fast.pos, slow.pos, equal_nan=True)
    assert fast.settings == slow.settings


@pytest.mark.parametrize(
    "rows, message",
    [
        ([*_rows()[:30], _rows()[29], *_rows()[30:]], "duplicate time"),
        ([*_rows()[:30], _rows()[10], *_rows()[30:]], "the time goes back at line"),
        ([*_rows()[:30], "nan,1,2", *_rows()[30:]], "has no time"),
        ([*_rows()[:30], "0.99,abc,2", *_rows()[30:]], "is not a number"),
    ],
)
def test_errors_name_the_line_as_before(rows, message, tmp_path, monkeypatch):
    path = tmp_path / "bad.csv"
    path.write_text(_table("t,x,y", rows))
    with pytest.raises(SwingSpringError, match=message) as fast:
        _read(path, False, monkeypatch)
    with pytest.raises(SwingSpringError) as slow:
        _read(path, True, monkeypatch)
    assert str(fast.value) == str(slow.value)
    assert re.search(r"lines? \d+", str(fast.value))


def test_the_c_reader_reads_a_plain_table(tmp_path, monkeypatch):
    """The fast path is taken (not silently the line-by-line reader) for a plain table."""
    path = tmp_path / "plain.csv"
    path.write_text(CASES["plain"])
    calls = []

    def spy(*a, **k):
        out = original(*a, **k)
        calls.append(out is not None)
        return out

    original = _tabular._parse_fast
    monkeypatch.setattr(_tabular, "_parse_fast", spy)
    read_tabular(path)
    assert calls == [True]
