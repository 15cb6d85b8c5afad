"""Write the performance table of ``docs/performance.md`` from measured figures, never by hand.

    python benchmarks/perf_table.py FILE.json [--docs docs/performance.md] [--readme]

``FILE.json`` is what ``benchmarks/run_all.py --json`` wrote (its ``floors`` entry) or what
``benchmarks/bench_floors.py --json`` wrote. The table (each path of issue 24, the project
against its floor measured in the same run, and the ratio) replaces the lines between
``<!-- floors:begin -->`` and ``<!-- floors:end -->`` in the docs page (added at its end when
absent). A row the figures do not hold (a run of ``bench_floors.py --only ...``) keeps its line
from the page, marked ``*`` as a figure of an earlier run (``--fresh`` drops such rows).
``--readme`` prints the README's short table instead of writing anything.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

BEGIN, END = "<!-- floors:begin -->", "<!-- floors:end -->"

#: (key in the figures, the path's name in the table, unit of its times)
ROWS = [
    ("point_mass_step", "point-mass RK4 step (`simulate`)", "us"),
    ("read_csv", "`read_any` tracked CSV", "s"),
    ("measure", "`measure` (windowed fits)", "s"),
    ("read_csv_z", "`read_any` tracked CSV with z", "s"),
    ("measure_z", "`measure` with z (windowed fits, bounce)", "s"),
    ("closed_form_command", "`precession --engine closed-form` (wall, start-up included)", "s"),
    ("sweep", "sweep `sweeps/tuning.toml --workers 1` (one process: every cost)", "s"),
    ("sweep_pool", "sweep `sweeps/tuning.toml --workers 2` (CPU of the process tree)", "s"),
]


def _load(path: Path) -> dict:
    data = json.loads(path.read_text())
    if "benchmarks" in data:  # run_all.py's file
        entry = data["benchmarks"].get("floors", {})
        if entry.get("status") != "ok":
            raise SystemExit(f"{path}: the floors benchmark did not run ({entry.get('status')})")
        return entry["figures"]
    return data


def _time(value: float, unit: str) -> str:
    return f"{1e6 * value:.2f} us" if unit == "us" else f"{value:.3g} s"


def _note(key: str, e: dict) -> str:
    key = key.removesuffix("_z")  # the same figures, of a table with a z column
    if key == "read_csv":
        return f"{e['rows']:,} rows; target within {e['target_ratio']:g}x"
    if key == "measure":
        return (
            f"{e['samples']:,} samples, {e['us_per_sample']:.2f} us per sample, peak "
            f"{e['peak_mb_above_data']:.0f} MB above the data"
        )
    if key == "closed_form_command":
        return f"target {e['target_s']:g} s"
    if key in ("sweep", "sweep_pool"):
        return (
            f"{e['points']} points of {e.get('point_duration_s', math.nan):g} s, overhead "
            f"{e['overhead_percent']:+.1f} % (target < {e['target_percent']:g} %)"
            + (
                f"; {e['outside_chunks_s']:.2f} s CPU outside the chunks"
                if "outside_chunks_s" in e
                else ""
            )
            + (
                f"; against the same simulations run two at a time ({e['pool_floor_s']:.1f} s): "
                f"{e['overhead_vs_pool_floor_percent']:+.1f} %"
                if "pool_floor_s" in e
                else ""
            )
            + (
                f"; against its own simulations' CPU in the same run "
                f"({e['simulations_in_run_s']:.1f} s): {e['overhead_in_run_percent']:+.1f} %"
                if "simulations_in_run_s" in e
                else ""
            )
        )
    if key == "point_mass_step":
        return f"{e.get('duration_s', math.nan):g} s runs"
    return ""


def rows(fig: dict) -> list[tuple[str, str, str, str, str]]:
    """``(path, project, floor, ratio, note)`` of every figure, coil ones included."""
    out = []
    known = {k for k, _, _ in ROWS} | {"machine", "measure_command", "measure_command_z"}
    entries = [(k, name, unit) for k, name, unit in ROWS if k in fig]
    entries += [(k, k, "s") for k in fig if k not in known]
    for key, name, unit in entries:
        e = fig[key]
        if "ratio" not in e:
            out.append((name, "-", "-", "-", e.get("status", "not measured")))
            continue
        out.append(
            (
                name,
                _time(e["project_s"], unit),
                f"{_time(e['floor_s'], unit)} ({e['floor']})",
                f"{e['ratio']:.2f}x",
                _note(key, e),
            )
        )
    for key, with_z in (("measure_command", ""), ("measure_command_z", " with z")):
        cmd = fig.get(key)
        if not (cmd and "wall_s" in cmd):
            continue
        out.append(
            (
                f"`swingspring measure` of a tracked CSV{with_z} (end to end)",
                f"{cmd['cpu_s']:.2f} s CPU, {cmd['wall_s']:.2f} s wall",
                f"target {cmd['target_s']:g} s",
                "-",
                f"{cmd['rows']:,} rows; peak RSS {cmd['peak_rss_mb']:.0f} MB (target "
                f"{cmd['target_mb']:g} MB)",
            )
        )
    return out


#: The mark of a row kept from an earlier run.
EARLIER = " *"


def _row_name(line: str) -> str:
    """The path's name (the first cell) of a table line, without the mark of an earlier run."""
    name = line.strip().strip("|").split("|")[0].strip()
    return name[: -len(EARLIER.strip())].rstrip() if name.endswith(EARLIER.strip()) else name


def earlier_rows(text: str) -> list[str]:
    """The rows of the table between the markers of ``text`` (none when it has no table)."""
    if BEGIN not in text or END not in text:
        return []
    body = text.split(BEGIN, 1)[1].split(END, 1)[0]
    lines = [ln for ln in body.splitlines() if ln.startswith("| ")]
    return [ln for ln in lines if not ln.startswith(("| path |", "| --- |"))]


def table(fig: dict, earlier: list[str] | None = None) -> str:
    """The table of ``fig``; the ``earlier`` rows (table lines) it has no figures for are kept
    in their place, marked :data:`EARLIER` (those without a figure are dropped)."""
    m = fig.get("machine", {})
    new = {r[0]: f"| {' | '.join(r)} |" for r in rows(fig)}
    body, kept = [], False
    for line in earlier or []:
        name = _row_name(line)
        if name in new:
            body.append(new.pop(name))
        elif line.split("|")[2].strip() == "-":
            continue  # an earlier row without figures ("not measured") holds nothing to keep
        else:
            first = line.split("|")[1].strip()
            marked = first != name  # already kept once
            body.append(line if marked else line.replace(f"| {name} |", f"| {name}{EARLIER} |", 1))
            kept = True
    body += list(new.values())
    lines = [
        BEGIN,
        "",
        f"Written by `benchmarks/perf_table.py` from `benchmarks/bench_floors.py`"
        f"{' --quick' if m.get('quick') else ''} ({m.get('date', '?')}, {m.get('cores', '?')} "
        f"cores, load average {m.get('load_average', math.nan):.1f} at the end): each path "
        "and its floor timed side by side in one run (CPU time unless marked), best of a few"
        + ("; rows marked * are figures of an earlier run." if kept else "."),
        "",
        "| path | project | floor | ratio | note |",
        "| --- | --- | --- | --- | --- |",
        *body,
        "",
        END,
    ]
    return "\n".join(lines)


def readme_table(fig: dict) -> str:
    lines = ["| path | against its floor |", "| --- | --- |"]
    for name, project, _floor, ratio, note in rows(fig):
        lines.append(f"| {name} | {project}" + (f", {ratio}" if ratio != "-" else "") + " |")
        del note
    return "\n".join(lines)


def write_docs(page: Path, fig: dict, fresh: bool = False) -> None:
    text = page.read_text()
    new = table(fig, None if fresh else earlier_rows(text))
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        text = head + new + tail
    else:
        text = text.rstrip("\n") + "\n\n## Every path against its floor\n\n" + new + "\n"
    page.write_text(text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("figures", type=Path, help="run_all.py or bench_floors.py JSON")
    ap.add_argument(
        "--docs", type=Path, default=Path(__file__).parent.parent / "docs/performance.md"
    )
    ap.add_argument("--readme", action="store_true", help="print the README's short table")
    ap.add_argument(
        "--fresh", action="store_true", help="drop the page's rows the figures do not hold"
    )
    args = ap.parse_args(argv)
    fig = _load(args.figures)
    if args.readme:
        print(readme_table(fig))
        return 0
    write_docs(args.docs, fig, fresh=args.fresh)
    print(f"wrote the table of {args.docs}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
