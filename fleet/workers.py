"""Where the planner's independent tasks run (rooms' local plans, views, the verifier's samples):
in this process, on local worker processes (`--workers N`), or on a Dask distributed cluster
(`--scheduler tcp://HOST:8786`, with the optional `dask[distributed]` extra installed).

    with Workers(workers=2) as pool:
        results = pool.map(fn, items)   # like list(map(fn, items)); fn and items picklable

Pools start on the first `map` of more than one item, so small plans pay nothing for them.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor

from fleet.errors import FleetInputError


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


class Workers:
    def __init__(self, workers: int | None = None, scheduler: str | None = None):
        if workers is not None and workers < 1:
            raise FleetInputError(f"--workers must be 1 or more, not {workers}")
        self.workers = default_workers() if workers is None else workers
        self.scheduler = scheduler
        self._pool: ProcessPoolExecutor | None = None
        self._client = None
        if scheduler is not None:
            self._client = _dask_client(scheduler)

    def map(self, fn: Callable, items: Iterable) -> list:
        items = list(items)
        if self._client is not None and len(items) > 1:
            return self._client.gather(self._client.map(fn, items, pure=False))
        if self.workers <= 1 or len(items) <= 1:
            return [fn(x) for x in items]
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers)
        return list(self._pool.map(fn, items))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None

    def __enter__(self) -> Workers:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _dask_client(address: str):
    try:
        from dask.distributed import Client
    except ImportError:
        raise FleetInputError(
            "--scheduler needs Dask distributed: pip install 'labyrinth[dask]' (or 'dask[distributed]')"
        ) from None
    try:
        return Client(address, timeout=10)
    except (OSError, TimeoutError) as exc:
        raise FleetInputError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
