"""The engine: ``dask.distributed``, on a LocalCluster by default or on any scheduler by its address.

The local cluster has one single-threaded worker process per core (``--workers``): extraction holds the
GIL in places and KISS-ICP runs one thread per task, so processes, not threads, give the parallelism.
Dask schedules the tasks, reruns those of a worker that dies (up to ``distributed.scheduler.allowed-
failures`` times) and reports each result as it arrives (``as_completed``).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from mplog.errors import InputError

CONNECT_TIMEOUT = "3s"


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A connected ``distributed.Client``: to ``scheduler`` (``tcp://HOST:PORT``) if given, else to a
    LocalCluster of ``workers`` processes (default: every core) that lives as long as the block."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise InputError("--workers is for the local cluster; an existing cluster (--scheduler) has its own")
        with dask.config.set({"distributed.comm.timeouts.connect": CONNECT_TIMEOUT}):
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                detail = " ".join(str(exc).split()) or type(exc).__name__
                raise InputError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there ({detail})") from None
        with client:
            yield client
        return
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    cluster = LocalCluster(
        n_workers=workers or os.cpu_count() or 1,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
        silence_logs=logging.ERROR,
    )
    with cluster, Client(cluster) as client:
        yield client


def map_tasks(
    client: Any,
    function: Callable[..., Any],
    arguments: Sequence[tuple[Any, ...]],
    keys: Sequence[str],
    on_result: Callable[[str, Any], None],
) -> None:
    """Run ``function(*args)`` for each of ``arguments`` as a task named by ``keys``; call ``on_result(key,
    result)`` as each finishes, in whatever order they finish. A task Dask gives up on (its workers kept
    dying: ``KilledWorker``) comes back as the exception itself, so the others still finish."""
    from distributed import as_completed

    futures = {
        client.submit(function, *args, key=key, pure=False): key for args, key in zip(arguments, keys, strict=True)
    }
    for future in as_completed(futures):
        key = futures[future]
        if future.status == "error":
            on_result(key, future.exception())
        else:
            on_result(key, future.result())
        future.release()
