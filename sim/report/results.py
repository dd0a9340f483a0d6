"""The runs as the master wrote them (``<out>/<condition>/<controller>.csv`` + ``.json``), read back for the report.

Missing runs are None, never invented; a file that cannot be read is a :class:`ReportError` naming it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from sim.plant.airframe import DEFAULT_AIRFRAME, Airframe, AirframeError, load_airframe
from sim.report.metrics import ERROR
from sim.run.config import ALL_RUNS, Condition, ControllerName, parse_run_id
from sim.run.record import Divergence, RunRecord

FloatArray = NDArray[np.float64]


class ReportError(RuntimeError):
    """The results directory cannot be reported on (nothing there, or a file that cannot be read)."""


@dataclass
class RunData:
    """One run as written by the master: its columns and its JSON sidecar."""

    condition: Condition
    controller: ControllerName
    columns: dict[str, FloatArray]
    record: RunRecord
    csv_path: Path

    @property
    def run_id(self) -> str:
        return f"{self.condition}/{self.controller}"

    @property
    def diverged(self) -> bool:
        return self.record.diverged

    @property
    def divergence(self) -> Divergence | None:
        return self.record.divergence

    @property
    def failure_is_software(self) -> bool:
        d = self.record.divergence
        return d is not None and d.is_software

    @property
    def airframe(self) -> str:
        """The airframe the run flew (name or file, as given); runs written before airframes existed: the X8."""
        return str(self.record.config.get("airframe") or DEFAULT_AIRFRAME)

    def col(self, name: str) -> FloatArray:
        return self.columns[name]

    def has(self, name: str) -> bool:
        return name in self.columns

    @property
    def time(self) -> FloatArray:
        return self.columns["time"]

    def valid_error(self) -> tuple[FloatArray, FloatArray]:
        """(t, ‖e‖) without the rows where either is NaN (a diverged last row)."""
        t, e = self.time, self.col(ERROR)
        ok = np.isfinite(t) & np.isfinite(e)
        return t[ok], e[ok]


def read_csv(path: Path) -> dict[str, FloatArray]:
    """Columns of a master CSV by header name. Raises :class:`ReportError` naming the file on a bad file."""
    try:
        with path.open() as fh:
            header = fh.readline().strip()
            if not header:
                raise ReportError(f"{path} is empty (no header line); rerun the run")
            names = header.split(",")
            data = np.loadtxt(fh, delimiter=",", ndmin=2)
    except (OSError, ValueError) as exc:
        raise ReportError(f"cannot read {path}: {exc}; rerun the run") from exc
    if data.size and data.shape[1] != len(names):
        raise ReportError(
            f"{path}: {data.shape[1]} values per row but {len(names)} header names; rerun the run"
        )
    if not data.size:
        data = np.zeros((0, len(names)))
    return {n: data[:, i] for i, n in enumerate(names)}


def load_run(
    out_dir: Path, condition: Condition, controller: ControllerName
) -> RunData | None:
    """The run's CSV + sidecar, or None when it was not run."""
    csv_path = out_dir / condition / f"{controller}.csv"
    if not csv_path.is_file():
        return None
    return read_run(csv_path, condition, controller)


def read_run(
    csv_path: Path,
    condition: Condition | None = None,
    controller: ControllerName | None = None,
) -> RunData:
    """The run of a master CSV and its sidecar, wherever it lies; condition and controller default to what the
    sidecar records (``run`` = ``<condition>/<controller>``). Raises :class:`ReportError` naming the file."""
    json_path = csv_path.with_suffix(".json")
    if not json_path.is_file():
        raise ReportError(f"{csv_path} has no sidecar {json_path.name}; rerun the run")
    try:
        raw = json.loads(json_path.read_text())
        if not isinstance(raw, dict):
            raise ValueError("not a JSON object")
        record = RunRecord.from_json(raw)
    except (OSError, ValueError) as exc:  # json.JSONDecodeError is a ValueError
        raise ReportError(f"cannot read {json_path}: {exc}; rerun the run") from exc
    if condition is None or controller is None:
        try:
            condition, controller = parse_run_id(record.run)
        except ValueError as exc:
            raise ReportError(f"{json_path}: {exc}") from None
    return RunData(condition, controller, read_csv(csv_path), record, csv_path)


def load_runs(out_dir: Path) -> dict[str, RunData]:
    runs: dict[str, RunData] = {}
    for condition, controller in ALL_RUNS:
        run = load_run(out_dir, condition, controller)
        if run is not None:
            runs[run.run_id] = run
    return runs


def runs_airframe(runs: dict[str, RunData]) -> Airframe:
    """The one airframe every run flew (nominal, without the runs' plant-only overrides), for the report's
    thrust band and title; runs of different airframes in one directory are refused."""
    names = sorted({r.airframe for r in runs.values()}) or [DEFAULT_AIRFRAME]
    if len(names) > 1:
        raise ReportError(
            f"runs of different airframes ({', '.join(names)}) in one results directory; "
            "write each airframe's runs to its own --out"
        )
    try:
        return load_airframe(names[0])
    except AirframeError as exc:
        raise ReportError(f"cannot read the runs' airframe: {exc}") from exc


def thrust_band(af: Airframe) -> tuple[float, float]:
    """(thrust_min, thrust_max) in N shared by every motor of ``af`` (the band the claims and figures use)."""
    bands = {(m.thrust_min, m.thrust_max) for m in af.motors}
    if len(bands) > 1:
        raise ReportError(
            f"{af.path}: the motors have different thrust limits {sorted(bands)}; the report compares every "
            "motor with one band"
        )
    (band,) = bands
    return band
