"""Execution engines: where the runs of a plan or a sweep are carried out.

The runner (:func:`idiorust.experiments.execute_requests`, used by ``run_plan`` and the
sweeps) hands an :class:`Engine` the requests that are not yet in the results store and
commits each ``(request, summary)`` the engine yields, as soon as it is yielded. Two engines:

* :class:`LocalEngine` (default): the backend's own batch path on this machine's cores
  (for the native backend, worker threads calling the Rust ``run_batch`` with the GIL
  released).
* :class:`DaskEngine`: Dask distributed. Without an address it starts a ``LocalCluster`` of
  worker processes; with one (``tcp://host:8786``) it uses any running scheduler, so the same
  command runs on a laptop, an SSH cluster, SLURM (dask-jobqueue) or Kubernetes. The
  requests travel as batches of plain, picklable :class:`~idiorust.experiments.RunRequest`
  data (never native objects); each worker builds the native specs and runs its batch
  through the backend's streaming ``run_batch`` (GIL released in Rust). Every finished run
  streams back at once as a Dask event (the worker's batched stream, no round trip per run)
  and is committed while the batch goes on, so an interrupted sweep resumes from the store;
  the batch's result repeats its runs, so a lost event loses nothing. A worker that dies
  costs only the runs the client had not yet recorded: the scheduler reschedules its batch
  on another worker (and ``retries`` re-runs a batch whose task raised), the new attempt
  skips what the client recorded, and the store deduplicates by key.

Both engines produce identical summaries for identical requests (runs are deterministic in
their spec; the worker's spec keys are checked against the client's). Dask is an optional
extra: ``pip install 'idiorust[dask]'``; without it the local engine works and asking for the
dask engine raises a :class:`~idiorust.errors.ConfigError` saying so.
"""

from __future__ import annotations

import collections
import contextlib
import itertools
import math
import os
import pickle
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, Protocol

from idiorust._closing import Closing
from idiorust.errors import ConfigError, IdiorustError

if TYPE_CHECKING:
    from idiorust.backend import Backend, Summary
    from idiorust.experiments import RunRequest

__all__ = [
    "DASK_MISSING",
    "ENGINES",
    "BatchOutcome",
    "DaskEngine",
    "Engine",
    "LocalEngine",
    "dask_available",
    "get_engine",
    "run_batch_task",
]

#: The engine names the command line accepts.
ENGINES: Final = ("local", "dask")
#: The message of the error raised when the dask engine is asked for without dask.
DASK_MISSING: Final = (
    "the dask engine needs Dask distributed: install idiorust[dask] (pip install 'idiorust[dask]')"
)
#: Guided batches: each takes 1 / (GUIDED_SHARE x worker threads) of the remaining runs.
GUIDED_SHARE: Final = 4
#: A worker publishes its finished runs at most this often: a run that finishes later than
#: this after the last publication goes out at once, quicker ones are gathered (a timer sends
#: them if no other run finishes). Runs of a few tens of milliseconds would otherwise cost a
#: message apiece on the worker, the scheduler and the client, several per cent of the cores.
STREAM_SECONDS: Final = 0.2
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


class Engine(Protocol):
    """Runs requests through a backend and yields each ``(request, summary)`` as it
    finishes, in any order. ``close`` releases whatever the engine started."""

    name: str

    def run(
        self, backend: Backend, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]: ...

    def describe(self) -> str:
        """One line for reports and logs."""
        ...

    def close(self) -> None: ...


class LocalEngine(Closing):
    """This machine's cores: the backend's own ``run_batch`` (``threads`` workers)."""

    name = "local"

    def run(
        self, backend: Backend, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        return backend.run_batch(requests, threads=threads)

    def describe(self) -> str:
        return "local"

    def close(self) -> None:
        pass


def dask_available() -> bool:
    """Whether ``distributed`` can be imported."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def _distributed() -> Any:
    """The ``distributed`` module (untyped, hence ``Any``)."""
    import importlib

    try:
        return importlib.import_module("distributed")
    except ImportError as exc:
        raise ConfigError(DASK_MISSING) from exc


# -- the worker side ----------------------------------------------------------------------------

#: A backend as plain data: its name and its constructor options.
BackendConfig = tuple[str, tuple[tuple[str, Any], ...]]

_WORKER_BACKENDS: dict[BackendConfig, Backend] = {}


def _backend_config(backend: Backend) -> BackendConfig:
    from idiorust.backend import FakeBackend, NativeBackend

    if isinstance(backend, NativeBackend):
        return ("native", ())
    if isinstance(backend, FakeBackend):
        log = str(backend.exec_log) if backend.exec_log is not None else None
        return ("fake", (("delay", backend.delay), ("exec_log", log)))
    raise ConfigError(f"the dask engine cannot ship backend {backend.name!r} to its workers")


def _worker_backend(config: BackendConfig) -> Backend:
    backend = _WORKER_BACKENDS.get(config)
    if backend is None:
        from idiorust.backend import FakeBackend, NativeBackend

        name, options = config
        if name == "native":
            backend = NativeBackend()
        elif name == "fake":
            backend = FakeBackend(**dict(options))
        else:
            raise ConfigError(f"unknown backend {name!r}")
        _WORKER_BACKENDS[config] = backend
    return backend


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


def _progress_name(channel: str, batch_index: int) -> str:
    return f"{channel}-done-{batch_index}"


def _read_progress(progress: Any) -> set[int]:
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
    config: BackendConfig,
    requests: Sequence[RunRequest],
    channel: str,
    batch_index: int,
    threads: int = 1,
    die_once: str | None = None,
) -> BatchOutcome:
    """The task a Dask worker runs: one batch, run by run.

    Finished runs stream to the client as they finish (:class:`_RunStream`), so the client
    commits them while the batch goes on and records them in the batch's progress variable.
    A retried attempt, after its worker died, reads that variable and runs only the runs not
    yet recorded: a crash costs only the runs the client had not recorded (the unfinished
    ones and those finished in the last :data:`STREAM_SECONDS` + :data:`POLL_SECONDS` or
    so).

    ``die_once`` is a test hook (fault injection): the path of a marker file. If the marker
    does not exist yet, the worker runs the first half of the batch, creates the marker and
    kills its own process (``os._exit``), as a crashing node would; the retried attempt finds
    the marker and runs normally.
    """
    dist = _distributed()
    backend = _worker_backend(config)
    keys = tuple(backend.key(r) for r in requests)
    progress = dist.Variable(_progress_name(channel, batch_index))
    done = _read_progress(progress)
    dying = die_once is not None and not Path(die_once).exists()
    stop_after = max(1, len(requests) // 2)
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
            if dying and len(done) == stop_after:
                stream.flush()
                Path(str(die_once)).write_text(f"{os.getpid()}\n", encoding="utf-8")
                # Die once the client has recorded what this attempt finished (as a node that
                # crashes some time after its last result would); a crash before that costs
                # the runs the client had not yet recorded, which are re-run and reported once.
                deadline = time.monotonic() + 10.0
                while len(_read_progress(progress)) < len(done) and time.monotonic() < deadline:
                    time.sleep(0.01)
                os._exit(17)
    finally:
        stream.close()
    return BatchOutcome(pid=os.getpid(), keys=keys, runs=tuple(ran))


# -- the client side ----------------------------------------------------------------------------


class DaskEngine(Closing):
    """Dask distributed: a ``LocalCluster`` (no ``scheduler``) or a running scheduler.

    ``n_workers`` / ``threads_per_worker`` shape the local cluster (default: one single-thread
    worker process per core). ``batch_size`` is the number of runs per task (default: guided
    sizes, see :meth:`_batch_sizes`); ``task_threads`` the Rust threads
    of one batch (1: the worker's threads are the parallelism). ``retries`` re-runs a batch
    whose task raised; a batch whose worker died is rescheduled by the scheduler (up to
    ``distributed.scheduler.allowed-failures`` times). ``client`` uses an existing
    ``distributed.Client`` (not closed by :meth:`close`).

    ``die_once`` is a test hook: ``(marker_file, batch_index)`` makes the worker running that
    batch die mid-batch on its first attempt (see :func:`run_batch_task`).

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
        die_once: tuple[str | Path, int] | None = None,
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
        self.die_once = (str(die_once[0]), int(die_once[1])) if die_once is not None else None
        self._client: Any = client
        self._own_client = client is None
        self._cluster: Any = None
        self.batch_pids: list[int] = []

    # -- lifecycle ----------------------------------------------------------------------------

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` (the cluster is started on first use)."""
        if self._client is None:
            dist = _distributed()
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
        dist = _distributed()
        config = _backend_config(backend)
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
                progress[i] = dist.Variable(_progress_name(channel, i), client=client)
                progress[i].set([])  # so an attempt never waits on an unset variable
                die = (
                    self.die_once[0]
                    if self.die_once is not None and self.die_once[1] == i
                    else None
                )
                fut = client.submit(
                    run_batch_task,
                    config,
                    batch,
                    channel,
                    i,
                    self.task_threads,
                    die,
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
        dist = _distributed()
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


def get_engine(name: str = "local", scheduler: str | None = None, **options: Any) -> Engine:
    """``"local"`` or ``"dask"`` (``scheduler``: a Dask scheduler address; none: a
    LocalCluster). Raises :class:`ConfigError` for unknown names and for dask without
    dask installed."""
    if name == "local":
        if scheduler is not None:
            raise ConfigError("--scheduler applies to the dask engine only (use --engine dask)")
        return LocalEngine()
    if name == "dask":
        return DaskEngine(scheduler, **options)
    raise ConfigError(f"unknown engine {name!r} (known: {', '.join(ENGINES)})")
