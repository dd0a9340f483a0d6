"""Where tasks run: a LocalCluster on loopback, or an existing Dask scheduler (optionally over TLS).

**Security.** A Dask scheduler unpickles and runs whatever task it is sent, and so does every worker. The local
cluster therefore binds scheduler, nannies, workers and their HTTP endpoints (the dashboard among them, on a free port
with ``--dashboard``) to 127.0.0.1 only, never to all interfaces. A remote cluster should be reached over TLS
(``--tls-ca-file``, ``--tls-cert``, ``--tls-key``: :class:`distributed.security.Security` with encryption
required), or through an SSH tunnel.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

LOOPBACK = "127.0.0.1"
log = logging.getLogger("sim.campaign")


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

    def security(self):  # type: ignore[no-untyped-def]  # a distributed Security, imported lazily
        if self.tls_ca_file is None:
            return None
        from distributed.security import Security

        return Security(
            tls_ca_file=str(self.tls_ca_file),
            tls_client_cert=str(self.tls_cert),
            tls_client_key=str(self.tls_key),
            require_encryption=True,
        )


# ignored by mypy below: distributed's LocalCluster, imported lazily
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
        try:
            yield client
        finally:
            client.close()
        return
    cluster = local_cluster(opts.workers, opts.dashboard)
    if opts.dashboard:
        log.warning("dashboard: %s", cluster.dashboard_link)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()
