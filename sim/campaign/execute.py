"""Submit runs to Dask, store each row as it finishes, survive killed workers, raising runs and Ctrl-C.

* Killed worker: Dask's scheduler re-runs the task on another worker (up to ``distributed.scheduler.allowed-failures``
  times); only when that is exhausted does the run become an ``error`` row (cause ``KilledWorker``).
* Raising run: :func:`sim.campaign.worker.fly` never raises; its row says ``error`` and why.
* Ctrl-C: pending tasks are cancelled, every finished row is already on disk; :class:`Interrupted` is raised.
* Lost scheduler: :class:`sim.campaign.cluster.SchedulerLost` (address, what to do); the runs it took along are
  not rows (nothing is known of them), so a rerun flies exactly those.
* A row that cannot be stored (:class:`sim.campaign.store.ResultsNotWritable`): the rest is cancelled.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from sim.campaign.cluster import SchedulerLost
from sim.campaign.worker import RunTask, fly


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a campaign; ``done`` rows were kept."""

    def __init__(self, done: int, total: int) -> None:
        super().__init__(
            f"interrupted after {done} of {total} runs; finished rows are kept"
        )
        self.done = done
        self.total = total


@dataclass
class Outcome:
    rows: list[dict[str, Any]] = field(default_factory=list)
    wall_time: float = 0.0

    @property
    def failures(self) -> int:
        return sum(r["status"] == "error" for r in self.rows)


def _scheduler_lost(client: Any, exc: BaseException) -> bool:
    """Whether a task's failure is the client having lost its scheduler (distributed cancels every future then)."""
    reason = getattr(exc, "reason", None)
    return reason == "scheduler-connection-lost" or client.status in (
        "connecting",
        "closing",
        "closed",
    )


def _lost_row(task: RunTask, exc: BaseException) -> dict[str, Any]:
    return {
        **task.identity(),
        "status": "error",
        "cause": type(exc).__name__,
        "message": str(exc),
    }


def run_tasks(
    client: Any,
    tasks: Sequence[RunTask],
    fmu_bytes: bytes,
    on_row: Callable[[dict[str, Any]], object],
    *,
    progress: bool = True,
    desc: str = "runs",
) -> Outcome:
    """Fly ``tasks`` on ``client``'s cluster; ``on_row`` is called (in the client) for each row as it arrives."""
    from distributed import as_completed

    out = Outcome()
    t0 = time.perf_counter()
    if not tasks:
        return out
    fmu = client.scatter(fmu_bytes, broadcast=True, hash=False)
    by_key: dict[str, RunTask] = {}
    futures = []
    for t in tasks:
        key = f"fly-{t.run_id}-{time.time_ns()}"
        by_key[key] = t
        futures.append(client.submit(fly, t, fmu, key=key, pure=False))
    bar = tqdm(
        total=len(tasks), desc=desc, unit="run", disable=not progress, smoothing=0.1
    )
    try:
        for fut in as_completed(futures):
            task = by_key[fut.key]
            try:
                row = fut.result()
            except Exception as exc:  # KilledWorker after too many retries, …
                if _scheduler_lost(client, exc):
                    address = client.scheduler.address if client.scheduler else "?"
                    raise SchedulerLost(address, len(out.rows), len(tasks)) from None
                row = _lost_row(task, exc)
            on_row(row)
            row.pop("_series", None)
            out.rows.append(row)
            bar.update(1)
            bar.set_postfix(
                failures=out.failures,
                diverged=sum(r["status"] == "diverged" for r in out.rows),
                plant_failures=sum(r["status"] == "plant_failure" for r in out.rows),
            )
    except KeyboardInterrupt:
        client.cancel(futures)
        raise Interrupted(len(out.rows), len(tasks)) from None
    except SchedulerLost:
        raise  # nothing to cancel: the scheduler that had the tasks is gone
    except BaseException:
        # e.g. a row that could not be stored: nothing more is flown for nothing
        client.cancel(futures)
        raise
    finally:
        bar.close()
    out.wall_time = time.perf_counter() - t0
    return out
