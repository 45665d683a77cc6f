"""Where runs execute: inline, a local process pool (``--jobs N``) or Ray (``--ray auto|ADDRESS``).

All three call the same function on the same pickled arguments (for sweeps,
:func:`~fsm_balance.sweep.runs.run_spec`), so a sweep's rows do not depend on the executor. The
interface is asynchronous so that searches (bisected ladders) can keep every worker busy:
``submit(fn, arg, tag)`` then ``next_done() -> (tag, result)``.

Ray: ``--ray auto`` joins the cluster of ``RAY_ADDRESS`` or a running ``ray start --head`` on
this machine, else starts a local one with the machine's cores; ``--ray HOST:PORT`` joins that
cluster's head (the machines need the same Python environment and this package installed, e.g.
a shared file system or the same ``pip install -e ".[cluster]"`` everywhere). Each run asks for
one CPU.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Any, Protocol

from fsm_balance.errors import ConfigError, Mark

Task = Callable[[Any], Any]


class Executor(Protocol):
    workers: int

    def submit(self, fn: Task, arg: Any, tag: Any) -> None: ...

    def next_done(self) -> tuple[Any, Any]: ...

    def pending(self) -> int: ...

    def close(self) -> None: ...


class InlineExecutor:
    """Runs each task in this process, in submission order, when its result is asked for."""

    workers = 1

    def __init__(self) -> None:
        self._queue: deque[tuple[Task, Any, Any]] = deque()

    def submit(self, fn: Task, arg: Any, tag: Any) -> None:
        self._queue.append((fn, arg, tag))

    def next_done(self) -> tuple[Any, Any]:
        fn, arg, tag = self._queue.popleft()
        return tag, fn(arg)

    def pending(self) -> int:
        return len(self._queue)

    def close(self) -> None:
        self._queue.clear()


def _init_worker() -> None:
    """One BLAS thread per worker (the workers are the parallelism). Ctrl-C reaches the workers
    too: their current task ends with KeyboardInterrupt and the parent cancels the queue."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


class PoolExecutor:
    """A local process pool (``spawn``: the workers start clean), results as they complete."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"), initializer=_init_worker)
        self._futures: dict[Future[Any], Any] = {}

    def submit(self, fn: Task, arg: Any, tag: Any) -> None:
        self._futures[self._pool.submit(fn, arg)] = tag

    def next_done(self) -> tuple[Any, Any]:
        done, _ = wait(self._futures, return_when=FIRST_COMPLETED)
        future = next(f for f in self._futures if f in done)  # the earliest submitted of those done
        return self._futures.pop(future), future.result()

    def pending(self) -> int:
        return len(self._futures)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._futures.clear()


class RayExecutor:
    """Tasks on a Ray cluster (one CPU each); ``address`` ``auto`` or ``HOST:PORT``."""

    def __init__(self, address: str, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError('Ray is not installed: pip install -e ".[cluster]"', mark=Mark("--ray", 0)) from None
        self._ray = ray
        if not ray.is_initialized():
            if address == "auto":
                try:
                    ray.init(address="auto", log_to_driver=False)
                except ConnectionError:  # no cluster running: start a local one
                    ray.init(num_cpus=num_cpus, log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._remote = ray.remote(num_cpus=1)(_call)
        self._refs: dict[Any, Any] = {}

    def submit(self, fn: Task, arg: Any, tag: Any) -> None:
        self._refs[self._remote.remote(fn, arg)] = tag

    def next_done(self) -> tuple[Any, Any]:
        (ref,), _ = self._ray.wait(list(self._refs), num_returns=1)
        return self._refs.pop(ref), self._ray.get(ref)

    def pending(self) -> int:
        return len(self._refs)

    def close(self) -> None:
        for ref in self._refs:
            self._ray.cancel(ref, force=True)
        self._refs.clear()


def _call(fn: Task, arg: Any) -> Any:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    return fn(arg)


def make_executor(jobs: int | None, ray: str | None) -> Executor:
    """``--ray`` wins; else ``--jobs`` (default: the core count; 1 runs inline)."""
    if ray is not None:
        return RayExecutor(ray)
    n = jobs if jobs is not None else (os.cpu_count() or 1)
    if n < 1:
        raise ConfigError("must be >= 1", mark=Mark("--jobs", 0))
    return InlineExecutor() if n == 1 else PoolExecutor(n)
