"""The master's per-step log: one preallocated row per communication step, written once as CSV at the end.

Row k is (t_k, plant state at t_k, FMU outputs of doStep(t_k)): the error at t_k beside the u_k it caused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import NDArray

from sim.plant.exudyn_plant import PACKED_WIDTH, PACKED_WIDTH_WITH_BALL, PlantState
from sim.run import csv_writer

if TYPE_CHECKING:
    from typing_extensions import Buffer  # collections.abc.Buffer from Python 3.12 on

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


_TIME, _EULER, _OMEGA = (
    PLANT_COLUMNS.index(c) for c in ("time", "plant.euler.roll", "plant.omega.x")
)
# PlantState.packed is these columns without the Euler angles: time … quaternion, then omega … stretch
# (tests/python/test_runlog.py checks the two layouts against each other).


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


def euler_columns(
    quaternions: NDArray[np.float64],
) -> tuple[list[float], list[float], list[float]]:
    """:func:`quaternion_to_euler` of every row of an (n, 4) array, bit for bit: the arithmetic in numpy (the same
    IEEE operations in the same order), the clamp with Python's ``min``/``max`` semantics (NaN included) and the
    inverse trigonometry by ``math`` (numpy's SIMD ``arctan2``/``arcsin`` differ in the last bit)."""
    w, x, y, z = (np.ascontiguousarray(c) for c in quaternions.T)
    n = np.sqrt(w * w + x * x + y * y + z * z)
    n[n == 0.0] = 1.0  # ``or 1.0``: NaN stays NaN
    with np.errstate(invalid="ignore"):  # inf / inf is NaN, as in Python
        w, x, y, z = w / n, x / n, y / n, z / n
    s = 2.0 * (w * y - z * x)
    s = np.where(s < 1.0, s, 1.0)  # min(1.0, s)
    s = np.where(s > -1.0, s, -1.0)  # max(-1.0, ·)
    roll = list(
        map(
            math.atan2,
            (2.0 * (w * x + y * z)).tolist(),
            (1.0 - 2.0 * (x * x + y * y)).tolist(),
        )
    )
    pitch = list(map(math.asin, s.tolist()))
    yaw = list(
        map(
            math.atan2,
            (2.0 * (w * z + x * y)).tolist(),
            (1.0 - 2.0 * (y * y + z * z)).tolist(),
        )
    )
    return roll, pitch, yaw


def _stack(vectors: list[NDArray[np.float64]], width: int) -> NDArray[np.float64]:
    """The vectors as the rows of one (n, width) float64 matrix. bytes.join reads each vector's buffer directly
    (≈ 50 ns a vector against ≈ 150 ns in np.stack); PlantState.packed vectors are C-contiguous float64."""
    try:
        # numpy's stubs do not declare the buffer protocol of ndarray
        flat = np.frombuffer(b"".join(cast("list[Buffer]", vectors)), dtype=np.float64)
    except BufferError:
        return np.stack(vectors).astype(np.float64, copy=False)
    return flat.reshape(len(vectors), width)


CSV_FLOAT_FORMAT = csv_writer.FORMAT
"""printf format of every CSV value (NaN is written ``nan``)."""


class RunLog:
    """Preallocated per-step log: plant columns then every FMU Real output then every Integer output."""

    def __init__(
        self, n_rows: int, real_names: Sequence[str], integer_names: Sequence[str] = ()
    ) -> None:
        self.columns: list[str] = [*PLANT_COLUMNS, *real_names, *integer_names]
        if len(set(self.columns)) != len(self.columns):
            dup = sorted({c for c in self.columns if self.columns.count(c) > 1})
            raise ValueError(f"duplicate log columns: {dup}")
        self._data: NDArray[np.float64] = np.full((n_rows, len(self.columns)), np.nan)
        self._pending_k: list[int] = []
        self._pending: list[PlantState] = []
        self.rows = 0
        self._n_plant = len(PLANT_COLUMNS)
        self._real = slice(self._n_plant, self._n_plant + len(real_names))
        self._int = slice(self._real.stop, self._real.stop + len(integer_names))
        # The FMU writes its outputs of step k straight into row k (real_address, integer_address): Integers
        # into an int32 block of their own, copied into the float log for the rows committed (commit_fmu).
        self._ints: NDArray[np.int32] = np.zeros(
            (n_rows, len(integer_names)), dtype=np.int32
        )
        self._fmu_rows: list[int] = []
        self._fmu_filled = 0
        self._row_bytes = self._data.strides[0]
        self._real_base = (
            self._data.ctypes.data + self._real.start * self._data.itemsize
        )
        self._int_base = self._ints.ctypes.data
        self._int_row_bytes = self._ints.strides[0]
        self._real_rows = self._data[:, self._real]

    def record_plant(self, k: int, state: PlantState) -> None:
        """Log the plant columns of row k.

        Only the state is kept here (its arrays are fresh copies, :class:`sim.plant.exudyn_plant.PlantState`); the
        columns are filled from all kept states at once when the data is first read (:attr:`data`): a per-step row of
        Python floats with its Euler angles cost ≈ 5 µs a step, the batch ≈ 1 µs a row."""
        self._pending_k.append(k)
        self._pending.append(state)
        if k >= self.rows:
            self.rows = k + 1

    def real_address(self, k: int) -> int:
        """Address of row k's FMU Real outputs: fmi2GetReal writes them there (in ``real_names`` order)."""
        return self._real_base + k * self._row_bytes

    def integer_address(self, k: int) -> int:
        """Address of row k's Integer outputs (int32, in ``integer_names`` order), for fmi2GetInteger."""
        return self._int_base + k * self._int_row_bytes

    def fmu_reals(self, k: int) -> NDArray[np.float64]:
        """Row k's Real outputs (a view)."""
        row: NDArray[np.float64] = self._real_rows[k]
        return row

    def commit_fmu(self, k: int) -> None:
        """Row k's outputs are complete (written at :meth:`real_address` / :meth:`integer_address`)."""
        self._fmu_rows.append(k)

    def discard_fmu(self, k: int) -> None:
        """Row k's outputs are not to be trusted (the call writing them failed): NaN, as if never written."""
        self._real_rows[k] = np.nan
        self._ints[k] = 0

    def record_fmu(
        self, k: int, reals: NDArray[np.float64], integers: NDArray[np.int32] | None
    ) -> None:
        """Log row k's outputs from arrays (a master that does not let the FMU write into the log)."""
        self._real_rows[k] = reals
        if integers is not None:
            self._ints[k] = integers
        self.commit_fmu(k)

    @property
    def data(self) -> NDArray[np.float64]:
        """The (rows allocated, columns) log; rows not recorded are NaN."""
        if self._pending:
            self._fill_plant()
        if self._fmu_filled != len(self._fmu_rows):
            self._fill_fmu()
        return self._data

    def _fill_fmu(self) -> None:
        # only the rows committed since the last fill: `data` may be read during a run as well as at its end
        new = self._fmu_rows[self._fmu_filled :]
        self._data[new, self._int] = self._ints[new]
        self._fmu_filled = len(self._fmu_rows)

    def _fill_plant(self) -> None:
        ks, states = self._pending_k, self._pending
        self._pending_k, self._pending = [], []
        packed = [st.pack() for st in states]
        widths = {p.shape[0] for p in packed}
        if (
            len(widths) > 1
        ):  # with and without ball (no master does this): each kind on its own
            for width in widths:
                chosen = [i for i, p in enumerate(packed) if p.shape[0] == width]
                self._pending_k = [ks[i] for i in chosen]
                self._pending = [states[i] for i in chosen]
                self._fill_plant()
            return
        width = widths.pop() if widths else PACKED_WIDTH
        if width not in (PACKED_WIDTH, PACKED_WIDTH_WITH_BALL) or any(
            p.dtype != np.float64 or not p.flags.c_contiguous for p in packed[:1]
        ):
            raise ValueError(f"plant states of {width} values: not a PlantState.packed")
        block = _stack(packed, width)
        in_order = ks == list(range(len(ks)))
        rows = self._data[: len(ks)] if in_order else self._data[ks]
        rows[:, _TIME:_EULER] = block[:, :_EULER]
        rows[:, _EULER], rows[:, _EULER + 1], rows[:, _EULER + 2] = euler_columns(
            block[:, 7:11]
        )
        rows[:, _OMEGA : _OMEGA + width - _EULER] = block[:, _EULER:]
        if not in_order:
            self._data[ks] = rows

    def column(self, name: str) -> NDArray[np.float64]:
        return self.data[: self.rows, self.columns.index(name)]

    def as_dict(self) -> dict[str, NDArray[np.float64]]:
        filled = self.data[: self.rows]
        return {name: filled[:, i] for i, name in enumerate(self.columns)}

    def write_csv(self, path: Path) -> None:
        """The filled rows as CSV, every value ``%.10g`` (the format of the files before the log was sped up), by
        :func:`sim.run.csv_writer.write`; the file appears complete or not at all."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        try:
            csv_writer.write(tmp, self.columns, self.data[: self.rows])
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        tmp.replace(path)
