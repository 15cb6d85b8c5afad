"""The chunk store ``<out>.chunks/``: ``spec.json`` and one ``chunk_NNNN.json`` per finished chunk.

Each file is written atomically; ``spec.json`` holds the hash of the normalised sweep and the
software versions, so a rerun computes only the missing chunks and refuses chunks of a
different sweep or of other software.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from swingspring_mj.analysis.sweep.spec import SweepSpec
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._io import software_versions, write_json

__all__ = ["CHUNK_FORMAT", "ChunkStore"]

CHUNK_FORMAT = "swingspring-sweep-chunk/1"


def _write_json(path: Path, obj: Any) -> None:
    write_json(path, obj, sort_keys=True)


class ChunkStore:
    """``<out>.chunks/``: ``spec.json`` and one ``chunk_NNNN.json`` per finished chunk."""

    def __init__(self, out: Path, spec: SweepSpec) -> None:
        from swingspring_mj.core._io import sibling_name

        self.dir = out.with_name(sibling_name(out.name, ".chunks"))  # 255-byte outputs too
        self.spec = spec
        self.hash = spec.spec_hash
        self.width = max(4, len(str(spec.n_chunks - 1)))

    def path(self, k: int) -> Path:
        return self.dir / f"chunk_{k:0{self.width}d}.json"

    def remove(self) -> None:
        """Delete the folder and the files this store writes (nothing else)."""
        if not self.dir.exists():
            return
        for p in self.dir.iterdir():
            if p.name == "spec.json" or re.fullmatch(r"(chunk_\d+\.json|\..*\.part)", p.name):
                p.unlink()
        try:
            self.dir.rmdir()
        except OSError:
            raise InputError(
                f"the chunk folder {str(self.dir)!r} holds files this sweep did not write; "
                "remove them or choose another output file",
                parameter="out",
            ) from None

    def open(self, *, restart: bool) -> set[int]:
        """Prepare the folder; returns the chunks already done. Refuses a different sweep."""
        if restart:
            self.remove()
        spec_file = self.dir / "spec.json"
        if self.dir.exists() and spec_file.exists():
            try:
                stored = json.loads(spec_file.read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise InputError(
                    f"cannot read {str(spec_file)!r} ({exc}); restart to discard the saved chunks",
                    parameter="restart",
                ) from None
            if stored.get("spec_hash") != self.hash:
                raise InputError(
                    f"the folder {str(self.dir)!r} holds chunks of a different sweep (the sweep "
                    f"file or the chunk size changed since they were made: spec hash "
                    f"{stored.get('spec_hash', '?')[:12]} there, {self.hash[:12]} now); restart "
                    "to discard them and start again, or choose another output file",
                    parameter="restart",
                )
            if stored.get("versions") != software_versions():
                raise InputError(
                    f"the chunks in {str(self.dir)!r} were made with {stored.get('versions')}, "
                    f"this is {software_versions()}; mixing them is refused: restart or choose "
                    "another output file",
                    parameter="restart",
                )
        elif self.dir.exists() and any(self.dir.glob("chunk_*.json")):
            raise InputError(
                f"the folder {str(self.dir)!r} holds chunks without a spec.json; restart to "
                "discard them or choose another output file",
                parameter="restart",
            )
        else:
            self.dir.mkdir(exist_ok=True)
            _write_json(
                spec_file,
                {
                    "format": CHUNK_FORMAT,
                    "spec_hash": self.hash,
                    "spec": self.spec.normalised(),
                    "versions": software_versions(),
                    "source": self.spec.source,
                },
            )
        return {k for k in range(self.spec.n_chunks) if self.load(k) is not None}

    def load(self, k: int) -> dict[str, Any] | None:
        """Chunk ``k`` if saved, complete and of this sweep; else None (it is recomputed)."""
        path = self.path(k)
        if not path.exists():
            return None
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError):
            return None
        expected = len(self.spec.chunk_points(k)) * len(self.spec.engines)
        if (
            data.get("spec_hash") != self.hash
            or data.get("chunk") != k
            or len(data.get("records", [])) != expected
        ):
            return None
        return data

    def save(self, result: dict[str, Any]) -> None:
        _write_json(
            self.path(result["chunk"]),
            {"format": CHUNK_FORMAT, "spec_hash": self.hash, **result},
        )
