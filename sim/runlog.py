"""The master's per-step log: one preallocated row per communication step, written once as CSV at the end.

Row k is (t_k, plant state at t_k, FMU outputs of doStep(t_k)): the error at t_k beside the u_k it caused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from sim import g10
from sim.plant import PlantState

PLANT_COLUMNS: tuple[str, ...] = (
    "time",
    "plant.pos.x", "plant.pos.y", "plant.pos.z",
    "plant.vel.x", "plant.vel.y", "plant.vel.z",
    "plant.quat.w", "plant.quat.x", "plant.quat.y", "plant.quat.z",
    "plant.euler.roll", "plant.euler.pitch", "plant.euler.yaw",
    "plant.omega.x", "plant.omega.y", "plant.omega.z",
    "plant.com.x", "plant.com.y", "plant.com.z",
    "plant.ball.x", "plant.ball.y", "plant.ball.z",
    "plant.rope.tension", "plant.rope.stretch",
)  # fmt: skip
"""Plant signals at t_k; ball and rope columns are NaN without payload (same header for every run)."""


def quaternion_to_euler(
    q: Sequence[float] | NDArray[np.float64],
) -> tuple[float, float, float]:
    """3-2-1 Euler angles (roll φ, pitch θ, yaw ψ) of a unit quaternion (w, x, y, z), body → NED (reference §1)."""
    # tolist() gives plain floats at once; iterating an ndarray would box every component as a numpy scalar
    w, x, y, z = np.asarray(q, dtype=np.float64).tolist()
    return _euler(w, x, y, z)


def _euler(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    n = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    w, x, y, z = w / n, x / n, y / n, z / n
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def fmu_inputs(plant_values: list[float]) -> list[float]:
    """The controller's 13 inputs (position, velocity, quaternion, ω: ``sim.master.INPUT_NAMES``) from the
    plant columns :meth:`RunLog.record_plant` returned: the master reuses those floats instead of reading the
    state's arrays again."""
    return plant_values[1:11] + plant_values[14:17]


CSV_FLOAT_FORMAT = g10.FORMAT
"""printf format of every CSV value (NaN is written ``nan``)."""
_CSV_BLOCK_ROWS = 256
"""Rows per formatting call: the block's working arrays stay in cache; the per-call cost is small beside it."""


class RunLog:
    """Preallocated per-step log: plant columns then every FMU Real output then every Integer output."""

    def __init__(
        self, n_rows: int, real_names: Sequence[str], integer_names: Sequence[str] = ()
    ) -> None:
        self.columns: list[str] = [*PLANT_COLUMNS, *real_names, *integer_names]
        if len(set(self.columns)) != len(self.columns):
            dup = sorted({c for c in self.columns if self.columns.count(c) > 1})
            raise ValueError(f"duplicate log columns: {dup}")
        self.data: NDArray[np.float64] = np.full((n_rows, len(self.columns)), np.nan)
        self.rows = 0
        self._n_plant = len(PLANT_COLUMNS)
        self._real = slice(self._n_plant, self._n_plant + len(real_names))
        self._int = slice(self._real.stop, self._real.stop + len(integer_names))

    def record_plant(self, k: int, state: PlantState) -> list[float]:
        """Log the plant columns of row k; returns them as floats (see :func:`fmu_inputs`)."""
        # One list assigned once: each small-array slice assignment costs ≈ 0.3 µs, a tolist() ≈ 0.1 µs.
        q = state.quaternion.tolist()
        values = [
            state.time,
            *state.position.tolist(),
            *state.velocity.tolist(),
            *q,
            *_euler(*q),
            *state.omega.tolist(),
            *state.com_position.tolist(),
        ]
        ball = state.ball_position
        if ball is not None:
            values += [*ball.tolist(), state.rope_tension, state.rope_stretch]
        self.data[k, : len(values)] = values
        if k >= self.rows:
            self.rows = k + 1
        return values

    def record_fmu(
        self, k: int, reals: NDArray[np.float64], integers: NDArray[np.int32] | None
    ) -> None:
        row = self.data[k]
        row[self._real] = reals
        if integers is not None:
            row[self._int] = integers

    def column(self, name: str) -> NDArray[np.float64]:
        return self.data[: self.rows, self.columns.index(name)]

    def as_dict(self) -> dict[str, NDArray[np.float64]]:
        filled = self.data[: self.rows]
        return {name: filled[:, i] for i, name in enumerate(self.columns)}

    def write_csv(self, path: Path) -> None:
        """The filled rows as CSV, every value ``%.10g`` (the format of the files before the log was sped up),
        formatted by :func:`sim.g10.format_rows` (numpy; CPython's ``%`` for the few values it leaves)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        rows = self.data[: self.rows]
        with tmp.open("wb") as fh:
            fh.write((",".join(self.columns) + "\n").encode("utf-8"))
            for start in range(0, rows.shape[0], _CSV_BLOCK_ROWS):
                fh.write(g10.format_rows(rows[start : start + _CSV_BLOCK_ROWS]))
        tmp.replace(path)
