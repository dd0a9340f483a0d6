"""`make memcheck-py`'s verdict (tests/python/valgrind_report.py) on valgrind XML reports made up here: a memory
error with a frame in the FMU fails, noise elsewhere and leaks do not, a truncated report is refused."""

from __future__ import annotations

from pathlib import Path

import pytest
from valgrind_report import main, read


def _report(errors: str, complete: bool = True) -> str:
    head = (
        '<?xml version="1.0"?>\n<valgrindoutput><protocolversion>4</protocolversion>'
        "<args><vargv><exe>/usr/bin/valgrind</exe></vargv><argv><exe>/venv/bin/python</exe>"
        "<arg>-m</arg><arg>pytest</arg></argv></args>"
    )
    tail = (
        "<suppcounts><pair><count>7</count><name>cpython-uninitialised-value</name></pair></suppcounts>"
        "</valgrindoutput>"
    )
    return head + errors + (tail if complete else "")


def _error(kind: str, *objs: str) -> str:
    frames = "".join(
        f"<frame><obj>{o}</obj><fn>f{i}</fn></frame>" for i, o in enumerate(objs)
    )
    return f"<error><kind>{kind}</kind><what>{kind} of size 8</what><stack>{frames}</stack></error>"


FMU = "/tmp/fmpy-x/binaries/linux64/FunnelMRAC.so"
PYTHON = "/usr/lib/libpython3.11.so.1.0"


@pytest.mark.parametrize(
    ("errors", "code"),
    [
        (_error("UninitCondition", "/venv/numpy/core/_multiarray.so", PYTHON), 0),
        (
            _error("Leak_DefinitelyLost", FMU, PYTHON),
            0,
        ),  # leaks: `make memcheck`'s business
        (
            _error("InvalidRead", "/lib/libc.so.6", FMU, PYTHON),
            1,
        ),  # the FMU below libc's frame still counts
        (_error("InvalidFree", FMU), 1),
        (_error("UninitValue", FMU, PYTHON), 1),
    ],
)
def test_only_a_memory_error_in_an_fmu_frame_fails(
    errors: str, code: int, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    xml = tmp_path / "1.xml"
    xml.write_text(_report(errors))
    assert main([str(xml)]) == code
    out = capsys.readouterr().out
    assert "1 process report(s)" in out and "7 suppressed" in out
    assert read([xml]).commands == {"python -m pytest": 1}


def test_a_truncated_or_missing_report_is_refused(tmp_path: Path) -> None:
    xml = tmp_path / "2.xml"
    xml.write_text(_report(_error("InvalidRead", FMU), complete=False))
    assert main([str(xml)]) == 2
    assert main([str(tmp_path / "absent.xml")]) == 2
    assert main([]) == 2


def test_a_process_that_exec_d_leaves_two_documents_and_both_count(
    tmp_path: Path,
) -> None:
    xml = tmp_path / "3.xml"
    # the first image's document stops where exec replaced it; the second is whole
    first = _report(_error("InvalidWrite", FMU), complete=False)
    xml.write_text(first + _report(_error("UninitCondition", PYTHON)))
    report = read([xml])
    assert report.files == 2 and [e.kind for e in report.errors] == [
        "InvalidWrite",
        "UninitCondition",
    ]
    assert main([str(xml)]) == 1
