"""The client side of the Dask engine (:class:`DaskEngine`).

Dask distributed: without an address it starts a ``LocalCluster`` of worker processes; with
one (``tcp://host:8786``) it uses any running scheduler, so the same command runs on a laptop,
an SSH cluster, SLURM (dask-jobqueue) or Kubernetes. The requests travel as batches of plain,
picklable :class:`~idiorust.plan.plans.RunRequest` data with the backend object itself (pickled: the
native backend re-creates its native handles on the worker); each worker runs its batch
through :func:`idiorust.engines.dask_worker.run_batch_task`. Every finished run streams back at once
as a Dask event and is committed while the batch goes on, so an interrupted sweep resumes from
the store; the batch's result repeats its runs, so a lost event loses nothing. A worker that
dies costs only the runs the client had not yet recorded: the scheduler reschedules its batch
on another worker (and ``retries`` re-runs a batch whose task raised), the new attempt skips
what the client recorded, and the store deduplicates by key.

Both engines produce identical summaries for identical requests (runs are deterministic in
their spec; the worker's spec keys are checked against the client's). Dask is an optional
extra: ``pip install 'idiorust[dask]'``; without it asking for this engine raises a
:class:`~idiorust.errors.ConfigError` saying so.
"""

from __future__ import annotations

import collections
import contextlib
import itertools
import math
import os
import pickle
import uuid
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any, Final

from idiorust._utils.closing import Closing
from idiorust.engines.dask_worker import (
    BatchOutcome,
    logged_batch_task,
    progress_name,
    run_batch_task,
)
from idiorust.engines.local import DASK_MISSING, dask_available, distributed
from idiorust.errors import ConfigError, IdiorustError

if TYPE_CHECKING:
    from idiorust.engines.backend import Backend, RunLog
    from idiorust.plan.plans import RunRequest
    from idiorust.summary import Summary

__all__ = ["GUIDED_SHARE", "LOCAL_CLUSTER_CONFIG", "POLL_SECONDS", "DaskEngine"]

#: Guided batches: each takes 1 / (GUIDED_SHARE x worker threads) of the remaining runs.
GUIDED_SHARE: Final = 4
#: How often the client collects (and records, for retried batches) the runs that have
#: streamed in while no batch finished. Each record is a scheduler round trip; half a second
#: keeps the store current without taking the workers' cores.
POLL_SECONDS: Final = 0.5
#: Dask settings for the LocalCluster this engine starts itself (a running scheduler keeps its
#: own). A sweep is a few long CPU-bound tasks on cores that the workers, the scheduler and
#: the client share: the per-task statistical profiler (a stack sample every 10 ms), the 20 ms
#: event-loop tick and the 0.5 s system monitor cost a few per cent of those cores and serve
#: only the dashboard. (The 0.1 s memory monitor stays: the nanny's memory limit relies on it.)
LOCAL_CLUSTER_CONFIG: Final = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
}


class DaskEngine(Closing):
    """Dask distributed: a ``LocalCluster`` (no ``scheduler``) or a running scheduler.

    ``n_workers`` / ``threads_per_worker`` shape the local cluster (default: one single-thread
    worker process per core). ``batch_size`` is the number of runs per task (default: guided
    sizes, see :meth:`_batch_sizes`); ``task_threads`` the Rust threads
    of one batch (1: the worker's threads are the parallelism). ``retries`` re-runs a batch
    whose task raised; a batch whose worker died is rescheduled by the scheduler (up to
    ``distributed.scheduler.allowed-failures`` times). ``client`` uses an existing
    ``distributed.Client`` (not closed by :meth:`close`).

    After a run, :attr:`batch_pids` holds the worker process id that finished each batch.
    """

    name = "dask"

    def __init__(
        self,
        scheduler: str | None = None,
        *,
        n_workers: int | None = None,
        threads_per_worker: int = 1,
        batch_size: int | None = None,
        task_threads: int = 1,
        retries: int = 2,
        client: Any = None,
    ) -> None:
        if not dask_available():
            raise ConfigError(DASK_MISSING)
        for label, value, low in (
            ("n_workers", n_workers, 1),
            ("threads_per_worker", threads_per_worker, 1),
            ("batch_size", batch_size, 1),
            ("task_threads", task_threads, 1),
            ("retries", retries, 0),
        ):
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ConfigError(f"dask engine: {label} must be an int >= {low}, got {value!r}")
        if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
            raise ConfigError(f"dask engine: bad scheduler address {scheduler!r}")
        self.scheduler = scheduler
        self.n_workers = n_workers
        self.threads_per_worker = threads_per_worker
        self.batch_size = batch_size
        self.task_threads = task_threads
        self.retries = retries
        self._client: Any = client
        self._own_client = client is None
        self._cluster: Any = None
        self.batch_pids: list[int] = []

    # -- lifecycle ----------------------------------------------------------------------------

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` (the cluster is started on first use)."""
        if self._client is None:
            dist = distributed()
            if self.scheduler is None:
                import dask

                # Worker processes copy the configuration when they start.
                with dask.config.set(LOCAL_CLUSTER_CONFIG):
                    self._cluster = dist.LocalCluster(
                        n_workers=self.n_workers or (os.cpu_count() or 1),
                        threads_per_worker=self.threads_per_worker,
                        processes=True,
                        dashboard_address=":0",
                    )
                    self._client = dist.Client(self._cluster)
            else:
                try:
                    self._client = dist.Client(self.scheduler, timeout="30s")
                except (OSError, TimeoutError) as exc:
                    raise IdiorustError(
                        f"cannot reach the Dask scheduler at {self.scheduler}: {exc}"
                    ) from exc
        return self._client

    def describe(self) -> str:
        where = self.scheduler or "LocalCluster"
        return f"dask ({where})"

    def close(self) -> None:
        if self._own_client and self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    # -- running ------------------------------------------------------------------------------

    def _batch_sizes(self, n: int) -> list[int]:
        """The sizes of the batches ``n`` runs are cut into, in submission order.

        With ``batch_size`` set, all equal. Otherwise guided: each batch takes a quarter of
        the remaining runs' share per worker thread, so the batches shrink towards the end and
        the last ones (a run or two) keep every worker busy to the finish, however long the
        runs are (they last 50-1200 simulated seconds); the count of tasks stays about
        ``4 x threads x ln(n)``. Large early batches lose nothing when a worker dies: every
        finished run is reported as it finishes.
        """
        if self.batch_size is not None:
            return [min(self.batch_size, n - k) for k in range(0, n, self.batch_size)]
        try:
            slots = int(sum(self.client.nthreads().values()))
        except Exception:  # a scheduler without workers yet (adaptive): small batches
            slots = 0
        slots = max(slots, 1)
        sizes: list[int] = []
        remaining = n
        while remaining > 0:
            size = max(1, math.ceil(remaining / (GUIDED_SHARE * slots)))
            sizes.append(size)
            remaining -= size
        return sizes

    def run(
        self, backend: Backend, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        if not requests:
            return
        dist = distributed()
        expected = [backend.key(r) for r in requests]  # invalid specs fail before any work
        client = self.client
        sizes = self._batch_sizes(len(requests))
        channel = f"idiorust-{uuid.uuid4().hex[:12]}"
        # Filled on the client's event-loop thread, emptied on this one (deque is thread-safe).
        inbox: collections.deque[Any] = collections.deque()
        client.subscribe_topic(channel, lambda event: inbox.append(event[1]))
        futures: dict[Any, tuple[int, int]] = {}
        progress: dict[int, Any] = {}
        offsets = [0, *itertools.accumulate(sizes)][:-1]
        try:
            for i, (start, size) in enumerate(zip(offsets, sizes, strict=True)):
                batch = list(requests[start : start + size])
                progress[i] = dist.Variable(progress_name(channel, i), client=client)
                progress[i].set([])  # so an attempt never waits on an unset variable
                fut = client.submit(
                    run_batch_task,
                    backend,
                    batch,
                    channel,
                    i,
                    self.task_threads,
                    key=f"{channel}-batch-{i}",
                    retries=self.retries,
                    pure=False,
                )
                futures[fut] = (i, start)
            yield from self._collect(requests, expected, futures, progress, inbox)
        finally:
            self._forget_topic(client, channel)
            if futures:
                client.cancel(list(futures))
            for variable in progress.values():
                with contextlib.suppress(Exception):
                    variable.delete()

    def run_logged(
        self,
        backend: Backend,
        requests: Sequence[RunRequest],
        threads: int | None = None,
        full: bool = False,
    ) -> list[tuple[Summary, RunLog]]:
        """The requests with their logs, in order: one task per worker thread's share (the
        logs come back in the tasks' results). A failed task fails the call; the caller
        commits nothing of it, so running the chunk again repeats only its own runs."""
        if not requests:
            return []
        dist = distributed()
        expected = [backend.key(r) for r in requests]  # invalid specs fail before any work
        client = self.client
        try:
            slots = max(int(sum(client.nthreads().values())), 1)
        except Exception:
            slots = 1
        size = max(1, math.ceil(len(requests) / slots))
        starts = list(range(0, len(requests), size))
        futures = [
            client.submit(
                logged_batch_task,
                backend,
                list(requests[start : start + size]),
                self.task_threads,
                full,
                key=f"idiorust-logged-{uuid.uuid4().hex[:12]}",
                retries=self.retries,
                pure=False,
            )
            for start in starts
        ]
        out: list[tuple[Summary, RunLog]] = []
        try:
            for start, fut in zip(starts, futures, strict=True):
                try:
                    keys, runs = fut.result()
                except IdiorustError:
                    raise
                except Exception as exc:  # KilledWorker, CancelledError, a worker's bug
                    raise IdiorustError(
                        f"a logged batch of the Dask run failed: {type(exc).__name__}: {exc}"
                    ) from exc
                if list(keys) != expected[start : start + len(keys)]:
                    raise IdiorustError(
                        "a Dask worker computed different spec keys than the client"
                    )
                out.extend(runs)
        finally:
            with contextlib.suppress(Exception):
                client.cancel(futures)
        del dist
        return out

    @staticmethod
    def _forget_topic(client: Any, channel: str) -> None:
        """Drop the sweep's event topic on both ends: ``unsubscribe_topic`` leaves the handler
        on the client and the topic (up to 1,000 events) on the scheduler, which would pile up
        sweep after sweep on a long-lived cluster. Best effort: the two private attributes are
        looked up defensively, and a scheduler that cannot run the cleanup keeps the topic."""

        def drop(dask_scheduler: Any) -> bool:
            topics = getattr(getattr(dask_scheduler, "_broker", None), "_topics", None)
            if not isinstance(topics, dict):
                return False
            topics.pop(channel, None)  # its subscription with it
            return True

        try:
            dropped = bool(client.run_on_scheduler(drop))
        except Exception:
            dropped = False
        if not dropped:
            with contextlib.suppress(Exception):
                client.unsubscribe_topic(channel)
        with contextlib.suppress(Exception):
            getattr(client, "_event_handlers", {}).pop(channel, None)

    def _collect(
        self,
        requests: Sequence[RunRequest],
        expected: list[str],
        futures: dict[Any, tuple[int, int]],
        progress: dict[int, Any],
        inbox: collections.deque[Any],
    ) -> Iterator[tuple[RunRequest, Summary]]:
        """Yields every run once, from the streamed events or, for any the stream missed,
        from the finished batch's outcome; records progress for retried attempts."""
        dist = distributed()
        starts = {i: start for i, start in futures.values()}
        received: set[tuple[int, int]] = set()
        done_in: dict[int, list[int]] = {i: [] for i in starts}

        def accept(i: int, j: int, key: str, summary: Summary) -> RunRequest | None:
            if (i, j) in received:  # a retry re-ran a run, or the outcome repeats an event
                return None
            index = starts[i] + j
            if key != expected[index]:
                raise IdiorustError(
                    "a Dask worker computed different spec keys than the client (a "
                    "different maze or paratope file, or another idiorust version, on "
                    "the worker?)"
                )
            received.add((i, j))
            done_in[i].append(j)
            return requests[index]

        def drain() -> Iterator[tuple[RunRequest, Summary]]:
            fresh: list[tuple[RunRequest, Summary]] = []
            touched: set[int] = set()
            while inbox:
                for i, j, key, summary in pickle.loads(inbox.popleft()):
                    request = accept(i, j, key, summary)
                    if request is not None:
                        touched.add(i)
                        fresh.append((request, summary))
            # One progress record per batch and drain (not per run): fewer scheduler messages.
            for i in touched:
                progress[i].set(sorted(done_in[i]))
            yield from fresh

        pending = set(futures)
        while pending:
            try:
                finished, pending = dist.wait(
                    pending, timeout=POLL_SECONDS, return_when="FIRST_COMPLETED"
                )
            except TimeoutError:  # nothing finished yet: collect what has streamed in
                finished = set()
            yield from drain()
            for fut in finished:
                i, start = futures.pop(fut)
                try:
                    outcome: BatchOutcome = fut.result()
                except IdiorustError:
                    raise
                except Exception as exc:  # KilledWorker, CancelledError, a worker's bug
                    raise IdiorustError(
                        f"batch {i} of the Dask run failed: {type(exc).__name__}: {exc}"
                    ) from exc
                fut.release()
                if list(outcome.keys) != expected[start : start + len(outcome.keys)]:
                    raise IdiorustError(
                        "a Dask worker computed different spec keys than the client"
                    )
                self.batch_pids.append(outcome.pid)
                for j, summary in outcome.runs:
                    request = accept(i, j, outcome.keys[j], summary)
                    if request is not None:
                        yield request, summary
        if len(received) != len(requests):
            raise IdiorustError(f"the Dask run reported {len(received)} of {len(requests)} runs")
