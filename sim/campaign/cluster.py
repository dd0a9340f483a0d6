"""Where tasks run: a LocalCluster on loopback, or an existing Dask scheduler (optionally over TLS).

**Security.** A Dask scheduler unpickles and runs whatever task it is sent, and so does every worker. The local
cluster therefore binds scheduler, nannies, workers and their HTTP endpoints (the dashboard among them, on a free port
with ``--dashboard``) to 127.0.0.1 only, never to all interfaces. A remote cluster should be reached over TLS
(``--tls-ca-file``, ``--tls-cert``, ``--tls-key``: :class:`distributed.security.Security` with encryption
required), or through an SSH tunnel.

**Shutdown, in order.** The client first, then every worker process, each given :data:`WORKER_EXIT_TIMEOUT` to
exit, and the scheduler last. Left to ``LocalCluster.close`` a worker gets distributed's 4 s, which a process that
loaded exudyn and the FMU does not always make on a loaded machine: it was killed with a warning, or outlived the
scheduler and logged a heartbeat ERROR with a ``CommClosedError`` traceback after the campaign's last row. On
Ctrl-C or a failed campaign the workers do not wait for the flights still in their threads (they are cancelled;
nothing of them would be kept).

**A lost scheduler** (``--scheduler`` mode: the process died, the network went) is :class:`SchedulerLost`,
naming the address and what to do; distributed's own reconnection log of the same event is muted, since the
campaign reports it.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import signal
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

LOOPBACK = "127.0.0.1"
log = logging.getLogger("sim.campaign")
WORKER_EXIT_TIMEOUT = 60.0
"""s a local worker process gets to exit once asked (module docstring, "Shutdown, in order")."""


class SchedulerLost(RuntimeError):
    """The client lost its scheduler mid-campaign; ``done`` of ``total`` runs were stored before."""

    def __init__(self, address: str, done: int, total: int) -> None:
        super().__init__(
            f"lost the Dask scheduler at {address} after {done} of {total} runs; the {done} finished runs are "
            'stored. Start a scheduler and its workers again (docs/campaigns.md, "A real cluster") and run the same '
            "command with --scheduler set to its address: it flies only the runs still missing"
        )
        self.address = address
        self.done = done
        self.total = total


@dataclass(frozen=True)
class ClusterOptions:
    workers: int | None = None
    """Local worker processes (one thread each); None = one per core."""
    scheduler: str | None = None
    dashboard: bool = False
    tls_ca_file: Path | None = None
    tls_cert: Path | None = None
    tls_key: Path | None = None

    def check(self) -> None:
        tls = [self.tls_ca_file, self.tls_cert, self.tls_key]
        if any(tls) and not all(tls):
            raise ValueError(
                "TLS needs all three of --tls-ca-file, --tls-cert and --tls-key"
            )
        if any(tls) and self.scheduler is None:
            raise ValueError(
                "--tls-* options apply to --scheduler (the local cluster is on loopback only)"
            )
        for p in tls:
            if p is not None and not p.is_file():
                raise ValueError(f"TLS file {p} not found")
        if self.workers is not None and self.scheduler is not None:
            raise ValueError(
                "give --workers (a local cluster) or --scheduler (an existing one), not both"
            )
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"--workers must be ≥ 1, got {self.workers}")

    def security(self):  # type: ignore[no-untyped-def]
        if self.tls_ca_file is None:
            return None
        from distributed.security import Security

        return Security(
            tls_ca_file=str(self.tls_ca_file),
            tls_client_cert=str(self.tls_cert),
            tls_client_key=str(self.tls_key),
            require_encryption=True,
        )


def local_cluster(n_workers: int | None = None, dashboard: bool = False):  # type: ignore[no-untyped-def]
    """One single-threaded worker process per core (or ``n_workers``), everything on 127.0.0.1."""
    from distributed import LocalCluster

    n = n_workers or os.cpu_count() or 1
    # Ctrl-C in a terminal reaches the whole process group: worker processes started while SIGINT is ignored
    # inherit that, so only the client sees it and stops the campaign in order (cancel, keep rows, close).
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        return LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host=LOOPBACK,
            scheduler_port=0,
            dashboard_address=f"{LOOPBACK}:0" if dashboard else None,
            # without the dashboard the scheduler still serves /health on HTTP: on a free port, not on 8787 (a
            # second campaign on the machine then warned that the port was taken)
            scheduler_kwargs={}
            if dashboard
            else {"dashboard_address": f"{LOOPBACK}:0"},
            silence_logs=40,  # ERROR: a killed worker is reported by the campaign, not by a page of tracebacks
        )
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def connect(opts: ClusterOptions) -> Iterator[object]:
    """A connected :class:`distributed.Client` (its cluster closed on exit when we started it)."""
    from distributed import Client

    if opts.scheduler is not None:
        client = Client(opts.scheduler, security=opts.security(), timeout="20s")
        lost = False
        try:
            yield client
        except SchedulerLost:
            lost = True
            raise
        finally:
            if lost:  # the campaign reports it; distributed's reconnection log would say it again
                with _muted("distributed.client"):
                    client.close(timeout=5)
            else:
                client.close()
        return
    cluster = local_cluster(opts.workers, opts.dashboard)
    if opts.dashboard:
        log.warning("dashboard: %s", cluster.dashboard_link)
    client = Client(cluster)
    finished = False
    try:
        yield client
        finished = True
    finally:
        close_local_cluster(client, cluster, wait_for_tasks=finished)


def _quiet_closing_heartbeat(dask_worker: Any) -> None:
    """In a local worker process: drop the heartbeat ERROR that a worker in the middle of its own close logs.

    distributed closes the worker's connections while a heartbeat may still be on its way; the worker then logs
    "Failed to communicate with scheduler during heartbeat" with a CommClosedError traceback, though the
    scheduler is still up and nothing is lost. The same message from a worker that is not closing still shows."""
    from distributed.core import Status

    closing = (Status.closing, Status.closing_gracefully, Status.closed)

    def keep(record: logging.LogRecord) -> bool:
        return not (
            dask_worker.status in closing
            and record.getMessage().startswith(
                "Failed to communicate with scheduler during heartbeat"
            )
        )

    logging.getLogger("distributed.worker").addFilter(keep)


def close_local_cluster(client: Any, cluster: Any, wait_for_tasks: bool = True) -> None:
    """The client, every worker process, then the scheduler (module docstring, "Shutdown, in order")."""
    # a worker already gone has nothing left to log
    with contextlib.suppress(Exception):
        client.run(_quiet_closing_heartbeat)
    client.close()

    async def workers_first() -> None:
        async def stop(nanny: Any) -> None:
            # its worker's exit is then not taken for a crash to restart from
            nanny.close_gracefully(reason="campaign-finished")
            process = nanny.process
            if process is not None:
                await process.kill(
                    timeout=WORKER_EXIT_TIMEOUT,
                    executor_wait=wait_for_tasks,
                    reason="campaign-finished",
                )
            await nanny.close()

        await asyncio.gather(*(stop(n) for n in list(cluster.workers.values())))

    try:
        cluster.sync(workers_first)
    finally:
        cluster.close()


@contextlib.contextmanager
def _muted(name: str) -> Iterator[None]:
    logger = logging.getLogger(name)
    level = logger.level
    logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        logger.setLevel(level)
