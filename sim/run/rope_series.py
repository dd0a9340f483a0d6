"""The rope's node positions over a run, an optional series beside the master's CSV: ``<controller>.rope.parquet``.

The CSV keeps the plant columns it always had (its bytes do not change); the rope's shape is for the animation
(:mod:`sim.report.animation`) only, so it lives in its own file, one row per logged step: ``time`` (the CSV's t_k) and
``rope.node[i].x/y/z`` (NED, m) for i = 0 (pinned to the vehicle) … elements (the end that carries the ball).
The ball's centre is in the CSV (``plant.ball.*``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

SUFFIX = ".rope.parquet"
AXES = ("x", "y", "z")


def series_path(csv_path: Path) -> Path:
    """``results/offnominal/funnel.csv`` → ``results/offnominal/funnel.rope.parquet``."""
    return csv_path.with_name(csv_path.stem + SUFFIX)


def column(node: int, axis: str) -> str:
    return f"rope.node[{node}].{axis}"


class RopeSeriesError(RuntimeError):
    """A rope series that cannot be read (names the file and what to do)."""


@dataclass(frozen=True)
class RopeSeries:
    time: NDArray[np.float64]
    """(rows,) s, the CSV's t_k at the same rows (as the double it is; the CSV prints it ``%.10g``)."""
    nodes: NDArray[np.float64]
    """(rows, nodes, 3) NED positions, m."""

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[1])

    def write(self, path: Path) -> None:
        """Parquet at ``path``, complete or not at all."""
        cols: dict[str, NDArray[np.float64]] = {"time": self.time}
        for i in range(self.n_nodes):
            for a, axis in enumerate(AXES):
                cols[column(i, axis)] = np.ascontiguousarray(self.nodes[:, i, a])
        tmp = path.with_name(f".{path.name}.tmp")
        try:
            pq.write_table(pa.table(cols), tmp)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        tmp.replace(path)


def read(path: Path) -> RopeSeries:
    """The series at ``path``; :class:`RopeSeriesError` naming it when it is not one."""
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise RopeSeriesError(
            f"cannot read the rope series {path}: {exc}; fly the run again"
        ) from exc
    names = table.column_names
    n = sum(1 for c in names if c.endswith("].x"))
    expected = ["time", *(column(i, a) for i in range(n) for a in AXES)]
    if names != expected or n == 0:
        raise RopeSeriesError(
            f"{path} is not a rope series (columns {names[:4]}…, expected time, rope.node[0].x, …); "
            "fly the run again"
        )
    data = {c: table.column(c).to_numpy().astype(np.float64) for c in names}
    nodes = np.stack(
        [np.column_stack([data[column(i, a)] for a in AXES]) for i in range(n)],
        axis=1,
    )
    return RopeSeries(data["time"], nodes)


class RopeLog:
    """Preallocated per-step record of the rope's nodes, filled by the master at the rows of its CSV log."""

    def __init__(self, n_rows: int, n_nodes: int) -> None:
        self._time = np.full(n_rows, np.nan)
        self._nodes = np.full((n_rows, n_nodes, 3), np.nan)
        self.rows = 0

    def record(self, k: int, t: float, nodes: NDArray[np.float64]) -> None:
        self._time[k] = t
        self._nodes[k] = nodes
        self.rows = max(self.rows, k + 1)

    def series(self) -> RopeSeries:
        return RopeSeries(self._time[: self.rows], self._nodes[: self.rows])
