"""The Dask cluster of an exploration: a LocalCluster on this machine, or an existing scheduler.

Local: one single-threaded worker process per core (OCCT work is CPU-bound and holds the GIL), started
with SIGINT ignored so that Ctrl-C reaches only the client, which then stops the run cleanly.  The
scheduler reruns a task whose worker died once (`ALLOWED_FAILURES`); on the second death the candidate
is recorded as failed.  Each worker holds only the candidate it runs (`WORKER_SATURATION`), so a death
counts against that candidate alone.  A remote scheduler is checked with a short TCP connect before any work.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
from typing import Iterator
from urllib.parse import urlparse

from core.errors import InputError

CONNECT_TIMEOUT = 3.0  # s, for the reachability check of --scheduler
ALLOWED_FAILURES = 1  # worker deaths a task survives; the next one marks it failed (KilledWorker)
# Queued (root-ish) tasks per worker thread: 1.0 sends a worker no candidate but the one it runs, so a worker's
# death counts only against the candidate that crashed it (the default 1.1 allows two per single thread).
WORKER_SATURATION = 1.0
# The local workers share the terminal's stderr.  On Ctrl-C the scheduler (in this process) closes while they
# still send heartbeats, and each would log a multi-line ERROR traceback there.  A candidate's failure reaches
# the client as its future's exception (recorded in its row), so nothing below CRITICAL needs the terminal.
# `silence_logs` sets only the nanny's logger in a worker process; the workers' own loggers take their level
# from the dask config they read from the environment when they start (spawned, so they copy os.environ).
QUIET_LOG_LEVEL = logging.CRITICAL
_WORKER_LOG_ENV = "DASK_DISTRIBUTED__LOGGING__DISTRIBUTED"
# A worker that dies is restarted by its nanny, which lives in this process; the LocalCluster would also close
# that nanny if no worker of its name registered within `lost-worker-timeout` (15 s), which a restart on a
# loaded machine can exceed: the new worker and the candidate it was just given then die (counted as a crash).
RESTART_WAIT = "1 day"
_LOCAL_SETTINGS = {
    "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
    "distributed.scheduler.worker-saturation": WORKER_SATURATION,
    "distributed.deploy.lost-worker-timeout": RESTART_WAIT,
}


def check_scheduler(address: str) -> tuple[str, int]:
    """(host, port) of tcp://HOST:PORT, or InputError when it is malformed or nothing listens there."""
    u = urlparse(address)
    if u.scheme != "tcp" or not u.hostname or not u.port:
        raise InputError(f"--scheduler {address!r}: give the scheduler's address as tcp://HOST:PORT")
    try:
        with socket.create_connection((u.hostname, u.port), timeout=CONNECT_TIMEOUT):
            pass
    except OSError as exc:
        raise InputError(
            f"--scheduler {address}: cannot connect ({exc.strerror or exc}); start it with "
            "`dask scheduler` or run without --scheduler"
        ) from None
    return u.hostname, u.port


def check_workers(workers: int | None) -> int:
    n = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"--workers must be a whole number >= 1, got {workers!r}")
    return n


@contextlib.contextmanager
def _worker_env(name: str, value: str) -> Iterator[None]:
    """`name`=`value` in os.environ while the worker processes are spawned; the caller's value restored after."""
    before = os.environ.get(name)
    os.environ[name] = value
    try:
        yield
    finally:
        if before is None:
            del os.environ[name]
        else:
            os.environ[name] = before


@contextlib.contextmanager
def open_client(workers: int | None = None, scheduler: str | None = None) -> Iterator:
    """A distributed.Client on a new LocalCluster (`workers` processes) or on `scheduler`; closed on exit."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        check_scheduler(scheduler)
        with Client(scheduler, timeout=f"{int(CONNECT_TIMEOUT * 4)}s") as client:
            yield client
        return
    n = check_workers(workers)
    with dask.config.set(_LOCAL_SETTINGS):  # for the cluster's whole life: read again when a worker dies
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # the worker processes inherit "ignore"
        try:
            with _worker_env(_WORKER_LOG_ENV, "critical"):
                cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=QUIET_LOG_LEVEL,
                )
        finally:
            signal.signal(signal.SIGINT, previous)
        try:
            with Client(cluster) as client:
                yield client
        finally:
            cluster.close()
