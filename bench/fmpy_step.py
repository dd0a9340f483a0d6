"""The controller tick through fmpy's ``FMU2Slave``, the way ``sim.run.master`` drives it.

The master keeps ctypes arrays of value references and a numpy buffer per block and calls the raw
``fmi2SetReal`` / ``fmi2DoStep`` / ``fmi2GetReal`` / ``fmi2GetInteger`` wrappers of ``FMU2Slave``; this bench does
the same, on the inputs the C-ABI harness replayed (the recorded lemniscate flight), so the two figures differ
only by the Python/ctypes boundary. fmpy's list API (``setReal``/``getReal`` with Python lists) is timed beside it,
since that is how most users write a master.
"""

from __future__ import annotations

import ctypes
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from numpy.typing import NDArray

from bench.stats import Summary
from sim.run.master import measurement_inputs

STEP = 0.005


def load_measurements(path: Path) -> NDArray[np.float64]:
    """Rows of the 13 measurement inputs written by ``c-abi-bench --dump-measurements`` (in the FMU's order)."""
    header = tuple(path.read_text().split("\n", 1)[0].split(","))
    if measurement_inputs(header) != header:
        raise ValueError(
            f"{path}: header {header} is not the FMU's measurement inputs {measurement_inputs(header)}"
        )
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header) or not np.isfinite(data).all():
        raise ValueError(f"{path}: expected finite rows of {len(header)} values")
    return data


@dataclass
class _Fmu:
    slave: FMU2Slave
    inputs: list[int]
    reals: list[int]
    integers: list[int]
    controller_vr: int | None
    controller_items: dict[str, int]


def _open(fmu_dir: Path, name: str) -> _Fmu:
    md = read_model_description(str(fmu_dir / "modelDescription.xml"))
    by_name = {v.name: v for v in md.modelVariables}
    measured = measurement_inputs(
        v.name for v in md.modelVariables if v.causality == "input"
    )
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    controller = by_name.get("controller")
    items: dict[str, int] = {}
    if controller is not None and controller.declaredType is not None:
        items = {str(i.name): int(str(i.value)) for i in controller.declaredType.items}
    if md.coSimulation is None:
        raise ValueError(f"{fmu_dir}: not a Co-Simulation FMU")
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=str(fmu_dir),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    slave.instantiate(loggingOn=False)
    return _Fmu(
        slave=slave,
        inputs=[by_name[n].valueReference for n in measured],
        reals=[v.valueReference for v in outputs if v.type == "Real"],
        integers=[
            v.valueReference for v in outputs if v.type in ("Integer", "Enumeration")
        ],
        controller_vr=None if controller is None else controller.valueReference,
        controller_items=items,
    )


def _start(f: _Fmu, kind: str, first: NDArray[np.float64], horizon: float) -> None:
    s = f.slave
    s.reset()
    if f.controller_vr is not None:
        if kind not in f.controller_items:
            raise KeyError(
                f"parameter controller has no item {kind!r}: {f.controller_items}"
            )
        s.setInteger([f.controller_vr], [f.controller_items[kind]])
    s.setupExperiment(startTime=0.0, stopTime=horizon)
    s.enterInitializationMode()
    s.setReal(f.inputs, list(first))
    s.exitInitializationMode()


def _time_master_path(f: _Fmu, rows: NDArray[np.float64]) -> float:
    """Seconds for all rows, with the master's preallocated ctypes arrays and numpy buffers."""
    s = f.slave
    c = s.component
    n_in, n_re, n_int = len(f.inputs), len(f.reals), len(f.integers)
    vr_in = (ctypes.c_uint * n_in)(*f.inputs)
    vr_re = (ctypes.c_uint * n_re)(*f.reals)
    vr_int = (ctypes.c_uint * n_int)(*f.integers)
    buf_in = np.zeros(n_in)
    buf_re = np.zeros(n_re)
    buf_int = np.zeros(n_int, dtype=np.int32)
    p_in = buf_in.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    p_re = buf_re.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    p_int = buf_int.ctypes.data_as(ctypes.POINTER(ctypes.c_int))
    set_real, do_step = s.fmi2SetReal, s.fmi2DoStep
    get_real, get_integer = s.fmi2GetReal, s.fmi2GetInteger
    pc = time.perf_counter
    t0 = pc()
    for k, row in enumerate(rows):
        buf_in[:] = row
        set_real(c, vr_in, n_in, p_in)
        do_step(c, k * STEP, STEP, 1)
        get_real(c, vr_re, n_re, p_re)
        if n_int:
            get_integer(c, vr_int, n_int, p_int)
    return pc() - t0


def _time_list_api(f: _Fmu, rows: NDArray[np.float64]) -> float:
    """Seconds for all rows with fmpy's list API (``setReal``/``doStep``/``getReal``)."""
    s = f.slave
    inputs, reals, ints = f.inputs, f.reals, f.integers
    lists: Sequence[list[float]] = rows.tolist()
    pc = time.perf_counter
    t0 = pc()
    for k, row in enumerate(lists):
        s.setReal(inputs, row)
        s.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
        s.getReal(reals)
        if ints:
            s.getInteger(ints)
    return pc() - t0


@dataclass(frozen=True)
class FmpyResult:
    master_path_us: Summary
    list_api_us: Summary
    steps_per_sample: int


def fmpy_step_us(
    fmu_dir: Path,
    measurements: Path,
    kind: str = "funnel",
    samples: int = 5,
    max_steps: int | None = None,
) -> FmpyResult:
    """µs per tick, one sample = one replayed mission (after an untimed reset and initialization)."""
    rows = load_measurements(measurements)
    if max_steps is not None:
        rows = rows[:max_steps]
    horizon = len(rows) * STEP
    f = _open(fmu_dir, f"fmpy-bench-{kind}")
    try:
        master: list[float] = []
        lists: list[float] = []
        _start(f, kind, rows[0], horizon)
        _time_master_path(
            f, rows
        )  # warm-up: first-touch of the library's code and data
        for _ in range(samples):
            _start(f, kind, rows[0], horizon)
            master.append(_time_master_path(f, rows) / len(rows) * 1e6)
            _start(f, kind, rows[0], horizon)
            lists.append(_time_list_api(f, rows) / len(rows) * 1e6)
        f.slave.terminate()
    finally:
        f.slave.freeInstance()
    return FmpyResult(Summary.of(master), Summary.of(lists), len(rows))
