"""Writes the master's log as CSV, every value ``%.10g``: by the compiled ``flight-csv`` program when it is built,
else by :mod:`sim.run.g10` (numpy), byte for byte the same text.

``flight-csv`` (the Rust crate ``sim/flight-csv``, built by ``make flight-csv`` and every target that flies) formats
a mission's 335 400 values in a few milliseconds, ≈ 10× faster than ``sim.run.g10``: enough to keep the whole log within
5 % of a nominal mission (issue 10, ``docs/performance.md``). It reads the header line and the rows as raw float64
on stdin. A machine without it (a cluster worker with only the Python package, say) still writes the same files,
slower; the first such write logs a warning that says how to build it.
"""

from __future__ import annotations

import logging
import subprocess
from functools import cache
from pathlib import Path
from typing import IO, cast

import numpy as np
from numpy.typing import NDArray

from sim.programs import RELEASE_DIR, workspace_program
from sim.run import g10

FORMAT = g10.FORMAT
"""printf format of every value (NaN is written ``nan``)."""
PROGRAM_ENV = "FUNNEL_MRAC_FLIGHT_CSV"
"""Environment variable naming the ``flight-csv`` program to use instead of the workspace's release build."""
BUILT_PROGRAM = RELEASE_DIR / "flight-csv"
_BLOCK_ROWS = 256
"""Rows per :func:`sim.run.g10.format_rows` call when that writer is used: its working arrays stay in cache."""

log = logging.getLogger("sim.run.csv_writer")


class CsvWriteError(RuntimeError):
    """``flight-csv`` failed; its message says why."""


@cache
def program() -> Path | None:
    """The ``flight-csv`` to run, or None (with one warning) when there is none."""
    exe = workspace_program(PROGRAM_ENV, BUILT_PROGRAM, CsvWriteError)
    if exe is None:
        log.warning(
            "%s is not built: flight logs are written by sim.run.g10 (same bytes, ≈ 10× slower); "
            "build it with `make flight-csv` (cargo build --release -p funnel-mrac-flight-csv)",
            BUILT_PROGRAM,
        )
    return exe


def write(path: Path, columns: list[str], rows: NDArray[np.float64]) -> None:
    """``rows`` (n, len(columns)) under a header line of ``columns``, written to ``path`` (replaced if it exists)."""
    if rows.ndim != 2 or rows.shape[1] != len(columns):
        raise ValueError(
            f"{rows.shape} rows do not match the {len(columns)} columns of {path}"
        )
    header = (",".join(columns) + "\n").encode("utf-8")
    exe = program()
    if exe is None:
        with path.open("wb") as fh:
            fh.write(header)
            for start in range(0, rows.shape[0], _BLOCK_ROWS):
                fh.write(g10.format_rows(rows[start : start + _BLOCK_ROWS]))
        return
    values = np.ascontiguousarray(rows, dtype="<f8")
    proc = subprocess.Popen(
        [str(exe), str(len(columns)), str(path)],
        stdin=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    stdin, stderr = cast(IO[bytes], proc.stdin), cast(IO[bytes], proc.stderr)
    try:
        with stdin:
            stdin.write(header)
            if values.size:
                stdin.write(values.data.cast("B"))
    except BrokenPipeError:  # it stopped reading: its exit status and message say why
        pass
    # (it writes to stderr only when it stops, a few lines: no pipe fills while we write)
    err = stderr.read()
    stderr.close()
    if proc.wait() != 0:
        why = err.decode("utf-8", "replace").strip() or f"exit status {proc.returncode}"
        raise CsvWriteError(f"writing {path} failed: {why}")
