"""Where a campaign's tasks run: in this process (SerialBackend), or on a Dask cluster
(DaskBackend): a LocalCluster of one single-threaded worker process per core by default, or an
existing cluster's scheduler. Both take a list of tasks and a handler that, as each result comes
in (as_completed, in whatever order they finish), records it and may return further tasks."""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import traceback
from collections import deque
from collections.abc import Callable, Iterator

from drake_brake.errors import DrakeBrakeError


@dataclasses.dataclass(frozen=True, kw_only=True)
class Task:
    """A call of a module-level function on plain arguments (picklable to any worker);
    `tag` says what it is to the handler."""

    fn: Callable
    args: tuple
    tag: tuple


Handler = Callable[[Task, object], list[Task]]


def failed(task: Task, error: BaseException) -> dict:
    """The result of a task that did not return (its worker died, the cluster went away)."""
    tail = traceback.format_exception_only(type(error), error)[-1].strip()
    return {"error": f"task failed: {tail}"}


class SerialBackend:
    """Runs every task here, one after the other."""

    name = "serial"

    def run(self, tasks: list[Task], handle: Handler) -> None:
        queue = deque(tasks)
        while queue:
            task = queue.popleft()
            queue.extend(handle(task, task.fn(*task.args)))


class DaskBackend:
    """Runs the tasks on a distributed.Client's cluster."""

    def __init__(self, client):
        self.client = client
        self.name = f"dask ({len(client.scheduler_info().get('workers', {}))} workers)"

    def run(self, tasks: list[Task], handle: Handler) -> None:
        from distributed import as_completed

        pending = {}

        def submit(task: Task):
            future = self.client.submit(task.fn, *task.args, pure=False)
            pending[future] = task
            return future

        completed = as_completed([submit(t) for t in tasks])
        for future in completed:
            task = pending.pop(future)
            try:
                result = future.result()
            except Exception as e:  # noqa: BLE001 — a lost worker fails its task, not the campaign
                result = failed(task, e)
            for new in handle(task, result):
                completed.add(submit(new))
            future.release()


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def dask_client(*, scheduler: str | None = None, workers: int | None = None) -> Iterator:
    """A distributed.Client: connected to `scheduler` (an address, e.g. tcp://host:8786), or to
    a LocalCluster of `workers` processes (default: one per core), one thread each (a Drake
    simulation holds its thread; processes keep the workers' Drake objects apart). Raises
    DrakeBrakeError naming --scheduler if it cannot connect."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as e:
            raise DrakeBrakeError(f"--scheduler: cannot connect to '{scheduler}' ({e})") from None
        with client:
            yield client
        return
    cluster = LocalCluster(
        n_workers=workers or default_workers(),
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,  # no port to clash with on a shared machine
        silence_logs=logging.ERROR,
    )
    with cluster, Client(cluster) as client:
        yield client
