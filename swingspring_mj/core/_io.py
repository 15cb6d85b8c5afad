"""Writing and reading trajectories (``.npz``, ``.csv``) and safe output files in general.

Every file is written to a temporary name beside its target and renamed into place only when
complete, so an interrupted or failed run leaves no half-written file; an existing file is
replaced only with ``force=True``. :func:`atomic_path` is the one atomic writer of the
project; every file it writes honours the umask. A failure to write (disk full, read-only file
system, ...) becomes one :class:`SwingSpringError` naming the path and the cause, with the
temporary removed. Temporaries carry the writer's process id, so the next run into the same
output removes those of a run that was killed (:func:`remove_stale_temporaries`).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import secrets
import shutil
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._state import InitialState
from swingspring_mj.core._trajectory import Trajectory

__all__ = [
    "TRAJECTORY_EXTENSIONS",
    "atomic_output",
    "atomic_path",
    "chained_os_error",
    "check_output_path",
    "pid_alive",
    "read_trajectory",
    "remove_stale_temporaries",
    "software_versions",
    "trajectory_meta",
    "write_error",
    "write_json",
    "write_trajectory",
]

TRAJECTORY_EXTENSIONS = (".npz", ".csv")


def as_path(value: object, what: str = "file", parameter: str | None = None) -> Path:
    """``value`` as a :class:`Path` if it is a ``str`` or path-like, else an
    :class:`InputError` (``Path(None)`` or ``Path(3)`` raise a ``TypeError`` from pathlib)."""
    if not isinstance(value, (str, os.PathLike)):
        raise InputError(
            f"{what} = {value!r} (a {type(value).__name__}) is not a file name; give a str or a "
            "pathlib.Path",
            parameter=parameter,
        )
    return Path(value)


def check_output_path(
    path: str | os.PathLike,
    *,
    force: bool = False,
    extensions: tuple[str, ...] | None = None,
    parameter: str = "out",
) -> Path:
    """Validate an output path before any work is done; returns it as a :class:`Path`.

    Refuses, in this order, an empty path, an existing folder, an unknown extension, an
    existing file without ``force``, a missing parent folder and an unwritable location, each
    with the fix in the message (``parameter`` is ``parameter``, the name of the output
    (``"out"``, or ``"plot"`` for a figure beside it), or ``"force"`` for an existing file).
    """
    as_path(path, "output path", parameter)
    if not os.fspath(path).strip():  # Path("") would silently become the current folder
        raise InputError("the output path is empty; give a file name", parameter=parameter)
    path = Path(path)
    if path.is_dir():
        raise InputError(
            f"output path {str(path)!r} is a folder; give a file name", parameter=parameter
        )
    if extensions is not None and path.suffix.lower() not in extensions:
        raise InputError(
            f"output file {str(path)!r} has the extension {path.suffix or '(none)'!r}; allowed: "
            f"{', '.join(extensions)}",
            parameter=parameter,
        )
    if path.exists() and not force:
        raise InputError(
            f"output file {str(path)!r} already exists; allow overwriting it explicitly (force) "
            "or choose another name",
            parameter="force",
        )
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(
            f"cannot write {str(path)!r}: the folder {str(parent)!r} does not exist; "
            "create it first",
            parameter=parameter,
        )
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(
            f"cannot write {str(path)!r}: the folder is not writable", parameter=parameter
        )
    return path


def chained_os_error(exc: BaseException) -> OSError | None:
    """``exc`` if it is an :class:`OSError`, else the first one it was raised from or during.

    A writer that fails on a full disk sometimes fails again while handling that error (PIL's
    PNG encoder raises ``AttributeError: '_idat' object has no attribute 'fileno'`` first and
    then the ``OSError`` of the write, or the other way round), so the cause may be chained.
    """
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, OSError):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def write_error(path: str | os.PathLike, err: OSError) -> SwingSpringError:
    """The one-line error for a failed write of ``path``: the path, the cause and its errno.

    ``cannot write 'out.npz': No space left on device (errno ENOSPC)``; a file named by the
    error that is neither ``path`` nor one of its temporaries is named too.
    """
    cause = err.strerror or str(err).strip() or type(err).__name__
    cause = cause.splitlines()[0]  # one line (imageio's errors carry ffmpeg's whole command)
    code = errno.errorcode.get(err.errno, str(err.errno)) if err.errno else ""
    if err.filename is not None:
        named, target = Path(os.fsdecode(err.filename)), Path(path)
        if named != target and not _is_own_temporary(named, target):
            cause = f"{named}: {cause}"
    hint = ""
    if err.errno == errno.ENOSPC:
        hint = "; free some space or choose another folder"
    elif err.errno == errno.EROFS:
        hint = "; choose a folder on a writable file system"
    return InputError(
        f"cannot write {str(path)!r}: {cause}" + (f" (errno {code})" if code else "") + hint
    )


# ----------------------------------------------------------------------------- temporaries
_TEMP_MARK = ".part"
#: Longest file name (bytes) the temporaries are made to fit (NAME_MAX of Linux, macOS, ext4).
NAME_MAX = 255
#: Bytes a temporary's name adds to its stem: two dots, a pid of up to 10 digits, a dot,
#: 8 hex digits and the mark.
_TEMP_EXTRA = 2 + 10 + 1 + 8 + len(_TEMP_MARK)


def _temp_stem(stem: str, suffix: str) -> str:
    """``stem`` cut (at a byte) so the temporary ``.<stem>.<pid>.<token>.part<suffix>`` fits
    :data:`NAME_MAX`: a legal output name of 255 bytes must not fail on its temporary's name.
    The cut depends on the names only, so the clean-up finds the temporaries of a killed run."""
    raw = os.fsencode(stem)
    room = max(1, NAME_MAX - _TEMP_EXTRA - len(os.fsencode(suffix)))
    return stem if len(raw) <= room else os.fsdecode(raw[:room])


def sibling_name(name: str, suffix: str, *, room: int = 0) -> str:
    """``name + suffix``, the name of a file kept beside ``name`` (a lock, a folder of chunks),
    cut to fit :data:`NAME_MAX` less ``room`` bytes (for a temporary's additions): a legal
    output name of 255 bytes must not fail on its companions'. A cut name keeps its head and an
    8-digit hash of the whole name, so it depends on the name only and two long names differ."""
    import hashlib

    whole = name + suffix
    limit = NAME_MAX - room
    if len(os.fsencode(whole)) <= limit:
        return whole
    tag = "~" + hashlib.sha256(os.fsencode(name)).hexdigest()[:8]
    keep = max(1, limit - len(os.fsencode(suffix)) - len(tag))
    return os.fsdecode(os.fsencode(name)[:keep]) + tag + suffix


def pid_alive(pid: int) -> bool:
    """Whether a process with id ``pid`` exists (someone else's live process counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # somebody else's live process
        return True
    except OverflowError:  # not a pid this system can have
        return False
    return True


def remove_stale_temporaries(folder: str | os.PathLike, pattern: re.Pattern[str]) -> list[Path]:
    """Remove the entries of ``folder`` whose name matches ``pattern`` and whose process is gone.

    The one clean-up of the project's temporaries (the atomic writer's hidden ``.part`` files,
    reproduce's staging folders): each name carries the id of the process that made it (group
    ``pid`` of ``pattern``, matched against the whole name), and an entry is removed only when
    that process no longer exists - a run killed with SIGKILL could not remove it itself. The
    entries of live processes (a concurrent run) and of this process are left alone. Files
    are unlinked, folders removed with their contents; failures are ignored (the next run
    tries again). Returns the paths removed.
    """
    folder = Path(folder) if str(folder) else Path(".")
    removed: list[Path] = []
    try:
        entries = list(folder.iterdir())
    except OSError:
        return removed
    for entry in entries:
        match = pattern.fullmatch(entry.name)
        if match is None:
            continue
        pid = int(match.group("pid"))
        if pid == os.getpid() or pid_alive(pid):
            continue
        try:
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            else:
                entry.unlink()
        except OSError:
            continue
        removed.append(entry)
    return removed


def _temporary_patterns(path: Path) -> tuple[re.Pattern[str], ...]:
    """The names :func:`_reserve_temporary` gives temporaries of ``path`` (either flavour)."""
    pid_and_token = r"\.(?P<pid>\d+)\.[0-9a-f]{8}" + re.escape(_TEMP_MARK)
    name, stem = _temp_stem(path.name, ""), _temp_stem(path.stem, path.suffix)
    return (
        re.compile(r"\." + re.escape(name) + pid_and_token),
        re.compile(r"\." + re.escape(stem) + pid_and_token + re.escape(path.suffix)),
    )


def _is_own_temporary(candidate: Path, path: Path) -> bool:
    return candidate.parent == path.parent and any(
        p.fullmatch(candidate.name) for p in _temporary_patterns(path)
    )


def _reserve_temporary(path: Path, keep_suffix: bool) -> Path:
    """Create an empty, new file beside ``path`` and return its name.

    The name is hidden, unique and in the same folder, so the final ``os.replace`` is atomic:
    ``.<name>.<pid>.<random>.part``; with ``keep_suffix``, ``.<stem>.<pid>.<random>.part<ext>``
    for writers that choose the format by the extension (ffmpeg). It is created with mode
    ``0o666`` and ``O_EXCL``, so the kernel applies the umask (``tempfile.mkstemp`` would make
    it ``0600``) and no other file is ever overwritten.
    """
    folder = path.parent if str(path.parent) else Path(".")
    # temporaries of this output left by a killed run (their process gone) go first
    for pattern in _temporary_patterns(path):
        remove_stale_temporaries(folder, pattern)
    stem, suffix = (path.stem, path.suffix) if keep_suffix else (path.name, "")
    stem = _temp_stem(stem, suffix)
    while True:
        tmp = folder / f".{stem}.{os.getpid()}.{secrets.token_hex(4)}{_TEMP_MARK}{suffix}"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:  # pragma: no cover - 32 random bits collided
            continue
        except OSError as err:  # read-only file system, no space for a new file, ...
            raise write_error(path, err) from err
        os.close(fd)
        return tmp


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, keep_suffix: bool = False) -> Iterator[Path]:
    """The one atomic writer: yields a temporary file name beside ``path`` to write to.

    When the ``with`` block ends normally, the temporary file is flushed to disk (``fsync``)
    and renamed to ``path``; on any exception (``KeyboardInterrupt`` included) it is removed,
    so a reader never sees a half-written file and an existing ``path`` stays intact. The file
    honours the umask, like any file the user creates. For writers that need a file name
    (ffmpeg: ``keep_suffix=True`` ends the temporary name in the target's extension);
    :func:`atomic_output` gives an open file instead.

    Raises
    ------
    SwingSpringError
        If writing, flushing or renaming fails with an :class:`OSError` (also one chained
        beneath another exception of the writer): ``cannot write PATH: CAUSE (errno NAME)``.
    """
    path = Path(path)
    tmp = _reserve_temporary(path, keep_suffix)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        err = chained_os_error(exc) if isinstance(exc, Exception) else None
        if err is not None and not isinstance(exc, SwingSpringError):
            raise write_error(path, err) from exc
        raise


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "wb") -> Iterator[IO[Any]]:
    """An open file (``mode`` ``"wb"`` or ``"w"``) that becomes ``path`` only on success.

    See :func:`atomic_path`: a temporary name in the same folder, ``fsync``, rename; the
    temporary is removed on any exception; the file honours the umask.
    """
    with atomic_path(path) as tmp, open(tmp, mode) as fh:
        yield fh
        fh.flush()


def write_json(path: str | os.PathLike, obj: Any, **dump_options: Any) -> Path:
    """Write ``obj`` as JSON to ``path`` through :func:`atomic_output` (``json.dump`` keywords
    such as ``indent`` or ``sort_keys`` pass through); returns the path."""
    with atomic_output(path, "w") as fh:
        json.dump(obj, fh, **dump_options)
    return Path(path)


def software_versions() -> dict[str, str]:
    """Versions of the packages whose numbers a result depends on."""
    import scipy

    from swingspring_mj._version import __version__

    return {
        "swingspring_mj": __version__,
        "mujoco": mujoco_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    }


def mujoco_version() -> str:
    """``mujoco.__version__``, without importing mujoco if it is not imported yet.

    The package's ``__version__`` is its library's ``mj_versionString()``; that function is
    called in the library the package loads (the one shared library in its folder) through
    ``ctypes``, a few ms, where the import costs ~0.1 s of CPU and, with ``MUJOCO_GL`` unset, a
    Python subprocess (GLFW's version probe): a sweep's parent process needs the string only.
    Anything unexpected (no such library, or several) imports mujoco instead.
    """
    import sys

    module = sys.modules.get("mujoco")
    if module is None:
        version = _mujoco_library_version()
        if version is not None:
            return version
    from swingspring_mj.core._mujoco_gl import import_mujoco

    return import_mujoco().__version__


def _mujoco_library_version() -> str | None:
    """``mj_versionString()`` of the shared library in mujoco's package folder, or None."""
    import ctypes
    import glob
    import importlib.util

    try:
        spec = importlib.util.find_spec("mujoco")
        folders = list(spec.submodule_search_locations or []) if spec is not None else []
        libraries = [
            path
            for folder in folders
            for pattern in ("libmujoco.so.*", "libmujoco.*.dylib", "mujoco.dll")
            for path in glob.glob(os.path.join(glob.escape(folder), pattern))
        ]
        if len(libraries) != 1:
            return None
        library = ctypes.CDLL(libraries[0])
        library.mj_versionString.restype = ctypes.c_char_p
        return library.mj_versionString().decode()
    except (OSError, AttributeError, ValueError, ImportError, UnicodeDecodeError):
        return None


def trajectory_meta(traj: Trajectory) -> dict[str, Any]:
    """The JSON-serialisable description of a trajectory stored beside its arrays."""
    return {
        "engine": traj.engine,
        "params": traj.params.as_dict(),
        "derived": traj.params.derived(),
        "initial_state": {"pos": list(traj.initial_state.pos), "vel": list(traj.initial_state.vel)},
        "settings": traj.settings,
        "dt": traj.settings.get("dt"),
        "sample_dt": traj.settings.get("sample_dt"),
        "energy_kind": traj.energy_kind,
        "units": {
            "t": "s",
            "pos": "m",
            "vel": "m/s",
            "energy": "J",
            "angular_momentum": "kg m^2/s",
        },
        "versions": software_versions(),
    }


def write_trajectory(traj: Trajectory, path: str | os.PathLike, *, force: bool = False) -> Path:
    """Write ``traj`` to ``.npz`` (arrays + JSON ``meta``) or ``.csv`` (``t,x,y,z,vx,vy,vz``)."""
    path = check_output_path(path, force=force, extensions=TRAJECTORY_EXTENSIONS)
    if path.suffix.lower() == ".npz":
        arrays = {
            "t": traj.t,
            "pos": traj.pos,
            "vel": traj.vel,
            "energy": traj.energy,
            "angular_momentum": traj.angular_momentum,
            "meta": np.array(json.dumps(trajectory_meta(traj))),
        }
        if traj.envelopes is not None:
            arrays["envelopes"] = traj.envelopes
        with atomic_output(path, "wb") as fh:
            np.savez(fh, **arrays)
    else:
        table = np.column_stack([traj.t, traj.pos, traj.vel])
        with atomic_output(path, "w") as fh:
            np.savetxt(
                fh, table, delimiter=",", header="t,x,y,z,vx,vy,vz", comments="", fmt="%.17g"
            )
    return path


# ----------------------------------------------------------------------------- input files
#: Largest text table ``measure`` reads (a one-hour 1000 fps clip of four columns is ~150 MB).
MAX_TABLE_BYTES = 256 * 2**20
#: Largest ``.npz`` trajectory read (a run's samples are limited to 2 GiB by its budget).
MAX_NPZ_BYTES = 4 * 2**30
#: Largest sweep file (a TOML file of a few tables; the shipped ones are under 4 kB).
MAX_SWEEP_BYTES = 2**20

_KINDS = (
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a pipe (FIFO)"),
    (stat.S_ISSOCK, "a socket"),
)


def _size_text(n: int) -> str:
    return f"{n / 2**20:.4g} MiB" if n >= 2**20 else f"{n} bytes"


def _check_regular(st: os.stat_result, path: Path, what: str, max_bytes: int) -> None:
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{str(path)!r} is a folder: give a {what}")
    if not stat.S_ISREG(st.st_mode):
        kind = next((name for test, name in _KINDS if test(st.st_mode)), "not a regular file")
        raise InputError(
            f"{str(path)!r} is {kind}, not a regular file: give a {what} stored on disk "
            "(a device or pipe has no end to read to)"
        )
    if st.st_size > max_bytes:
        raise InputError(
            f"{str(path)!r} holds {_size_text(st.st_size)}, more than the {_size_text(max_bytes)} "
            f"a {what} may hold: give a smaller file (shorten or subsample the record)"
        )


def check_input_file(path: str | os.PathLike, what: str, max_bytes: int) -> Path:
    """``path`` as a :class:`Path` if it is an existing regular file of at most ``max_bytes``.

    Symbolic links are followed; a device (``/dev/zero``), a FIFO, a socket or a folder is
    refused before anything is opened, so nothing reads without end or waits for a writer.
    ``what`` names the file in the messages (``"trajectory file"``).

    Raises
    ------
    SwingSpringError
        For a missing file, a folder, a file that is not regular, or one over ``max_bytes``.
    """
    path = as_path(path, what)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{str(path)!r} does not exist: check the file name") from None
    except OSError as exc:
        raise InputError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    _check_regular(st, path, what, max_bytes)
    return path


def read_input_bytes(path: str | os.PathLike, what: str, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path`` (at most ``max_bytes``; see :func:`check_input_file`).

    Checked again on the open file (opened without blocking, so a FIFO put in its place after
    the first check cannot hang the read), and never more than ``max_bytes + 1`` bytes read.
    """
    path = check_input_file(path, what, max_bytes)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise InputError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as fh:
        _check_regular(os.fstat(fd), path, what, max_bytes)
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:  # it grew while being read
        raise InputError(
            f"{str(path)!r} holds more than the {_size_text(max_bytes)} a {what} may hold: "
            "give a smaller file (shorten or subsample the record)"
        )
    return data


def read_trajectory(path: str | os.PathLike) -> Trajectory:
    """Read a trajectory written by :func:`write_trajectory` as ``.npz``."""
    path = as_path(path, ".npz trajectory", "path")
    if path.suffix.lower() != ".npz":
        raise InputError(f"can only read .npz trajectories, not {str(path)!r}")
    check_input_file(path, ".npz trajectory", MAX_NPZ_BYTES)
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        return Trajectory(
            t=data["t"],
            pos=data["pos"],
            vel=data["vel"],
            energy=data["energy"],
            angular_momentum=data["angular_momentum"],
            engine=meta["engine"],
            params=SpringParams(**meta["params"]),
            initial_state=InitialState(
                tuple(meta["initial_state"]["pos"]), tuple(meta["initial_state"]["vel"])
            ),
            settings=meta["settings"],
            envelopes=data["envelopes"] if "envelopes" in data else None,
            energy_kind=meta["energy_kind"],
        )
