"""Where the chunks run: in this process, in a local process pool, or on a Dask cluster.

The task (:func:`~swingspring_mj.analysis.sweep.chunk.run_chunk`) and its inputs are the same
everywhere, so the numbers are too. Each executor yields the chunk results as they finish and
stops its workers at once when closed after an interruption.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys
import time
import uuid
from collections.abc import Iterator
from typing import Any, Protocol

from swingspring_mj.analysis.sweep.chunk import run_chunk
from swingspring_mj.analysis.sweep.lock import process_running, process_start_time
from swingspring_mj.analysis.sweep.spec import EXTRA
from swingspring_mj.core._errors import InputError, RunFailed, SwingSpringError

__all__ = ["DaskExecutor", "Executor", "import_extra", "local_executor"]


class Executor(Protocol):
    description: str

    def run(self, payloads: list[dict[str, Any]]) -> Iterator[dict[str, Any]]: ...

    def close(self, *, interrupted: bool = False) -> None: ...


def import_extra(module: str, what: str = "the sweep command"):
    """``module``, or an error that names the sweep extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError(
            f"{what} needs the optional package {module!r}, which is not installed; install the "
            f"sweep extra: pip install 'swingspring-mj[{EXTRA}]' (xarray, netCDF4, "
            "dask[distributed], tqdm)"
        ) from None


PR_SET_PDEATHSIG = 1
"""``prctl`` option (Linux): the signal a process gets when its parent dies."""

WATCHDOG_PERIOD_S = 0.5
"""How often a pool worker checks that the sweep that started it is still alive, s."""


def _die_with_parent(sweep_pid: int, sweep_started: str | None) -> None:
    """Make this worker die when the sweep process does, even by SIGKILL.

    The workers are children of the forkserver, which exits when the sweep does; Linux's
    ``PR_SET_PDEATHSIG`` then kills them at once, even inside a MuJoCo step that holds the
    GIL. A daemon thread polling the sweep's pid covers the other systems (and a forkserver
    that outlives the sweep).
    """
    import ctypes
    import signal
    import threading

    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() == 1:
        os._exit(1)  # the parent died before the signal was armed

    def watch() -> None:
        while process_running(sweep_pid, sweep_started):
            time.sleep(WATCHDOG_PERIOD_S)
        os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, name="swingspring-parent-watchdog", daemon=True).start()


def _worker_init(sweep_pid: int, sweep_started: str | None) -> None:
    import signal

    # Ctrl-C reaches the whole process group: the parent handles it and stops the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(sweep_pid, sweep_started)


class InlineExecutor:
    """Chunks one after another in this process (``workers = 1``)."""

    description = "in this process"

    def run(self, payloads: list[dict[str, Any]]) -> Iterator[dict[str, Any]]:
        for payload in payloads:
            yield run_chunk(payload)

    def close(self, *, interrupted: bool = False) -> None:
        pass


class PoolExecutor:
    """Chunks in a pool of worker processes (forkserver, the package preloaded)."""

    def __init__(self, workers: int) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        ctx = multiprocessing.get_context("forkserver")
        # everything a chunk imports, once in the forkserver rather than in every worker
        ctx.set_forkserver_preload(["swingspring_mj.analysis.sweep._preload"])
        self.pool = ProcessPoolExecutor(
            workers,
            mp_context=ctx,
            initializer=_worker_init,
            initargs=(os.getpid(), process_start_time(os.getpid())),
        )
        self.description = f"local process pool, {workers} workers"

    def run(self, payloads: list[dict[str, Any]]) -> Iterator[dict[str, Any]]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        futures = {self.pool.submit(run_chunk, p): p["chunk"] for p in payloads}
        for fut in as_completed(futures):
            try:
                yield fut.result()
            except BrokenProcessPool:
                raise RunFailed(
                    f"a worker process died while running chunk {futures[fut]} (out of memory or "
                    "killed?); the finished chunks are saved: rerun the same command to resume"
                ) from None

    def close(self, *, interrupted: bool = False) -> None:
        if interrupted:
            # stop the workers now (they ignore SIGINT); only processes this pool started
            for proc in list(getattr(self.pool, "_processes", {}).values()):
                with contextlib.suppress(Exception):
                    proc.terminate()
        self.pool.shutdown(wait=not interrupted, cancel_futures=True)


class DaskExecutor:
    """Chunks on a Dask distributed cluster: the same task, submitted by address.

    ``timeout`` bounds the *whole* connection attempt: a TCP probe of the address first (an
    unroutable host or a closed port fails there), then the Dask handshake in a helper thread
    that is abandoned at the deadline (a server that accepts and says nothing would otherwise
    hold ``distributed.Client`` for minutes).
    """

    def __init__(self, address: str, timeout: float) -> None:
        distributed = import_extra("distributed", "running on a Dask scheduler")
        deadline = time.monotonic() + timeout
        self.address = address
        self.timeout = timeout
        host_port = _tcp_host_port(address)
        if host_port is not None:
            # plain TCP: probe the port, then ask who answers (other protocols, e.g. tls://,
            # need the client's security settings: the client alone, still cut at the deadline)
            self._probe(*host_port, deadline)
            self._handshake(deadline)
        self.client, nthreads = self._connect(distributed, deadline)
        self.distributed = distributed
        self._futures: list[Any] = []
        self.description = f"Dask cluster at {address} ({nthreads} worker threads)"

    def _unreachable(self, why: str) -> SwingSpringError:
        return InputError(
            f"cannot reach the Dask scheduler at {self.address!r} within {self.timeout:g} s "
            f"({why}); check the address (e.g. tcp://host:8786) and that the scheduler is "
            "running, or run locally without a scheduler",
            parameter="scheduler",
        )

    def _probe(self, host: str, port: int, deadline: float) -> None:
        """A TCP connection to ``host:port`` within the deadline, or the error."""
        import socket

        try:
            with socket.create_connection((host, port), timeout=_left(deadline)):
                pass
        except TimeoutError:
            raise self._unreachable("no answer to a TCP connection") from None
        except OSError as exc:
            raise self._unreachable(exc.strerror or str(exc)) from None

    def _handshake(self, deadline: float) -> None:
        """Ask the server who it is (Dask's ``identity`` call), all within the deadline.

        Done before ``distributed.Client`` exists, so a server that is not a scheduler (silent,
        or speaking another protocol) is refused without a half-made client to clean up.
        """
        import asyncio
        import threading

        from distributed.comm import connect

        async def identity() -> Any:
            comm = await connect(self.address, timeout=_left(deadline))
            try:
                await comm.write({"op": "identity", "reply": True})
                return await comm.read()
            finally:
                comm.abort()

        box: dict[str, Any] = {}

        def ask() -> None:
            try:
                box["reply"] = asyncio.run(asyncio.wait_for(identity(), _left(deadline)))
            except BaseException as exc:  # handed to the caller below
                box["error"] = exc

        thread = threading.Thread(target=ask, name="swingspring-dask-probe", daemon=True)
        thread.start()
        thread.join(_left(deadline) + 0.5)
        silent = "the server accepted the connection but did not answer as a Dask scheduler"
        if thread.is_alive():
            raise self._unreachable(silent)
        error = box.get("error")
        if isinstance(error, ValueError) and "address" in str(error).lower():
            raise InputError(
                f"the scheduler address {self.address!r} is not one ({error}); give e.g. "
                "tcp://host:8786",
                parameter="scheduler",
            ) from None
        if isinstance(error, TimeoutError | asyncio.TimeoutError):
            raise self._unreachable(silent) from None
        if isinstance(error, OSError):  # refused, reset, unreachable, CommClosedError
            raise self._unreachable(error.strerror or str(error) or type(error).__name__) from None
        if error is not None:
            # e.g. a frame length read from another protocol's bytes: not a Dask server
            raise self._unreachable(
                f"it answered, but not in Dask's protocol: {type(error).__name__}: {error!s:.80}"
            ) from None
        reply = box.get("reply")
        if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
            raise self._unreachable(f"it answered, but not as a Dask scheduler: {reply!r:.80}")

    def _connect(self, distributed, deadline: float):
        """``distributed.Client`` and the cluster's thread count, cut at the deadline."""
        import threading

        box: dict[str, Any] = {}

        def connect() -> None:
            try:
                client = distributed.Client(self.address, timeout=f"{_left(deadline)}s")
                box["client"] = client
                box["nthreads"] = sum(client.nthreads().values())
            except BaseException as exc:  # handed to the caller below
                box["error"] = exc

        thread = threading.Thread(target=connect, name="swingspring-dask-connect", daemon=True)
        thread.start()
        thread.join(_left(deadline) + 0.5)
        if thread.is_alive():
            # the helper may still be waiting: close what it makes, whenever it makes it
            threading.Thread(target=_close_when_done, args=(thread, box), daemon=True).start()
            raise self._unreachable("the scheduler did not complete the connection")
        error = box.get("error")
        if error is not None:
            if "client" in box:
                with contextlib.suppress(Exception):
                    box["client"].close()
            raise self._unreachable(f"{type(error).__name__}: {error}".rstrip(": ")) from None
        return box["client"], box["nthreads"]

    def run(self, payloads: list[dict[str, Any]]) -> Iterator[dict[str, Any]]:
        tag = uuid.uuid4().hex[:8]
        self._futures = [
            self.client.submit(run_chunk, p, key=f"swingspring-chunk-{p['chunk']:05d}-{tag}")
            for p in payloads
        ]
        for fut in self.distributed.as_completed(self._futures):
            yield fut.result()
            fut.release()

    def close(self, *, interrupted: bool = False) -> None:
        if interrupted:
            with contextlib.suppress(Exception):
                self.client.cancel(self._futures)
        self.client.close()


def _left(deadline: float) -> float:
    """Seconds left until ``deadline`` (at least a little, so a call can fail by itself)."""
    return max(deadline - time.monotonic(), 0.05)


def _tcp_host_port(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of a TCP address (``tcp://host:port`` or ``host:port``); None for the
    other protocols. Raises a :class:`SwingSpringError` for an address that is not one."""
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme != "tcp":
            return None
        host, port = parse_host_port(location)
        if not 0 < port < 65536:
            raise ValueError(f"port {port} is out of range")
    except (ValueError, TypeError) as exc:
        raise InputError(
            f"the scheduler address {address!r} is not one ({exc}); give e.g. tcp://host:8786",
            parameter="scheduler",
        ) from None
    return host or "127.0.0.1", port


def _close_when_done(thread, box: dict[str, Any]) -> None:
    thread.join()
    if "client" in box:
        with contextlib.suppress(Exception):
            box["client"].close()


def local_executor(n_missing: int, workers: int | None) -> Executor:
    """A pool of ``workers`` processes (default: all cores) for more than one chunk, else the
    chunks in this process."""
    n = workers or os.cpu_count() or 1
    if n > 1 and n_missing > 1:
        return PoolExecutor(min(n, n_missing))
    return InlineExecutor()
