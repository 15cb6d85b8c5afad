"""A lock file beside a sweep's output, so two sweeps never write the same result at once.

``<out>.lock`` holds the holder's process id, host and process start time (JSON). It is made
complete under a temporary name and then hard-linked into place, which fails if the lock
exists (atomic like ``O_EXCL``, and a reader never sees a half-written lock). A lock whose
holder is gone (same host, and no process with that id, or one started at another time: the id
was reused) is stale - left by a killed run - and is taken over, so a resume is not blocked.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
from pathlib import Path
from typing import Any

from swingspring_mj.core._errors import InputError

__all__ = ["OutputLock", "lock_path_for", "process_running", "process_start_time"]

#: Bytes the lock's temporary adds to its name: a dot, a dot, a pid of up to 10 digits, ".tmp".
_TMP_EXTRA = 2 + 10 + 4


def lock_path_for(out: Path) -> Path:
    """``<out>.lock``: the lock file of the output ``out`` (cut, with a hash of the name, where
    that and its temporary would exceed 255 bytes: :func:`swingspring_mj.core._io.sibling_name`).
    """
    from swingspring_mj.core._io import sibling_name

    return out.with_name(sibling_name(out.name, ".lock", room=_TMP_EXTRA))


def process_start_time(pid: int) -> str | None:
    """The start time of process ``pid`` (clock ticks since boot, Linux ``/proc``), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    # the command name (field 2) may hold spaces; the fields after it are space-separated
    fields = stat.rsplit(")", 1)[-1].split()
    return fields[19] if len(fields) > 19 else None


def process_running(pid: int, started: str | None) -> bool:
    """Whether process ``pid`` runs on this host (not a zombie) and, when ``started`` is
    given and can be checked, is the one that started then (not a reused id)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[-1].split()
    except OSError:
        fields = []
    if len(fields) > 19:
        return fields[0] not in ("Z", "X") and (started is None or fields[19] == started)
    try:
        os.kill(pid, 0)  # no /proc (not Linux): existence only
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process: it exists
    except (OverflowError, ValueError, OSError):
        return False
    return True


class OutputLock:
    """The lock of one output file; :meth:`acquire` it, :meth:`release` it (or ``with``)."""

    def __init__(self, out: Path) -> None:
        self.path = lock_path_for(out)
        self.held = False

    def _holder(self) -> dict[str, Any] | None:
        try:
            data = json.loads(self.path.read_text())
        except FileNotFoundError:
            return None
        except (OSError, ValueError):
            return {}
        return data if isinstance(data, dict) else {}

    def _create(self) -> bool:
        """Make the lock; False if it exists."""
        me = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": process_start_time(os.getpid()),
            "created": time.time(),
        }
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")  # fits: _TMP_EXTRA
        try:
            tmp.write_text(json.dumps(me))
            try:
                os.link(tmp, self.path)
            except FileExistsError:
                return False
            except OSError:
                # no hard links here (some network or FAT file systems): exclusive create
                try:
                    fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
                except FileExistsError:
                    return False
                with os.fdopen(fd, "w") as fh:
                    fh.write(json.dumps(me))
            return True
        except OSError as exc:
            raise InputError(
                f"cannot create the lock file {str(self.path)!r}: {exc.strerror or exc}",
                parameter="out",
            ) from None
        finally:
            with contextlib.suppress(OSError):
                tmp.unlink()

    def acquire(self) -> None:
        """Take the lock, or take over a stale one; refuse while another sweep holds it.

        Raises
        ------
        SwingSpringError
            Another sweep (pid and host named) is writing the same output.
        """
        host = socket.gethostname()
        for _ in range(5):
            if self._create():
                self.held = True
                return
            holder = self._holder()
            if holder is None:
                continue  # released meanwhile: try again
            pid = holder.get("pid")
            if holder and holder.get("host") == host and isinstance(pid, int):
                if process_running(pid, holder.get("started")):
                    raise InputError(
                        f"another sweep (process {pid} on {host}) is writing this output: "
                        f"{str(self.path)!r} is its lock; wait for it to finish, or choose "
                        "another output file",
                        parameter="out",
                    )
            elif holder:
                raise InputError(
                    f"another sweep (process {pid} on {holder.get('host')!r}) holds the lock "
                    f"{str(self.path)!r}; it cannot be checked from this host: if that run "
                    "is gone, remove the lock file",
                    parameter="out",
                )
            elif time.time() - self._mtime() < 10.0:
                # unreadable and fresh: being written by a sweep without hard links; wait
                time.sleep(0.2)
                continue
            # stale: its holder is gone (killed); take it over
            self._discard_stale(holder)
        raise InputError(
            f"cannot take the lock {str(self.path)!r}: other sweeps keep taking it",
            parameter="out",
        )

    def _discard_stale(self, stale: dict[str, Any]) -> None:
        """Remove the stale lock ``stale``, not one another sweep made since it was read.

        The lock is renamed away first (only one process can move a given file); if what was
        moved is not the stale lock - another sweep took it over meanwhile - it is put back.
        """
        moved = self.path.with_name(f".{self.path.name}.{os.getpid()}.stale")
        try:
            os.rename(self.path, moved)
        except FileNotFoundError:
            return
        try:
            if json.loads(moved.read_text()) != stale:
                with contextlib.suppress(OSError):
                    os.link(moved, self.path)
        except (OSError, ValueError):
            pass
        finally:
            with contextlib.suppress(OSError):
                moved.unlink()

    def _mtime(self) -> float:
        try:
            return self.path.stat().st_mtime
        except OSError:
            return 0.0

    def release(self) -> None:
        """Remove the lock if this process holds it."""
        if not self.held:
            return
        self.held = False
        holder = self._holder()
        if holder and holder.get("pid") == os.getpid():
            with contextlib.suppress(OSError):
                self.path.unlink()

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()
