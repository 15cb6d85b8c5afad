"""Faults of files and GL (issue 14): full and read-only disks, killed writers, MUJOCO_GL.

A failed write is one :class:`SwingSpringError` naming the path and the cause, with no temporary
left and the file that was there before untouched; injected ``OSError`` s cover each step of
the atomic writer (create, write, fsync, rename), and a real 64 KiB tmpfs (root only; skipped
where ``mount`` is not permitted) covers the writers that fail in their own way (PIL's PNG
encoder, ffmpeg). A temporary left by a writer killed with SIGKILL is removed by the next write
of the same output. ``import_mujoco`` imports mujoco whatever ``MUJOCO_GL`` holds.
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import signal
import subprocess
import sys
import uuid
from pathlib import Path

import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj import SwingSpringError, cli
from swingspring_mj.core import _io
from swingspring_mj.core._io import (
    atomic_output,
    atomic_path,
    check_output_path,
    remove_stale_temporaries,
)

DEAD_PID = 2**22 + 12345  # above Linux's largest pid_max: never a live process

ENOSPC = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
EROFS = OSError(errno.EROFS, os.strerror(errno.EROFS))


def _existing(tmp_path: Path, name: str = "out.txt") -> Path:
    target = tmp_path / name
    target.write_text("what was there before")
    return target


def _untouched(tmp_path: Path, target: Path) -> None:
    """The old file is intact and nothing else (no temporary) is in the folder."""
    assert target.read_text() == "what was there before"
    assert sorted(os.listdir(tmp_path)) == [target.name]


# ----------------------------------------------------------------------------- injected errors
@pytest.mark.parametrize("err", [ENOSPC, EROFS], ids=["ENOSPC", "EROFS"])
def test_failed_write_is_one_clean_error(tmp_path, err):
    target = _existing(tmp_path)
    with pytest.raises(SwingSpringError) as info, atomic_output(target, "w") as fh:
        fh.write("half")
        raise err  # what the file object's write raises on a full disk
    message = str(info.value)
    assert message.startswith(f"cannot write {str(target)!r}: {err.strerror}")
    assert f"(errno {errno.errorcode[err.errno]})" in message and "\n" not in message
    _untouched(tmp_path, target)


class _FullDisk:
    """A file object whose write fails like a full disk's."""

    def __init__(self, fh):
        self._fh = fh

    def __getattr__(self, name):  # read, seek, tell, flush ... of the real file
        return getattr(self._fh, name)

    def write(self, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_failed_file_object_write(tmp_path):
    target = _existing(tmp_path, "out.npz")
    with pytest.raises(SwingSpringError, match="No space left on device"):
        with atomic_output(target, "wb") as fh:
            np.savez(_FullDisk(fh), x=np.arange(1000))
    _untouched(tmp_path, target)


@pytest.mark.parametrize(
    ("function", "err"),
    [("fsync", ENOSPC), ("replace", EROFS), ("fsync", OSError(errno.EIO, "Input/output error"))],
)
def test_fsync_and_rename_failures(tmp_path, monkeypatch, function, err):
    target = _existing(tmp_path)

    def fail(*args, **kwargs):
        raise err

    monkeypatch.setattr(_io.os, function, fail)
    with pytest.raises(SwingSpringError, match=re.escape(err.strerror)):
        with atomic_output(target, "w") as fh:
            fh.write("new")
    monkeypatch.undo()
    _untouched(tmp_path, target)


def test_no_room_for_the_temporary_itself(tmp_path, monkeypatch):
    target = _existing(tmp_path)
    real_open = os.open

    def refuse_new_files(path, flags, *args):
        if flags & os.O_CREAT:
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(_io.os, "open", refuse_new_files)
    with pytest.raises(SwingSpringError, match=r"Read-only file system \(errno EROFS\)") as info:
        with atomic_path(target):
            pass
    assert ".part" not in str(info.value)  # the user's path, not our temporary's
    monkeypatch.undo()
    _untouched(tmp_path, target)


def test_an_error_chained_on_a_failed_write_is_the_write_error(tmp_path):
    """PIL raises AttributeError ('_idat' has no 'fileno') while the OSError of the write is
    being handled, or the other way round: the cause is found in the chain."""
    target = _existing(tmp_path, "fig.png")
    with pytest.raises(SwingSpringError, match="No space left on device"):
        with atomic_output(target, "wb"):
            try:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            except OSError:
                raise AttributeError("'_idat' object has no attribute 'fileno'") from None
    _untouched(tmp_path, target)


def test_other_errors_pass_through_unchanged(tmp_path):
    target = _existing(tmp_path)
    for exc in (RuntimeError("encoder failed"), KeyboardInterrupt(), SwingSpringError("bad")):
        with pytest.raises(type(exc)) as info, atomic_output(target, "w"):
            raise exc
        assert info.value is exc
    _untouched(tmp_path, target)


def test_simulate_on_a_full_disk_is_one_line_and_keeps_the_old_file(tmp_path, monkeypatch, capsys):
    target = tmp_path / "run.npz"
    target.write_text("what was there before")

    def fail(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(_io.os, "fsync", fail)
    code = cli.main(["simulate", "--duration", "2", "--out", str(target), "--force"])
    monkeypatch.undo()
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    # the run's start line, then exactly one error line
    lines = [line for line in err.strip().splitlines() if "simulating" not in line]
    assert lines == [
        f"swingspring: error: cannot write {str(target)!r}: No space left on device "
        "(errno ENOSPC); free some space or choose another folder"
    ]
    _untouched(tmp_path, target)


def test_cli_turns_any_remaining_oserror_into_one_line(monkeypatch, capsys):
    from swingspring_mj.cli import info

    def run(args):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), "/somewhere/file.csv")

    monkeypatch.setattr(info, "run", run)
    assert cli.main(["info"]) == 2
    err = capsys.readouterr().err
    assert err == ("swingspring: error: /somewhere/file.csv: Read-only file system (errno EROFS)\n")


def test_reproduce_staging_failures(tmp_path, monkeypatch):
    from swingspring_mj.analysis import reproduce as rep

    out = tmp_path / "res"

    def no_rename(src, dst):
        raise OSError(errno.EXDEV, os.strerror(errno.EXDEV))

    with pytest.raises(SwingSpringError, match=r"cannot write .*fig01\.png.*errno EXDEV"):
        with rep.staged_output(out) as stage:
            (stage / "fig01.png").write_text("figure")
            monkeypatch.setattr(rep.os, "replace", no_rename)
    monkeypatch.undo()
    assert os.listdir(tmp_path) == []  # no staging folder, no empty output folder

    def no_folder(self, *args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(Path, "mkdir", no_folder)
    with pytest.raises(SwingSpringError, match=r"Read-only file system \(errno EROFS\)"):
        with rep.staged_output(out):
            pass
    monkeypatch.undo()
    assert os.listdir(tmp_path) == []


# ----------------------------------------------------------------------------- output names
def test_empty_and_folder_outputs_are_named_first(tmp_path):
    with pytest.raises(SwingSpringError, match="the output path is empty") as info:
        check_output_path("", extensions=(".npz",))
    assert "extension" not in str(info.value)
    with pytest.raises(SwingSpringError, match="is a folder; give a file name") as info:
        check_output_path(tmp_path, extensions=(".npz",))
    assert "extension" not in str(info.value)


@pytest.mark.parametrize("argv", [["--out", ""], ["--out", "."]])
def test_cli_empty_or_folder_out(argv, capsys):
    assert cli.main(["simulate", "--duration", "1", *argv]) == 2
    err = capsys.readouterr().err
    assert "extension" not in err and ("empty" in err or "folder" in err)


# ----------------------------------------------------------------------------- stale temporaries
def test_stale_temporaries_of_the_same_output_are_removed(tmp_path):
    target = tmp_path / "movie.mp4"
    dead_plain = tmp_path / f".movie.mp4.{DEAD_PID}.0123abcd.part"
    dead_suffixed = tmp_path / f".movie.{DEAD_PID}.89abcdef.part.mp4"
    live = tmp_path / f".movie.mp4.{os.getppid()}.0123abcd.part"  # a concurrent run
    other_output = tmp_path / f".other.mp4.{DEAD_PID}.0123abcd.part"
    not_ours = tmp_path / ".movie.mp4.notes"
    for f in (dead_plain, dead_suffixed, live, other_output, not_ours):
        f.write_bytes(b"half")
    with atomic_path(target, keep_suffix=True) as tmp:
        tmp.write_bytes(b"movie")
    assert target.read_bytes() == b"movie"
    assert not dead_plain.exists() and not dead_suffixed.exists()
    assert live.exists() and other_output.exists() and not_ours.exists()


def test_one_clean_up_for_files_and_staging_folders(tmp_path):
    from swingspring_mj.analysis.reproduce import _remove_stale_stages, _stage_name

    out = tmp_path / "res"
    dead, mine = _stage_name(out, DEAD_PID), _stage_name(out, os.getpid())
    for stage in (dead, mine):
        stage.mkdir()
        (stage / "fig01_model.png").write_bytes(b"half")
    _remove_stale_stages(out)
    assert not dead.exists() and mine.exists()
    pattern = re.compile(r"\.x\.(?P<pid>\d+)\.part")
    (tmp_path / f".x.{DEAD_PID}.part").write_bytes(b"")
    assert remove_stale_temporaries(tmp_path, pattern) == [tmp_path / f".x.{DEAD_PID}.part"]


_KILLED_WRITER = """
import sys, time
from swingspring_mj.core._io import atomic_path
with atomic_path(sys.argv[1], keep_suffix=True) as tmp:
    tmp.write_bytes(b"half a movie")
    print(tmp, flush=True)
    time.sleep(600)
"""


def test_temporary_of_a_writer_killed_with_sigkill_goes_on_the_next_run(tmp_path):
    target = tmp_path / "movie.mp4"
    proc = subprocess.Popen(
        [sys.executable, "-c", _KILLED_WRITER, str(target)], stdout=subprocess.PIPE, text=True
    )
    # an observable event, not a fixed sleep: the writer names its temporary once it exists
    tmp = Path(proc.stdout.readline().strip())
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    proc.stdout.close()
    assert tmp.exists() and f".{proc.pid}." in tmp.name  # SIGKILL cannot clean up
    with atomic_path(target, keep_suffix=True) as new:
        new.write_bytes(b"movie")
    assert sorted(os.listdir(tmp_path)) == ["movie.mp4"]


# ----------------------------------------------------------------------------- a real small disk
def _mount_tmpfs(folder: Path, options: str) -> None:
    folder.mkdir()
    if shutil.which("mount") is None:
        pytest.skip("no mount command")
    proc = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KiB tmpfs (mounting needs root; skipped otherwise), unmounted afterwards."""
    folder = tmp_path / f"disk-{uuid.uuid4().hex[:6]}"
    _mount_tmpfs(folder, "size=64k,mode=1777")
    yield folder
    subprocess.run(["umount", "-l", str(folder)], check=False)


@pytest.fixture
def read_only_disk(tmp_path):
    folder = tmp_path / f"ro-{uuid.uuid4().hex[:6]}"
    _mount_tmpfs(folder, "size=64k,ro")
    yield folder
    subprocess.run(["umount", "-l", str(folder)], check=False)


def test_trajectory_on_a_full_disk(small_disk):
    target = _existing(small_disk, "run.npz")
    traj = ss.simulate("cubic", duration=200.0)  # ~1 MB of arrays
    with pytest.raises(SwingSpringError, match=r"No space left on device \(errno ENOSPC\)"):
        ss.write_trajectory(traj, target, force=True)
    _untouched(small_disk, target)


def test_png_on_a_full_disk_is_not_an_attribute_error(small_disk):
    from matplotlib.figure import Figure

    from swingspring_mj.analysis._headless import save_figure

    target = _existing(small_disk, "fig.png")
    fig = Figure(figsize=(8, 6))
    fig.add_subplot().imshow(np.random.default_rng(1).random((400, 400)))  # incompressible
    with pytest.raises(SwingSpringError, match=r"cannot write .*fig\.png.*No space left"):
        save_figure(fig, small_disk / "fig", ("png",), dpi=150)
    _untouched(small_disk, target)


@pytest.mark.parametrize("ext", [".gif", ".mp4"])
def test_movie_on_a_full_disk(small_disk, ext):
    from swingspring_mj.analysis.movies import _video

    if ext == ".mp4":
        pytest.importorskip("imageio_ffmpeg")
    request = _video.check_movie_request(small_disk / f"m{ext}", width=160, height=90, force=False)
    noise = np.random.default_rng(2)
    with pytest.raises(SwingSpringError, match="No space left on device"):
        with _video.open_video_writer(request, 10.0) as sink:
            for _ in range(200):  # ffmpeg used to exit 1 here and leave a truncated movie
                sink.write(noise.integers(0, 256, (90, 160, 3), dtype=np.uint8))
    assert os.listdir(small_disk) == []


def test_read_only_disk(read_only_disk, capsys):
    target = read_only_disk / "run.npz"
    with pytest.raises(SwingSpringError, match="not writable"):
        check_output_path(target)
    with pytest.raises(SwingSpringError, match=r"Read-only file system \(errno EROFS\)"):
        with atomic_path(target):
            pass
    code = cli.main(["simulate", "--duration", "1", "--out", str(target)])
    assert code == 2 and "Traceback" not in capsys.readouterr().err
    assert os.listdir(read_only_disk) == []


# ----------------------------------------------------------------------------- MUJOCO_GL
def test_refused_backends_mirror_mujoco():
    from swingspring_mj.core._mujoco_gl import refused_backend

    for value in ("", "egl", " EGL ", "osmesa", "glfw", "disable", "0", "true"):
        assert refused_backend(value) is None, value
    for value in ("nonsense", "egl2", "vulkan"):
        assert refused_backend(value) == value.strip().lower()


_IMPORT_CHECK = """
import os, sys
from swingspring_mj.core._mujoco_gl import import_mujoco, prepare_mujoco_import
before = dict(os.environ)
assert prepare_mujoco_import() is (sys.argv[1] == "nonsense")  # imports only when needed
assert dict(os.environ) == before  # the user's value is back, for a renderer to report
mujoco = import_mujoco()
assert os.environ["MUJOCO_GL"] == sys.argv[1]  # (mujoco's EGL module sets PYOPENGL_PLATFORM)
m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
assert import_mujoco() is mujoco
print("imported", mujoco.__version__)
"""

_UNASKED_IMPORT = """
import os
from swingspring_mj.core._mujoco_gl import import_mujoco
try:
    import_mujoco()
except RuntimeError as err:
    assert os.environ["MUJOCO_GL"] == "nonsense"
    print(err)
"""


@pytest.mark.parametrize("value", ["nonsense", "egl"])
def test_import_mujoco_whatever_mujoco_gl_holds(value):
    env = {**os.environ, "MUJOCO_GL": value}
    plain = subprocess.run(
        [sys.executable, "-c", "import mujoco"], env=env, capture_output=True, text=True
    )
    if value == "nonsense":  # the reason for the helper: mujoco itself refuses the value
        assert "invalid value for environment variable MUJOCO_GL" in plain.stderr
    proc = subprocess.run(
        [sys.executable, "-c", _IMPORT_CHECK, value], env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("imported")


def test_import_mujoco_changes_no_environment_unless_asked():
    """Without prepare_mujoco_import (a program's own choice), nothing edits os.environ: a
    refused MUJOCO_GL is one clear error naming the value, the accepted ones and the fixes."""
    env = {**os.environ, "MUJOCO_GL": "nonsense"}
    proc = subprocess.run(
        [sys.executable, "-c", _UNASKED_IMPORT], env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    message = proc.stdout.strip()
    assert message.startswith("MUJOCO_GL='nonsense' is not a rendering backend MuJoCo knows")
    assert "egl" in message and "unset it" in message and "prepare_mujoco_import()" in message


@pytest.fixture
def fresh_probe(monkeypatch):
    """configure_headless with fake probes, leaving this process's GL setup as it was."""
    from swingspring_mj.analysis import _headless

    monkeypatch.setattr(_headless, "_STATUS", None)
    monkeypatch.delenv(_headless._INHERITED, raising=False)
    monkeypatch.setenv("MUJOCO_GL", "")
    monkeypatch.setenv("PYOPENGL_PLATFORM", "")
    monkeypatch.setattr(_headless, "_activate", lambda backend: None)
    probed: list[str] = []

    def use(outcomes: dict[str, str]):
        def probe(backend):
            probed.append(backend)
            return outcomes[backend]

        monkeypatch.setattr(_headless, "_probe", probe)
        return probed

    return _headless, use


def test_osmesa_without_libosmesa_falls_back_to_egl(fresh_probe, monkeypatch):
    headless, use = fresh_probe
    probed = use({"osmesa": "AttributeError: 'NoneType' has no 'glGetError'", "egl": "ok"})
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    status = headless.configure_headless(force_probe=True)
    assert status.backend == "egl" and probed == ["osmesa", "egl"]
    assert "the MUJOCO_GL='osmesa' that was set did not work" in status.message
    assert "set MUJOCO_GL=egl (works here)" in status.message


def test_an_unknown_backend_is_named_not_probed(fresh_probe, monkeypatch):
    headless, use = fresh_probe
    probed = use({"egl": "ok", "osmesa": "ok"})
    monkeypatch.setenv("MUJOCO_GL", "nonsense")
    status = headless.configure_headless(force_probe=True)
    assert probed == ["egl"] and status.backend == "egl"
    assert "MUJOCO_GL='nonsense' is not a rendering backend MuJoCo knows" in status.message
    assert "egl" in status.message and "osmesa" in status.message and "unset it" in status.message


def test_a_cause_of_many_lines_becomes_one():
    from swingspring_mj.core._io import write_error

    err = OSError("[Errno 32] Broken pipe\n\nFFMPEG COMMAND:\nffmpeg -y ...")
    assert str(write_error("m.mp4", err)) == "cannot write 'm.mp4': [Errno 32] Broken pipe"


def test_commands_that_draw_nothing_ignore_an_invalid_mujoco_gl(tmp_path):
    """``import mujoco`` refuses an unknown MUJOCO_GL; simulate must not care (no GL needed)."""
    import os
    import subprocess
    import sys

    out = tmp_path / "run.npz"
    res = subprocess.run(
        [sys.executable, "-m", "swingspring_mj", "simulate", "--duration", "5", "--out", str(out)],
        capture_output=True,
        text=True,
        env={**os.environ, "MUJOCO_GL": "nonsense"},
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr and out.is_file()


def test_the_companions_of_a_255_byte_sweep_output_fit(tmp_path):
    # issue 20.7: a legal 255-byte output name was refused for its lock's, chunks' or CSV's name
    from swingspring_mj.analysis.sweep.lock import OutputLock, lock_path_for
    from swingspring_mj.analysis.sweep.results import csv_path_for
    from swingspring_mj.core._io import NAME_MAX, sibling_name

    out = tmp_path / ("s" * 252 + ".nc")
    for path in (
        lock_path_for(out),
        csv_path_for(out),
        out.with_name(sibling_name(out.name, ".x")),
    ):
        assert len(path.name.encode()) <= NAME_MAX
    assert csv_path_for(out).suffix == ".csv" and lock_path_for(out).suffix == ".lock"
    assert csv_path_for(tmp_path / "short.nc").name == "short.csv"  # short names unchanged
    assert lock_path_for(tmp_path / "short.nc").name == "short.nc.lock"
    # two long names that share their head get different companions
    other = tmp_path / ("s" * 251 + "t.nc")
    assert csv_path_for(other) != csv_path_for(out) and lock_path_for(other) != lock_path_for(out)
    lock = OutputLock(out)
    lock.acquire()  # its temporary fits too
    assert lock.path.exists()
    lock.release()
