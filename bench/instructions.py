"""Instructions per controller tick, counted by valgrind's callgrind: a figure the machine's load cannot move.

Wall-clock figures on a shared machine wander by 2× between runs; callgrind counts the instructions executed,
the same for the same binary and inputs. One harness run per controller (one timed sample, no warm-up) is
counted; the inclusive instruction counts of the C-ABI entry points are divided by the number of
``fmi2DoStep`` calls, and that of ``Controller::step`` by its number of calls, both read from callgrind's call
records.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

MISSION_TICKS = 4300
LATENCY_TICKS = (1, 2)
"""Latency compensation is counted for the funnel law at these latencies, in 5-ms ticks."""
TICK = 0.005


def latency_key(ticks: int) -> str:
    """The ``instructions_per_tick`` entry of the funnel law with ``ticks`` ticks of latency compensation."""
    return f"funnel, latency {ticks} tick{'s' if ticks > 1 else ''}"


C_ABI_FUNCTIONS = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal", "fmi2GetInteger")
CORE_STEP = "funnel_mrac::controller::Controller::step"
_NAMED = re.compile(r"^c?fn=\((\d+)\)(?: (.*))?$")


def available() -> bool:
    return shutil.which("valgrind") is not None


@dataclass(frozen=True)
class Calls:
    """Calls made to one function and the instructions executed inside them (callees included)."""

    calls: int
    inclusive: int

    @property
    def per_call(self) -> float:
        return self.inclusive / self.calls


def calls_by_function(callgrind_out: Path) -> dict[str, Calls]:
    """Every called function's call count and inclusive instructions, from callgrind's call records.

    Each ``calls=N …`` line is followed by the inclusive cost of those N calls at that call site; summing them
    by callee name merges the FMU's and the harness's copies of the same core function.
    """
    names: dict[str, str] = {}
    calls: dict[str, int] = defaultdict(int)
    inclusive: dict[str, int] = defaultdict(int)
    callee: str | None = None
    lines = callgrind_out.read_text().splitlines()
    for i, line in enumerate(lines):
        m = _NAMED.match(line)
        if m:
            ident, name = m.group(1), m.group(2)
            if name:
                names[ident] = name
            if line.startswith("cfn="):
                callee = names.get(ident, f"#{ident}")
            continue
        if line.startswith("calls=") and callee is not None and i + 1 < len(lines):
            calls[callee] += int(line[len("calls=") :].split()[0])
            inclusive[callee] += int(lines[i + 1].split()[1])
    return {f: Calls(calls[f], inclusive[f]) for f in calls}


def count_kind(
    harness: Path,
    fmu: Path,
    kind: str,
    work: Path,
    ticks: int = MISSION_TICKS,
    latency: float = 0.0,
) -> dict[str, float]:
    """Instructions per tick: each C-ABI call, their sum, and the core ``Controller::step``; ``latency`` (s) is the
    FMU's parameter of that name (latency compensation; 0 leaves it unset)."""
    work.mkdir(parents=True, exist_ok=True)
    out_file = work / f"callgrind-{kind}-latency{latency:g}.out"
    proc = subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out_file}",
            str(harness),
            "--fmu",
            str(fmu),
            "--samples",
            "1",
            "--warmup",
            "0",
            "--kinds",
            kind,
            "--ticks",
            str(ticks),
            # One pass more would change the calls per tick the counts are divided by.
            "--no-thrusts-only",
            "--latency",
            repr(latency),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise RuntimeError(
            f"callgrind run of the harness failed: {proc.stderr[-2000:]}"
        )
    counts = calls_by_function(out_file)
    missing = [f for f in (*C_ABI_FUNCTIONS, CORE_STEP) if f not in counts]
    if missing:
        raise RuntimeError(f"{out_file}: no calls recorded to {missing}")
    ticks_through_fmu = counts["fmi2DoStep"].calls
    # fmi2SetReal also feeds the first measurement at each initialization: count it per tick, not per call.
    per_tick = {f: counts[f].inclusive / ticks_through_fmu for f in C_ABI_FUNCTIONS}
    return {
        **per_tick,
        "c_abi_tick": sum(per_tick.values()),
        "core_step": counts[CORE_STEP].per_call,
        "ticks_through_fmu": ticks_through_fmu,
        "core_steps": counts[CORE_STEP].calls,
    }
