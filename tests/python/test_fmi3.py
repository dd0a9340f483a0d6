"""The FMI 3.0 FMU (``make fmu3``) through third-party tools: fmpy validates and simulates it exactly as the FMI 2.0
FMU, fmpy's Event Mode changes nothing it records, and the closed loop flown through it by ``python -m sim run``
writes the FMI 2.0 FMU's CSV byte for byte."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from fmu_harness import FMU_PATH, REPO_ROOT, STEP_SIZE

from sim.run.fmu_slave import FmuSlave


def test_fmpy_validates_the_fmi3_fmu(fmu3_path: Path) -> None:
    assert validate_fmu(str(fmu3_path)) == []


def test_fmpy_simulates_the_fmi3_fmu_as_the_fmi2_fmu(fmu3_path: Path) -> None:
    two = simulate_fmu(str(FMU_PATH), output_interval=STEP_SIZE)
    three = simulate_fmu(str(fmu3_path), output_interval=STEP_SIZE)
    names = two.dtype.names
    assert names is not None and three.dtype.names == names
    assert len(three) == len(two) == round(21.5 / STEP_SIZE) + 1
    for name in names:
        assert np.array_equal(three[name], two[name]), name


def test_fmpy_event_mode_enters_every_tick_and_records_the_same_values(
    fmu3_path: Path,
) -> None:
    # fmi3DoStep asks for event handling at each tick; fmpy then enters Event Mode, applies its inputs and calls
    # fmi3UpdateDiscreteStates, but activates no clock, so each step flies as without Event Mode and fmpy records
    # every tick twice (before and after its event).
    two = simulate_fmu(str(FMU_PATH), output_interval=STEP_SIZE, stop_time=1.0)
    three = simulate_fmu(
        str(fmu3_path), output_interval=STEP_SIZE, stop_time=1.0, use_event_mode=True
    )
    assert len(three) == 2 * len(two) - 1
    names = two.dtype.names
    assert names is not None
    for name in names:
        assert np.array_equal(three[name][0::2], two[name]), name
        assert np.array_equal(three[name][1::2], two[name][1:]), name


def test_fmu_slave_reads_the_fmi3_interface_in_fmi2_words(fmu3_path: Path) -> None:
    with FmuSlave(fmu3_path) as three, FmuSlave(FMU_PATH) as two:
        assert three.fmi3 and not two.fmi3
        for name, v in two.variables.items():
            assert three.variable(name).type == v.type, name
            assert three.variable(name).vr == v.vr, name
        assert three.variable("tick").type == "Clock"
        assert three.guid != two.guid, "the instantiationToken is FMI 3.0's own"
        assert three.enumeration_items("controller") == two.enumeration_items(
            "controller"
        )


def test_the_closed_loop_through_the_fmi3_fmu_writes_the_fmi2_csv(
    fmu3_path: Path, tmp_path: Path
) -> None:
    def run(fmu: Path, out: Path) -> bytes:
        command = [
            *(sys.executable, "-m", "sim", "run", "--no-progress"),
            *("--condition", "nominal", "--controller", "funnel"),
            *("--fmu", str(fmu), "--out", str(out)),
        ]
        proc = subprocess.run(
            command, cwd=REPO_ROOT, capture_output=True, text=True, check=False
        )
        assert proc.returncode == 0, proc.stderr
        return (out / "nominal" / "funnel.csv").read_bytes()

    two = run(FMU_PATH, tmp_path / "fmi2")
    three = run(fmu3_path, tmp_path / "fmi3")
    assert len(two.splitlines()) == 1 + round(21.5 / STEP_SIZE), "the whole mission"
    assert three == two
