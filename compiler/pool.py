"""A pool of worker processes that knows which item each worker is running, so a worker that dies (killed, out of
memory) fails only its own item and the others go on on a fresh worker.

`concurrent.futures.ProcessPoolExecutor` cannot do that: when one of its processes dies it marks the whole pool
broken and every pending item fails with it. Here each worker is handed one item at a time over its own pipe, and
the parent waits on the pipes and on the processes' sentinels together: a sentinel that fires while its worker
still owes an answer is that item's failure.

Workers are started with 'spawn' (Pinocchio and CasADi hold threads and native state a fork would copy half-way).
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any, Generic, TypeVar

Item = TypeVar("Item")
Result = TypeVar("Result")

#: How long stopped workers get to remove what they were writing before they are killed [s].
STOP_GRACE = 30.0


@dataclass(frozen=True)
class WorkerDied:
    """The worker running an item ended without answering: its exit code (negative: the signal that ended it)."""

    exitcode: int | None

    def __str__(self) -> str:
        if self.exitcode is not None and self.exitcode < 0:
            try:
                name = signal.Signals(-self.exitcode).name
            except ValueError:
                name = f"signal {-self.exitcode}"
            return f"its worker process was killed ({name})"
        return f"its worker process ended with exit code {self.exitcode}"


def _serve(connection: Connection, call: Callable[[Any], Any], initializer: Callable[[], None] | None) -> None:
    """A worker's loop: answer each (index, item) with (index, call(item)) until told None."""
    if initializer is not None:
        initializer()
    try:
        while (message := connection.recv()) is not None:
            index, item = message
            connection.send((index, call(item)))
    except (KeyboardInterrupt, EOFError):
        pass  # stopped by the parent, or the parent went away


@dataclass
class _Worker(Generic[Item]):
    process: Any  # multiprocessing's SpawnProcess
    connection: Connection
    index: int | None = None


def run_pool(
    items: Sequence[Item],
    workers: int,
    call: Callable[[Item], Result],
    ended: Callable[[int, Result | WorkerDied], None],
    initializer: Callable[[], None] | None = None,
) -> None:
    """Run `call` on every item, on at most `workers` processes, telling `ended(index, result)` as each ends (in the
    order they end); an item whose worker died is told a WorkerDied. `call` and `initializer` must be importable
    module-level functions, items and results picklable.

    Raises:
        KeyboardInterrupt: after the workers were stopped (SIGTERM, then SIGKILL after STOP_GRACE).
    """
    context = multiprocessing.get_context("spawn")
    queue = list(enumerate(items))[::-1]  # popped from the end: the items' order
    running: list[_Worker[Item]] = []

    def start() -> None:
        parent, child = context.Pipe()
        process = context.Process(target=_serve, args=(child, call, initializer), daemon=True)
        process.start()
        child.close()
        running.append(_Worker(process, parent))

    def hand_out(worker: _Worker[Item]) -> None:
        message = None
        if queue:
            worker.index, item = queue.pop()
            message = (worker.index, item)
        else:
            worker.index = None
            running.remove(worker)
        try:
            worker.connection.send(message)
        except OSError:
            pass  # it died meanwhile: its sentinel says so, and its item fails

    try:
        for _ in range(min(workers, len(queue))):
            start()
        for worker in list(running):
            hand_out(worker)
        while running:
            ready = set(wait([w.connection for w in running] + [w.process.sentinel for w in running]))
            for worker in list(running):
                answered = _answer(worker) if worker.connection in ready else None
                if answered is not None:
                    index, result = answered
                    ended(index, result)
                    hand_out(worker)
                elif worker.process.sentinel in ready:
                    worker.process.join()
                    running.remove(worker)
                    if worker.index is not None:
                        ended(worker.index, WorkerDied(worker.process.exitcode))
                    if queue:
                        start()
                        hand_out(running[-1])
    except KeyboardInterrupt:
        _stop([w.process for w in running])
        raise


def _answer(worker: _Worker[Any]) -> tuple[int, Any] | None:
    """The worker's answer, or None when its pipe closed because it died."""
    try:
        answer: tuple[int, Any] = worker.connection.recv()
    except (EOFError, OSError):
        return None
    return answer


def _stop(processes: Sequence[Any]) -> None:
    """Stop the workers (SIGTERM: each cleans up what it was writing), then wait for them."""
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=STOP_GRACE)
        if process.is_alive():
            process.kill()
            process.join()
