"""The Dask side of a build: a scheduler given by address checked (:func:`check_scheduler`),
a local cluster or a client started with the stop signals held off the workers."""

from __future__ import annotations

import asyncio
import logging
import signal
import socket
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import ExitStack, contextmanager
from typing import Any

from ballistic.errors import LibraryError

#: how long a build waits for a Dask scheduler given by address to accept the connection
#: and answer Dask's handshake, both together [s] (a scheduler answers in milliseconds, on
#: another continent in well under a second)
SCHEDULER_TIMEOUT_S = 2.0
#: how long the client then takes to start on a scheduler that answered [s]
CLIENT_TIMEOUT_S = 30.0
#: protocols of a scheduler address (all over TCP)
_SCHEDULER_PROTOCOLS = ("tcp", "tls", "ws", "wss")


def check_scheduler(address: str) -> None:
    """Refuse a Dask scheduler address (``tcp://host:port``, or ``host:port``) that is
    malformed, where nothing listens, or where what listens does not answer Dask's handshake
    within :data:`SCHEDULER_TIMEOUT_S` in all (Dask's own connect retries a refused
    connection for 30 s, and waits for a silent peer's answer without a limit).

    Raises:
        LibraryError: saying which.
    """
    from distributed.comm import connect
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.security import Security

    usage = "write tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786"
    try:
        protocol, location = parse_address(address)
        if protocol not in _SCHEDULER_PROTOCOLS:
            raise ValueError(f"protocol {protocol!r} is not one of {list(_SCHEDULER_PROTOCOLS)}")
        host, port = parse_host_port(location)
        if not host or not 0 < int(port) < 65536:
            raise ValueError(f"no host, or port {port} outside 1..65535")
    except (ValueError, TypeError) as exc:
        raise LibraryError(f"scheduler address {address!r}: {exc}; {usage}") from None
    deadline = time.monotonic() + SCHEDULER_TIMEOUT_S
    try:
        socket.create_connection((host, int(port)), timeout=SCHEDULER_TIMEOUT_S).close()
    except OSError as exc:
        raise LibraryError(
            f"no Dask scheduler reachable at {address} within {SCHEDULER_TIMEOUT_S:g} s "
            f"({exc.strerror or type(exc).__name__}); start one (`dask scheduler`) or leave "
            "out --scheduler for a local cluster"
        ) from None
    left = max(deadline - time.monotonic(), 0.1)
    # the client's connection arguments: a tls:// scheduler's certificates from Dask's config
    connection_args = Security().get_connection_args("client")

    async def handshake() -> None:
        comm = await connect(address, timeout=left, **connection_args)
        await comm.close()

    async def bounded() -> None:
        await asyncio.wait_for(handshake(), left)

    # in a thread of its own: the caller may be running an event loop (a notebook)
    with ThreadPoolExecutor(1) as pool:
        try:
            pool.submit(asyncio.run, bounded()).result()
        # anything: what a peer that is not Dask makes Dask raise is not documented (an
        # OSError, a MemoryError for a garbage message length, ...)
        except Exception as exc:  # noqa: BLE001
            what = (
                f"it accepts connections but gives no answer within {SCHEDULER_TIMEOUT_S:g} s"
                if isinstance(exc, TimeoutError)
                else f"what listens there does not speak Dask's protocol ({type(exc).__name__})"
            )
            raise LibraryError(
                f"{address} is not a Dask scheduler: {what}; check the address and port"
            ) from None


def _connect(address: str) -> Any:
    """A Dask client of the scheduler at ``address``, which answered
    :func:`check_scheduler`.

    Raises:
        LibraryError: the client cannot start there.
    """
    from distributed import Client

    try:
        return Client(address, timeout=CLIENT_TIMEOUT_S)
    except Exception as exc:  # noqa: BLE001  (as in check_scheduler)
        raise LibraryError(
            f"a Dask client does not start on the scheduler at {address} within "
            f"{CLIENT_TIMEOUT_S:g} s ({type(exc).__name__}: {exc}); check the scheduler"
        ) from None


def _local_cluster(workers: int) -> Any:
    """A ``LocalCluster`` of ``workers`` processes, one thread each (started inside
    :func:`_stop_signals_held`: its workers never take a Ctrl-C). The scheduler's
    HTTP server (health checks) listens on a free port: on its default, 8787, it warns when
    another build or cluster has it."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        silence_logs=logging.CRITICAL,  # (a closing cluster logs heartbeat errors)
    )


@contextmanager
def _stop_signals_held() -> Iterator[None]:
    """Hold off SIGINT and SIGTERM while a cluster and its client start, and start the
    workers ignoring SIGINT; a signal that came meanwhile is taken when the hold ends (a
    KeyboardInterrupt there, with the cluster whole and closed on the way out).

    A Ctrl-C at a terminal reaches the whole process group: workers that took it would die
    printing tracebacks, while the client stops them anyway. A spawned process (Dask's way
    of starting workers) keeps an ignored signal ignored, so SIGINT is ignored while the
    workers start, and blocked in this thread's mask, which the threads started meanwhile
    inherit: Linux keeps a blocked signal pending even while it is ignored, and this thread
    takes it, with its old handler, when the hold ends. (A thread that a numerical library
    started before, which does not block it, may take it instead, and then it is dropped:
    a second Ctrl-C stops the build.) A worker that a nanny starts again later is born
    taking SIGINT: :func:`_ignoring_sigint` makes it ignore it. SIGTERM's handler only notes
    it meanwhile, in whatever thread it lands, and it is raised again once the old handler
    is back. Only in the main thread (signals are handled there alone).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    old_term = signal.signal(signal.SIGTERM, lambda signum, frame: noted.append(signum))
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    old_int = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)  # a Ctrl-C meanwhile: here
        if noted:
            signal.raise_signal(signal.SIGTERM)


def _ignoring_sigint() -> Any:
    """A worker plugin: the worker ignores SIGINT (:func:`_stop_signals_held`)."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class IgnoreSigint(WorkerPlugin):
        name = "rotto-ignore-sigint"

        def setup(self, worker: Any) -> None:
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreSigint()


def _start_client(closing: ExitStack, scheduler: str | None, workers: int) -> Any:
    """A Dask client of the scheduler at ``scheduler`` (:func:`_connect`), or of a
    ``LocalCluster`` of ``workers`` processes that ignore SIGINT, started with the stop
    signals held (:func:`_stop_signals_held`); ``closing`` closes them on the way out."""
    from distributed import Client

    with _stop_signals_held():
        if scheduler:
            client = closing.enter_context(_connect(scheduler))
        else:
            cluster = closing.enter_context(_local_cluster(workers))
            client = closing.enter_context(Client(cluster))
            client.register_plugin(_ignoring_sigint())
    return client
