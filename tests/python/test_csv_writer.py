"""sim.run.csv_writer: which formatter writes the log, and what a failure of the compiled one looks like."""

from __future__ import annotations

import logging
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from sim.run import csv_writer
from sim.run.log import RunLog

COLUMNS = ["a", "b", "c"]
ROWS = np.array([[1.5, -0.0, np.nan], [1e-7, 12345678905.0, 1 / 3]])
TEXT = b"a,b,c\n1.5,-0,nan\n1e-07,1.23456789e+10,0.3333333333\n"


@pytest.fixture(autouse=True)
def fresh_lookup() -> Iterator[None]:
    csv_writer.program.cache_clear()
    yield
    csv_writer.program.cache_clear()


def test_the_built_program_writes_the_log(tmp_path: Path) -> None:
    assert csv_writer.program() == csv_writer.BUILT_PROGRAM, "make flight-csv"
    csv_writer.write(tmp_path / "x.csv", COLUMNS, ROWS)
    assert (tmp_path / "x.csv").read_bytes() == TEXT


def test_without_the_program_numpy_writes_the_same_bytes_and_says_how_to_build_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.delenv(csv_writer.PROGRAM_ENV, raising=False)
    monkeypatch.setattr(csv_writer, "BUILT_PROGRAM", tmp_path / "no-such-program")
    with caplog.at_level(logging.WARNING, logger="sim.run.csv_writer"):
        csv_writer.write(tmp_path / "x.csv", COLUMNS, ROWS)
        csv_writer.write(tmp_path / "y.csv", COLUMNS, ROWS)
    assert (tmp_path / "x.csv").read_bytes() == TEXT
    assert (tmp_path / "y.csv").read_bytes() == TEXT
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 1 and "make flight-csv" in warnings[0]


def test_a_named_program_that_is_not_executable_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(csv_writer.PROGRAM_ENV, str(tmp_path / "missing"))
    with pytest.raises(csv_writer.CsvWriteError, match=csv_writer.PROGRAM_ENV):
        csv_writer.write(tmp_path / "x.csv", COLUMNS, ROWS)


def test_a_failing_writer_raises_with_its_message_and_keeps_the_old_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(csv_writer.PROGRAM_ENV, "/bin/false")
    log = RunLog(2, ["r"])
    log.record_fmu(0, np.array([1.0]), None)
    log.rows = 1
    out = tmp_path / "run.csv"
    out.write_bytes(b"the previous run\n")
    with pytest.raises(csv_writer.CsvWriteError, match="exit status 1"):
        log.write_csv(out)
    assert out.read_bytes() == b"the previous run\n"
    assert not out.with_suffix(".csv.tmp").exists()


def test_rows_that_do_not_match_the_header_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="3 columns"):
        csv_writer.write(tmp_path / "x.csv", COLUMNS, np.zeros((2, 4)))


def test_the_program_explains_bad_input() -> None:
    exe = str(csv_writer.BUILT_PROGRAM)
    ragged = b"a,b\n" + np.zeros(3).tobytes()
    bad = subprocess.run([exe, "2", "/dev/null"], input=ragged, capture_output=True)
    assert bad.returncode == 1
    assert b"not a whole number of rows of 2 float64" in bad.stderr
    wrong = subprocess.run([exe, "3", "/dev/null"], input=ragged, capture_output=True)
    assert b"the header names 2 columns, the rows have 3" in wrong.stderr
    usage = subprocess.run([exe, "x"], capture_output=True)
    assert usage.returncode == 2 and b"usage: flight-csv" in usage.stderr
