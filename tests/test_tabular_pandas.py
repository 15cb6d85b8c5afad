"""pandas' C reader for big tables (``measure._tabular._parse_pandas``) reads exactly what
numpy's reader and the line-by-line reader read: the same numbers to the bit, the same dropped
frames, notes and errors. The size threshold is lowered to 0 here so that small tables take the
pandas path; the reference is the same table read with the threshold out of reach."""

from __future__ import annotations

import random
import sys

import numpy as np
import pytest

from swingspring_mj import SwingSpringError
from swingspring_mj.measure import _tabular
from swingspring_mj.measure._tabular import read_any

pd = pytest.importorskip("pandas")


def _rows(n: int, seed: int = 0, z: bool = False) -> list[str]:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.01, 0.03, n))
    x = rng.normal(0.0, 80.0, n)
    y = rng.normal(0.0, 40.0, n)
    cells = [f"{a:.4f},{b:.3f},{c:.3f}" for a, b, c in zip(t, x, y, strict=True)]
    if z:
        zz = rng.normal(0.0, 10.0, n)
        cells = [f"{c},{w:.6g}" for c, w in zip(cells, zz, strict=True)]
    return cells


def _read_both(path, monkeypatch, **kw):
    """(pandas result, numpy/line-by-line result), or their two error messages."""
    out = []
    for threshold in (0, 1 << 62):
        monkeypatch.setattr(_tabular, "PANDAS_MIN_BYTES", threshold)
        try:
            out.append(read_any(path, **kw))
        except SwingSpringError as exc:
            out.append(str(exc))
    return out


def _same(a, b) -> None:
    if isinstance(a, str) or isinstance(b, str):
        assert a == b
        return
    assert np.array_equal(a.t, b.t)
    assert np.array_equal(a.pos, b.pos, equal_nan=True)
    assert a.settings == b.settings


@pytest.mark.parametrize(
    "name, header, body, newline",
    [
        ("plain", "t,x,y", _rows(400), "\n"),
        ("with z", "t,x,y,z", _rows(400, 1, z=True), "\n"),
        ("crlf", "t,x,y", _rows(400, 2), "\r\n"),
        ("cr", "t,x,y", _rows(400, 3), "\r"),
        ("blank lines", "t,x,y", [r if i % 50 else "" for i, r in enumerate(_rows(400, 4))], "\n"),
        (
            "empty cells (dropped frames)",
            "t,x,y",
            [
                r.replace(",", ",,", 1)[:-4] if i % 37 == 5 else r
                for i, r in enumerate(_rows(400, 5))
            ],
            "\n",
        ),
        (
            "short rows",
            "t,x,y",
            [r.rsplit(",", 1)[0] if i % 41 == 3 else r for i, r in enumerate(_rows(400, 6))],
            "\n",
        ),
        (
            "a longer row",
            "t,x,y",
            [r + ",9" if i == 200 else r for i, r in enumerate(_rows(400, 7))],
            "\n",
        ),
        (
            "nan cells",
            "t,x,y",
            [
                r.rsplit(",", 1)[0] + ",nan" if i % 30 == 1 else r
                for i, r in enumerate(_rows(400, 8))
            ],
            "\n",
        ),
        (
            "quoted cells",
            "t,x,y",
            [r.replace(",", ',"', 1) + '"' if i == 9 else r for i, r in enumerate(_rows(400, 9))],
            "\n",
        ),
        (
            "semicolons, decimal commas",
            "t;x;y",
            [r.replace(",", ";").replace(".", ",") for r in _rows(400, 10)],
            "\n",
        ),
        ("tabs", "t\tx\ty", [r.replace(",", "\t") for r in _rows(400, 11)], "\n"),
        ("trailing delimiter", "t,x,y,", [r + "," for r in _rows(400, 12)], "\n"),
        (
            "duplicate time",
            "t,x,y",
            [r if i != 300 else _rows(400, 13)[299] for i, r in enumerate(_rows(400, 13))],
            "\n",
        ),
        (
            "no time",
            "t,x,y",
            [r if i != 100 else "," + r.split(",", 1)[1] for i, r in enumerate(_rows(400, 14))],
            "\n",
        ),
        (
            # a sign without digits (an accounting zero, a cut-off number): refused with its
            # line by both, as any cell that is no number (it was read as a dropped frame)
            "lone signs",
            "t,x,y",
            [
                r.rsplit(",", 1)[0] + (",-" if i % 2 else ",+") if i % 97 == 7 else r
                for i, r in enumerate(_rows(400, 16))
            ],
            "\n",
        ),
        (
            "exponents and signs",
            "t,x,y",
            [r.replace(",", ",+", 1) + "e-0" for r in _rows(400, 15)],
            "\n",
        ),
    ],
)
def test_pandas_reads_what_numpy_reads(tmp_path, monkeypatch, name, header, body, newline):
    path = tmp_path / "clip.csv"
    path.write_bytes(
        (f"# a title{newline}{header}{newline}" + newline.join(body) + newline).encode()
    )
    pandas_read, numpy_read = _read_both(path, monkeypatch, units="mm")
    _same(pandas_read, numpy_read)


def test_pandas_path_is_taken_for_plain_tables_only(tmp_path, monkeypatch):
    """The pandas path is really used above the threshold (else the test above compares numpy
    with itself), and refused for a table with anything but plain numbers."""
    calls = []
    real = pd.read_csv
    monkeypatch.setattr(pd, "read_csv", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(_tabular, "PANDAS_MIN_BYTES", 0)
    path = tmp_path / "clip.csv"
    path.write_text("t,x,y\n" + "\n".join(_rows(300)) + "\n")
    read_any(path)
    assert calls == [1]
    path.write_text("t,x,y\n" + "\n".join(_rows(300)).replace("\n", "\n ", 1) + "\n")
    read_any(path)
    assert calls == [1]  # a space: numpy's reader


def test_without_pandas_the_numpy_reader_reads(tmp_path, monkeypatch):
    path = tmp_path / "clip.csv"
    path.write_text("t,x,y\n" + "\n".join(_rows(300)) + "\n")
    monkeypatch.setattr(_tabular, "PANDAS_MIN_BYTES", 0)
    with_pandas = read_any(path)
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas -> ImportError
    _same(read_any(path), with_pandas)


def test_pandas_converts_numbers_as_float_does():
    """The identity above rests on pandas (>= 3.1) rounding every number correctly, as
    ``float()`` and numpy's reader do: 200,000 random numbers of 1-25 digits with exponents up
    to the subnormals and beyond the overflow, and the classic hard cases, to the bit."""
    if tuple(int(p) for p in pd.__version__.split(".")[:2]) < (3, 1):
        pytest.skip("the project uses pandas' reader only from 3.1 on")
    import io

    rnd = random.Random(20261218)
    cells = []
    for _ in range(200_000):
        k = rnd.choice([1, 3, 6, 10, 15, 16, 17, 18, 20, 25])
        digits = "".join(rnd.choice("0123456789") for _ in range(k))
        p = rnd.randint(0, k)
        s = digits[:p] + "." + digits[p:] if p < k else digits
        if rnd.random() < 0.3:
            s += f"e{rnd.randint(-330, 310)}"
        cells.append(("-" if rnd.random() < 0.5 else "") + s)
    cells += [
        "2.2250738585072011e-308",
        "2.2250738585072012e-308",
        "4.9406564584124654e-324",
        "2.4703282292062328e-324",
        "1.7976931348623157e308",
        "1.7976931348623159e308",
        "9007199254740993",
        "1e23",
        "8.589973e9",
        "0.1",
    ]
    got = pd.read_csv(io.StringIO("\n".join(cells)), header=None, dtype=np.float64).to_numpy()[:, 0]
    want = np.array([float(c) for c in cells])
    assert np.array_equal(got, want)
