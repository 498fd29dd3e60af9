"""The worker side of the Dask engine: the task each worker runs (one batch of runs) and the
stream that sends every finished run back to the client as it finishes. Imported by the
workers through the pickled task; needs nothing of the client side."""

from __future__ import annotations

import math
import os
import pickle
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final

from idiorust.engines.local import distributed

if TYPE_CHECKING:
    from idiorust.engines.backend import Backend, RunLog
    from idiorust.plan.plans import RunRequest
    from idiorust.summary import Summary

__all__ = [
    "STREAM_SECONDS",
    "BatchOutcome",
    "logged_batch_task",
    "progress_name",
    "read_progress",
    "run_batch_task",
]

#: A worker publishes its finished runs at most this often: a run that finishes later than
#: this after the last publication goes out at once, quicker ones are gathered (a timer sends
#: them if no other run finishes). Runs of a few tens of milliseconds would otherwise cost a
#: message apiece on the worker, the scheduler and the client, several per cent of the cores.
STREAM_SECONDS: Final = 0.2


@dataclass(frozen=True)
class BatchOutcome:
    """What a worker sends back when a batch is done: its process id, the spec keys it
    computed (in the batch's order) and every ``(index in batch, summary)`` this attempt ran.

    The same summaries also stream to the client one by one as each run finishes (see
    :func:`run_batch_task`); those are what the store commits early. The copies here make the
    outcome complete on its own, so a streamed message that never arrived loses nothing."""

    pid: int
    keys: tuple[str, ...]
    runs: tuple[tuple[int, Summary], ...]


def progress_name(channel: str, batch_index: int) -> str:
    return f"{channel}-done-{batch_index}"


def read_progress(progress: Any) -> set[int]:
    """The runs of a batch the client has recorded as finished (none before the first)."""
    try:
        return set(progress.get(timeout=0))
    except Exception:  # never set
        return set()


class _RunStream:
    """A worker's finished runs, published on the Dask topic ``channel`` as events (the
    worker's batched stream to the scheduler, which forwards them to the subscribed client:
    no round trip per run), at most one event every :data:`STREAM_SECONDS`."""

    def __init__(
        self, worker: Any, channel: str, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self._worker = worker
        self._channel = channel
        self._clock = clock
        self._lock = threading.Lock()
        self._buffer: list[tuple[int, int, str, Summary]] = []
        self._last = -math.inf
        self._timer = False
        self._closed = False

    def publish(self, item: tuple[int, int, str, Summary]) -> None:
        with self._lock:
            self._buffer.append(item)
            wait = self._last + STREAM_SECONDS - self._clock()
            if wait <= 0:
                self._flush()
            elif not self._timer:
                self._timer = True
                loop = self._worker.loop
                loop.add_callback(loop.call_later, wait, self._timed_flush)

    def _timed_flush(self) -> None:
        with self._lock:
            self._timer = False
            if not self._closed:
                self._flush()

    def _flush(self) -> None:  # with the lock held
        if self._buffer:
            # One bytes object per event: Dask sizes and msgpacks it at once, where summary
            # dicts would be walked key by key on every hop.
            self._worker.log_event(self._channel, pickle.dumps(self._buffer))
            self._buffer = []
            self._last = self._clock()

    def flush(self) -> None:
        with self._lock:
            self._flush()

    def close(self) -> None:
        """Stop publishing: what is left travels in the batch's outcome."""
        with self._lock:
            self._closed = True
            self._buffer = []


def run_batch_task(
    backend: Backend,
    requests: Sequence[RunRequest],
    channel: str,
    batch_index: int,
    threads: int = 1,
) -> BatchOutcome:
    """The task a Dask worker runs: one batch, run by run.

    Finished runs stream to the client as they finish (:class:`_RunStream`), so the client
    commits them while the batch goes on and records them in the batch's progress variable.
    A retried attempt, after its worker died, reads that variable and runs only the runs not
    yet recorded: a crash costs only the runs the client had not recorded (the unfinished
    ones and those finished in the last :data:`STREAM_SECONDS` + :data:`POLL_SECONDS` or
    so).

    ``backend`` is the client's backend object itself, pickled with the task (a
    :class:`~idiorust.engines.backend.NativeBackend` re-creates its native handles on the worker).
    """
    dist = distributed()
    keys = tuple(backend.key(r) for r in requests)
    progress = dist.Variable(progress_name(channel, batch_index))
    done = read_progress(progress)
    todo = [j for j in range(len(requests)) if j not in done]
    slots: dict[int, list[int]] = {}
    for j in reversed(todo):  # the same request object twice: one slot each
        slots.setdefault(id(requests[j]), []).append(j)
    ran: list[tuple[int, Summary]] = []
    stream = _RunStream(dist.get_worker(), channel)
    try:
        for request, summary in backend.run_batch([requests[j] for j in todo], threads=threads):
            j = slots[id(request)].pop()
            stream.publish((batch_index, j, keys[j], summary))
            ran.append((j, summary))
            done.add(j)
    finally:
        stream.close()
    return BatchOutcome(pid=os.getpid(), keys=keys, runs=tuple(ran))


def logged_batch_task(
    backend: Backend, requests: Sequence[RunRequest], threads: int = 1, full: bool = False
) -> tuple[tuple[str, ...], list[tuple[Summary, RunLog]]]:
    """The task of a logged batch: the spec keys the worker computed (checked against the
    client's) and every run with its log, in order. Logs are large, so they travel once, in
    the result, and a batch is small; nothing streams."""
    keys = tuple(backend.key(r) for r in requests)
    return keys, backend.run_logged_many(requests, threads=threads, full=full)
