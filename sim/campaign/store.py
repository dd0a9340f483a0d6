"""A campaign's results on disk: ``<out>/campaigns/<name>/``.

* ``runs.parquet/`` — a Parquet *dataset*: one small part file per finished run, written (to a temporary name, then
  renamed) the moment its task finishes. A Parquet file cannot be appended to in place (its footer, holding the
  schema and row-group index, is written last), so rows are appended as parts and combined on read
  (:func:`read_runs`, one table, the last row per ``run_id`` kept). A killed campaign loses at most the runs in
  flight; every part on disk is complete.
* ``spec.json`` (the spec as read), ``hashes.json`` (FMU and gains SHA-256), ``series/<run_id>.parquet``
  (``--keep-series``), then ``summary.md``, ``summary.json`` and ``figures/``.
* A write that fails (a full filesystem, a read-only or unwritable directory) raises :class:`ResultsNotWritable`
  naming the file and what to do; the part being written is removed, every part already renamed into place stays
  complete and readable, and a rerun resumes from them.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from sim.campaign.scenario import FIELDS

STATUSES = ("completed", "diverged", "plant_failure", "error")
FINISHED = frozenset({"completed", "diverged"})
"""Statuses a resumed campaign skips; an ``error`` (a software failure) and a ``plant_failure`` (the instrument
failed, not the controller: a newer plant may fly it) are tried again."""

_F, _I, _S = pa.float64(), pa.int64(), pa.string()
SCHEMA = pa.schema(
    [
        ("run_id", _S),
        ("campaign", _S),
        ("controller", _S),
        ("gains", _S),
        ("gains_sha256", _S),
        ("fmu_sha256", _S),
        ("scenario_id", _S),
        ("point", _I),
        ("replicate", _I),
        ("set", _S),
        ("generation", _I),
        ("candidate", _I),
        ("sc.airframe", _S),  # null = the X8 (campaigns before airframes existed)
        *[(f"sc.{k}", _I if f.kind is int else _F) for k, f in FIELDS.items()],
        ("status", _S),
        ("cause", _S),
        ("stop_time", _F),
        ("message", _S),
        (
            "plant_retries",
            _I,
        ),  # null in campaigns before the plant's rescue of failed steps
        ("rms_e", _F),
        ("max_e", _F),
        ("l2_e", _F),
        ("rms_user_e", _F),
        ("rms_true_e", _F),
        ("rms_mission_e", _F),
        ("min_H", _F),
        ("c5_margin_min", _F),
        ("c5_violations", _I),
        ("saturated_fraction", _F),
        ("saturated_fraction_after_transient", _F),
        ("max_rope_tension", _F),
        ("t_end", _F),
        ("steps", _I),
        ("run_wall_time", _F),
        ("task_wall_time", _F),
        ("task_cpu_time", _F),
        ("worker", _S),
        ("fmu_extractions", _I),
        ("finished_at", _F),
    ]
)
"""Every row has every column (null where it does not apply, e.g. metrics of a run refused at initialisation)."""


def campaign_dir(out: Path, name: str) -> Path:
    return out / "campaigns" / name


class ResultsNotWritable(RuntimeError):
    """A campaign's results could not be written to ``path``: the rows already stored are kept."""

    def __init__(self, path: Path, exc: OSError) -> None:
        code = errno.errorcode.get(exc.errno or 0, "")
        if exc.errno == errno.ENOSPC:
            hint = "the filesystem is full: free space there, or give another --out"
        elif exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
            hint = "the results directory is not writable: make it writable, or give another --out"
        else:
            hint = "check the results directory, or give another --out"
        super().__init__(
            f"cannot write {path}: {exc.strerror or exc} ({code or exc.errno}); {hint}. Every run stored "
            "before this one is kept, and running the same command again resumes from them"
        )
        self.path = path
        self.errno = exc.errno


@contextlib.contextmanager
def writing(path: Path, tmp: Path | None = None) -> Iterator[None]:
    """Turn an OSError while writing ``path`` (or the file the error names) into :class:`ResultsNotWritable`,
    removing the half-written ``tmp``."""
    try:
        yield
    except OSError as exc:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        named = exc.filename if isinstance(exc.filename, str) else None
        raise ResultsNotWritable(
            path if tmp is not None or named is None else Path(named), exc
        ) from exc


def _cell(value: Any, typ: pa.DataType) -> Any:
    if value is None:
        return None
    if typ == _S:
        return str(value)
    if typ == _I:
        return int(value)
    v = float(value)
    return None if math.isnan(v) else v


def row_table(row: Mapping[str, Any]) -> pa.Table:
    extra = sorted(k for k in row if k not in SCHEMA.names and not k.startswith("_"))
    if extra:
        raise KeyError(f"row has columns the schema lacks: {extra}")
    cols = {f.name: [_cell(row.get(f.name), f.type)] for f in SCHEMA}
    return pa.Table.from_pydict(cols, schema=SCHEMA)


class RunStore:
    def __init__(self, directory: Path) -> None:
        self.dir = directory
        self.parts = directory / "runs.parquet"
        self.series = directory / "series"
        with writing(self.parts):
            self.parts.mkdir(parents=True, exist_ok=True)

    def append(self, row: Mapping[str, Any]) -> Path:
        row = {**row, "finished_at": time.time()}
        table = row_table(row)
        name = f"part-{row['run_id']}-{time.time_ns()}.parquet"
        tmp = self.parts / f".{name}.tmp"
        final = self.parts / name
        # the series first: a row on disk always has the series it promises
        series = row.get("_series")
        if series is not None:
            target = self.series / f"{row['run_id']}.parquet"
            stmp = self.series / f".{row['run_id']}.tmp"
            with writing(target, stmp):
                self.series.mkdir(exist_ok=True)
                t = pa.table({k: np.asarray(v, dtype=float) for k, v in series.items()})
                pq.write_table(t, stmp)
                stmp.replace(target)
        with writing(final, tmp):
            pq.write_table(table, tmp)
            tmp.replace(final)
        return final

    def read(self) -> pa.Table:
        return read_runs(self.parts)

    def finished_ids(self) -> set[str]:
        t = self.read()
        ids = t.column("run_id").to_pylist()
        st = t.column("status").to_pylist()
        return {i for i, s in zip(ids, st, strict=True) if s in FINISHED}

    def write_json(self, name: str, data: Any) -> Path:
        p = self.dir / name
        tmp = self.dir / f".{name}.tmp"
        with writing(p, tmp):
            tmp.write_text(
                json.dumps(data, indent=2, sort_keys=True, default=str) + "\n"
            )
            tmp.replace(p)
        return p


def read_runs(parts: Path) -> pa.Table:
    """All parts as one table; the last row per run_id (by ``finished_at``) wins, e.g. a retried error."""
    files = sorted(p for p in parts.glob("part-*.parquet"))
    if not files:
        return SCHEMA.empty_table()
    t = pa.concat_tables([pq.read_table(f, schema=SCHEMA) for f in files])
    order = np.argsort(
        np.asarray(t.column("finished_at").to_pylist(), dtype=float), kind="stable"
    )
    t = t.take(pa.array(order))
    ids = t.column("run_id").to_pylist()
    last = {rid: i for i, rid in enumerate(ids)}
    return t.take(pa.array(sorted(last.values())))


def rows(table: pa.Table) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = table.to_pylist()
    return out
