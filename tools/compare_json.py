"""Compare two JSON result files key by key (exact equality), ignoring wall timings and
version strings: ``python tools/compare_json.py BEFORE.json AFTER.json`` (exit 1 on a change)."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from typing import Any

IGNORED = ("timings_s", "versions", "version", "wall", "elapsed", "seconds_wall", "cpu_s")


def flat(obj: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``(dotted.key[i], leaf)`` of every leaf of ``obj``."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from flat(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from flat(v, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def main(before: str, after: str) -> int:
    with open(before) as f:
        a = dict(flat(json.load(f)))
    with open(after) as f:
        b = dict(flat(json.load(f)))

    def kept(k: str) -> bool:
        return not any(s in k for s in IGNORED)

    changed = [k for k in a if k in b and a[k] != b[k] and kept(k)]
    missing = [k for k in a if k not in b and kept(k)]
    added = [k for k in b if k not in a and kept(k)]
    print(
        f"{sum(map(kept, a))} keys compared; changed {len(changed)}, missing {len(missing)}, "
        f"added {len(added)}"
    )
    for k in changed[:30]:
        print("  changed", k, a[k], "->", b[k])
    for k in missing[:30]:
        print("  missing", k)
    for k in added[:30]:
        print("  added", k)
    return 1 if changed or missing or added else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
