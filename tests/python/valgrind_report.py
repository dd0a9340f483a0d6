"""The verdict of `make memcheck-py`: valgrind memcheck's XML reports of the Python suites, read back.

The FMU runs inside CPython there, beside numpy, exudyn and libcosim, whose own memcheck noise is suppressed
(tests/python/valgrind-python.supp) or merely counted here. What fails the target is an error that touches the
FMU: a memory error (invalid read, write or free, a mismatched free, overlapping copy, uninitialised value)
with a frame in ``FunnelMRAC.so``, whoever called it. Leaks are not judged here (CPython never frees its
interned objects at exit; `make memcheck` judges the FMU's leaks under its own driver).

Usage: python tests/python/valgrind_report.py REPORT.xml... (exit 1 when an error touches the FMU).
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

FMU_OBJECT = "FunnelMRAC.so"
"""The FMU's shared library, by file name: fmpy and libcosim load it from a fresh extraction folder each time."""
MEMORY_ERRORS = frozenset(
    {
        "InvalidRead",
        "InvalidWrite",
        "InvalidFree",
        "MismatchedFree",
        "InvalidJump",
        "Overlap",
        "InvalidMemPool",
        "UninitCondition",
        "UninitValue",
        "SyscallParam",
        "ClientCheck",
        "FishyValue",
    }
)
"""memcheck's error kinds other than leaks (valgrind's docs/internals/xml-output-protocol4.txt)."""


@dataclass(frozen=True)
class Frame:
    obj: str
    fn: str

    @property
    def in_fmu(self) -> bool:
        return Path(self.obj).name == FMU_OBJECT


@dataclass(frozen=True)
class Error:
    kind: str
    what: str
    frames: tuple[Frame, ...]

    @property
    def touches_fmu(self) -> bool:
        return self.kind in MEMORY_ERRORS and any(f.in_fmu for f in self.frames)

    def top(self) -> str:
        """The first frame's object, where the error was detected (``?`` when valgrind gave none)."""
        return Path(self.frames[0].obj).name if self.frames else "?"


@dataclass
class Report:
    files: int = 0
    commands: Counter[str] = field(default_factory=Counter)
    """The programs valgrind ran (the suite, and each child it traced: fmpy, fmutool, …) → reports."""
    errors: list[Error] = field(default_factory=list)
    leaks: int = 0
    """Leak records (not judged here; the summary reports how many there were)."""
    suppressed: Counter[str] = field(default_factory=Counter)
    """Suppression name → how many errors it hid."""
    fmu_frames: int = 0
    """Frames in the FMU over every error (none should be a memory error's)."""

    def fmu_errors(self) -> list[Error]:
        return [e for e in self.errors if e.touches_fmu]

    def summary(self) -> str:
        kinds = Counter(e.kind for e in self.errors)
        tops = Counter(e.top() for e in self.errors)
        lines = [
            f"valgrind memcheck: {self.files} process report(s); "
            f"{len(self.errors)} unsuppressed error(s), "
            f"{sum(self.suppressed.values())} suppressed ({len(self.suppressed)} suppression(s) used), "
            f"{self.leaks} leak record(s) not judged",
            f"  processes: {dict(self.commands.most_common())}",
            f"  by kind: {dict(kinds.most_common()) or '{}'}",
            f"  by first frame's object: {dict(tops.most_common(8)) or '{}'}",
            f"  frames in {FMU_OBJECT} over all errors: {self.fmu_frames}; "
            f"memory errors with a frame in {FMU_OBJECT}: {len(self.fmu_errors())}",
        ]
        for e in self.fmu_errors()[:20]:
            stack = " < ".join(
                f"{f.fn or '?'} ({Path(f.obj).name})" for f in e.frames[:8]
            )
            lines.append(f"  FMU {e.kind}: {e.what}\n    {stack}")
        return "\n".join(lines)


def _frames(stack: ET.Element | None) -> tuple[Frame, ...]:
    if stack is None:
        return ()
    return tuple(
        Frame(f.findtext("obj") or "", f.findtext("fn") or "")
        for f in stack.findall("frame")
    )


def read(paths: list[Path]) -> Report:
    """Every error and suppression count of the given XML reports (one per traced process)."""
    report = Report()
    for path in paths:
        text = path.read_text(errors="replace")
        # One document per process image: a process that exec'd another program (a console script's Python)
        # leaves its document open and the new image starts one in the same file. Only the last must be whole.
        documents = ["<?xml" + d for d in text.split("<?xml")[1:]]
        for i, document in enumerate(documents):
            if "</valgrindoutput>" not in document:
                if i == len(documents) - 1:
                    raise ValueError(
                        f"{path}: the valgrind report is truncated (the process was killed?); "
                        "re-run `make memcheck-py`"
                    )
                cut = document.rfind("</error>")
                document = (
                    document[: cut + len("</error>")] if cut >= 0 else document
                ) + "</valgrindoutput>"
            _read_document(report, document)
    return report


def _read_document(report: Report, text: str) -> None:
    root = ET.fromstring(text)
    report.files += 1
    for err in root.findall("error"):
        kind = err.findtext("kind") or "?"
        if kind.startswith("Leak_"):
            report.leaks += 1
            continue
        what = err.findtext("what") or err.findtext("xwhat/text") or ""
        frames = tuple(
            frame for stack in err.findall("stack") for frame in _frames(stack)
        )
        e = Error(kind, what, frames)
        report.errors.append(e)
        report.fmu_frames += sum(f.in_fmu for f in frames)
    for pair in root.findall("suppcounts/pair"):
        name = pair.findtext("name") or "?"
        report.suppressed[name] += int(pair.findtext("count") or 0)
    argv = root.find("args/argv")
    words = [] if argv is None else [w.text or "" for w in argv]
    report.commands[" ".join(Path(w).name[:40] for w in words[:3])] += 1


def main(argv: list[str]) -> int:
    paths = [Path(a) for a in argv]
    if not paths:
        print(
            "usage: valgrind_report.py REPORT.xml... (valgrind --xml=yes output)",
            file=sys.stderr,
        )
        return 2
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        print(f"no such valgrind report: {', '.join(missing)}", file=sys.stderr)
        return 2
    try:
        report = read(paths)
    except (ValueError, ET.ParseError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(report.summary())
    if report.files == 0:
        print("error: no valgrind report had any content", file=sys.stderr)
        return 2
    return 1 if report.fmu_errors() else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
