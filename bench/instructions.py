"""Instructions per controller tick, counted by valgrind's callgrind: a figure the machine's load cannot move.

Wall-clock figures on a shared machine wander by 2× between runs; callgrind counts the instructions executed,
the same for the same binary and inputs. One harness run per controller (one timed sample, no warm-up) is
counted, and the inclusive instruction counts of the C-ABI entry points and of ``Controller::step`` are divided
by the number of ticks that went through them.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

MISSION_TICKS = 4300
# c-abi-bench --samples 1 --warmup 0: the verification pass, one sample and the per-call breakdown pass.
FMU_PASSES = 3
# ... and the core crate steps the recording flight and the verification replay itself.
CORE_PASSES = FMU_PASSES + 2
C_ABI_FUNCTIONS = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal", "fmi2GetInteger")
CORE_STEP = "funnel_mrac::controller::Controller::step"
_LINE = re.compile(r"^\s*([\d,]+)\s+\([^)]*\)\s+\S*?:(\S+)\s")


def available() -> bool:
    return (
        shutil.which("valgrind") is not None
        and shutil.which("callgrind_annotate") is not None
    )


def inclusive_counts(callgrind_out: Path) -> dict[str, int]:
    """Inclusive instruction count of every function in a callgrind output file, by demangled name."""
    text = subprocess.run(
        [
            "callgrind_annotate",
            "--inclusive=yes",
            "--threshold=100",
            str(callgrind_out),
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    out: dict[str, int] = {}
    for line in text.splitlines():
        m = _LINE.match(line)
        if m:
            name = m.group(2)
            out[name] = out.get(name, 0) + int(m.group(1).replace(",", ""))
    return out


def count_kind(
    harness: Path, fmu_dir: Path, kind: str, work: Path, ticks: int = MISSION_TICKS
) -> dict[str, float]:
    """Instructions per tick: each C-ABI call, their sum, and the core ``Controller::step``."""
    work.mkdir(parents=True, exist_ok=True)
    out_file = work / f"callgrind-{kind}.out"
    proc = subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out_file}",
            str(harness),
            "--fmu-dir",
            str(fmu_dir),
            "--samples",
            "1",
            "--warmup",
            "0",
            "--kinds",
            kind,
            "--ticks",
            str(ticks),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise RuntimeError(
            f"callgrind run of the harness failed: {proc.stderr[-2000:]}"
        )
    counts = inclusive_counts(out_file)
    missing = [f for f in (*C_ABI_FUNCTIONS, CORE_STEP) if f not in counts]
    if missing:
        raise RuntimeError(f"{out_file}: no inclusive count for {missing}")
    per_call = {f: counts[f] / (ticks * FMU_PASSES) for f in C_ABI_FUNCTIONS}
    return {
        **per_call,
        "c_abi_tick": sum(per_call.values()),
        "core_step": counts[CORE_STEP] / (ticks * CORE_PASSES),
    }
