"""The FMU at the end of its host's life (issue 25: a pytest run once aborted at exit with "corrupted
double-linked list" after every test had passed).

Each case is a fresh CPython that loads the FMU through fmpy and ends in a way a careless host does: instances
never freed at interpreter exit, threads still stepping (and logging) while the interpreter finalises and the
library's finaliser runs, the library closed (dlclose) and opened again, and closed under a live instance.
Each runs once with the FMI 2.0 FMU and once with the FMI 3.0 one (the same library: its fmi3* exports have their
own logger callback and instantiation, and count their instances as live the same way). The process must exit 0
with nothing from glibc's heap checks on stderr. `make memcheck-py` runs these too,
under valgrind, where an invalid read, write or free in the FMU's frames fails the run even when glibc does
not notice.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from fmu_harness import SLOWDOWN

CHILD = r"""
import os, sys, threading, time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

fmu, case = sys.argv[1], sys.argv[2]
md = read_model_description(fmu, validate=False)
fmi3 = md.fmiVersion.startswith("3.")
unzipped = extract(fmu)
ident = md.coSimulation.modelIdentifier
categories = [c.name for c in md.logCategories]
vr = {v.name: v.valueReference for v in md.modelVariables}
measurement = [vr[n] for n in ("pos.x", "pos.z", "quat.w")]


def loaded(name):
    # fmpy's default logger prints each message from Python: every callback needs the interpreter
    Slave = FMU3Slave if fmi3 else FMU2Slave
    s = Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=ident, instanceName=name)
    s.instantiate(loggingOn=True)
    return s


def initialised(s):
    if fmi3:
        s.enterInitializationMode(startTime=0.0)
        s.setFloat64(measurement, [0.03, -0.05, 1.0])
    else:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal(measurement, [0.03, -0.05, 1.0])
    s.exitInitializationMode()


def started(name):
    s = loaded(name)
    s.setDebugLogging(True, categories)  # every category: the logger callback runs on every step
    initialised(s)
    return s


def freed(s):
    # the instance only: fmpy's freeInstance also closes the library, which the dlclose case does itself
    (s.fmi3FreeInstance if fmi3 else s.fmi2FreeInstance)(s.component)


def fly(s, n, t=0.0):
    for k in range(n):
        s.doStep(currentCommunicationPoint=t + k * 0.005, communicationStepSize=0.005)
    return t + n * 0.005


if case == "alive":
    kept = [started(f"kept{i}") for i in range(3)]
    fly(kept[0], 40)
    idle = loaded("idle")
elif case == "threads":
    ready = threading.Barrier(5)

    def forever(i):
        s = started(f"thread{i}")
        ready.wait()
        t = 0.0
        while True:
            t = fly(s, 10, t)
            s.reset()  # back to the start, then fly again: this thread never stops by itself
            initialised(s)
            t = 0.0

    for i in range(4):
        threading.Thread(target=forever, args=(i,), daemon=True).start()
    ready.wait()
    time.sleep(0.5)  # the interpreter exits with four threads inside the FMU's step and the logger
elif case == "dlclose":
    for round in range(3):  # load, fly, free, unload: the finaliser releases the globals each time
        s = started(f"round{round}")
        fly(s, 20)
        s.terminate()
        freed(s)
        s.freeLibrary()
    alive = started("alive")  # then unloaded under a live instance: the finaliser must leave the globals
    fly(alive, 20)
    alive.freeLibrary()
else:
    raise SystemExit(f"unknown case {case}")
# one write(2), not print(): the daemon threads' log lines could split print's pieces ("done", " threads");
# it names the interface the child used, so that the FMI 3.0 run cannot pass on an FMI 2.0 FMU
os.write(1, f"done {case} fmi{md.fmiVersion[0]}\n".encode())
"""
HEAP_ABORTS = (
    "corrupted",
    "double free",
    "free():",
    "malloc():",
    "munmap_chunk",
    "Aborted",
    "Segmentation fault",
    "fatal runtime error",
    "panicked",
)


@pytest.mark.parametrize("interface", ["fmi2", "fmi3"])
@pytest.mark.parametrize("case", ["alive", "threads", "dlclose"])
def test_the_host_process_exits_cleanly(
    case: str, interface: str, fmu_path: Path, fmu3_path: Path, tmp_path: Path
) -> None:
    script = tmp_path / "host.py"
    script.write_text(CHILD)
    fmu = fmu3_path if interface == "fmi3" else fmu_path
    # a heap corruption need not show every time; under valgrind (SLOWDOWN) one run each, and memcheck judges it
    for attempt in range(3 if SLOWDOWN == 1 else 1):
        proc = subprocess.run(
            [sys.executable, str(script), str(fmu), case],
            capture_output=True,
            text=True,
            timeout=600 * SLOWDOWN,
            check=False,
        )
        where = f"case {case}, {interface}, attempt {attempt + 1}: rc {proc.returncode}\n{proc.stderr[-3000:]}"
        assert proc.returncode == 0, where
        assert f"done {case} {interface}\n" in proc.stdout, where
        assert not [m for m in HEAP_ABORTS if m in proc.stderr], where
