"""Helpers for the Python FMU suites, which keep only what third-party importers show (fmpy validate and
simulate, fmutool, libcosim, instances in threads through ctypes); the behaviour contract is tested once,
in Rust (fmu/tests).

* :func:`load_fmu_info` extracts the FMU once and reads its modelDescription (the session fixture ``fmu_info``
  in ``conftest.py`` calls it and *fails* when the FMU has not been built);
* instances are the product's one FMU wrapper, :class:`sim.run.fmu_slave.FmuSlave` (fixture ``make_instance``);
  :func:`initialize` and :func:`run_steps` drive one through a run.
"""

from __future__ import annotations

import math
import os
import tempfile
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import fmpy
import numpy as np
from fmpy import read_model_description
from fmpy.model_description import ModelDescription, ModelVariable

from sim.run.fmu_slave import FmuSlave

SLOWDOWN = 50 if os.environ.get("MEMCHECK_PY") else 1
"""Timeouts are multiplied by this under `make memcheck-py` (valgrind runs the suites ≈ 30–50× slower)."""
REPO_ROOT = Path(__file__).resolve().parents[2]
FMU_PATH = REPO_ROOT / "build" / "FunnelMRAC.fmu"
FMU3_PATH = REPO_ROOT / "build" / "FunnelMRAC-fmi3.fmu"
MODEL_IDENTIFIER = "FunnelMRAC"

#: The controller's fixed rate (200 Hz) and the DefaultExperiment horizon.
STEP_SIZE = 0.005
STOP_TIME = 21.5
#: Per-motor thrust saturation of the X8 mixer, N (reference §3).
THRUST_MIN = 0.6275
THRUST_MAX = 10.625
#: The reference's start point: the tracking marker's NED position at t = 0 (reference §2.1), at rest, level.
START_POSITION = (0.0293, 0.0, -0.04925)
HOVER_VELOCITY = (0.0, 0.0, 0.0)
HOVER_QUATERNION = (1.0, 0.0, 0.0, 0.0)
HOVER_OMEGA = (0.0, 0.0, 0.0)


def _xyz(prefix: str) -> tuple[str, str, str]:
    return (f"{prefix}.x", f"{prefix}.y", f"{prefix}.z")


def _motors(prefix: str) -> tuple[str, ...]:
    return tuple(f"{prefix}[{i}]" for i in range(1, 9))


MEASUREMENT = (
    *_xyz("pos"),
    *_xyz("vel"),
    "quat.w",
    "quat.x",
    "quat.y",
    "quat.z",
    *_xyz("omega"),
)
MOTOR_THRUST = _motors("motor.thrust")
MOTOR_COMMAND = _motors("motor.command")

#: Every function of the FMI 2.0 Co-Simulation interface, listed once for the Rust and the Python tests.
FMI2_CS_FUNCTIONS: frozenset[str] = frozenset(
    line
    for line in (REPO_ROOT / "tests" / "fmi2-cs-functions.txt").read_text().splitlines()
    if line and not line.startswith("#")
)


def _fmi3_functions() -> frozenset[str]:
    """Every function of FMI 3.0 (all interface types), read from the official fmi3Functions.h that fmpy ships:
    one ``FMI3_Export <type> <name>;`` line per function."""
    header = Path(fmpy.__file__).parent / "c-code" / "fmi3Functions.h"
    lines = header.read_text(encoding="utf-8").splitlines()
    names = {
        line.split()[-1].rstrip(";")
        for line in lines
        if line.startswith("FMI3_Export ")
    }
    assert names, f"no FMI3_Export lines in {header}"
    return frozenset(names)


#: Every function of FMI 3.0: the FMI 3.0 FMU (the same library) exports each one.
FMI3_FUNCTIONS: frozenset[str] = _fmi3_functions()


@dataclass(frozen=True)
class FmuInfo:
    """The extracted FMU, its modelDescription and the name → variable map."""

    fmu_path: Path
    unzip_dir: Path
    md: ModelDescription
    variables: Mapping[str, ModelVariable]

    @property
    def guid(self) -> str:
        return str(self.md.guid)

    @property
    def model_identifier(self) -> str:
        assert self.md.coSimulation is not None, "the FMU has no <CoSimulation> element"
        return str(self.md.coSimulation.modelIdentifier)

    @property
    def library_path(self) -> Path:
        return self.unzip_dir / "binaries" / "linux64" / f"{self.model_identifier}.so"

    def var(self, name: str) -> ModelVariable:
        try:
            return self.variables[name]
        except KeyError:
            known = ", ".join(sorted(self.variables))
            raise KeyError(
                f"no variable {name!r} in the modelDescription; it has: {known}"
            ) from None

    def vr(self, name: str) -> int:
        return int(self.var(name).valueReference)

    def vrs(self, names: Sequence[str]) -> list[int]:
        return [self.vr(n) for n in names]

    def by(
        self,
        *,
        causality: str | None = None,
        type_: str | None = None,
        variability: str | None = None,
    ) -> list[ModelVariable]:
        return [
            v
            for v in self.md.modelVariables
            if (causality is None or v.causality == causality)
            and (type_ is None or v.type == type_)
            and (variability is None or v.variability == variability)
        ]

    @property
    def real_outputs(self) -> list[ModelVariable]:
        return self.by(causality="output", type_="Real")

    @property
    def real_output_names(self) -> list[str]:
        return [str(v.name) for v in self.real_outputs]

    @property
    def real_output_vrs(self) -> list[int]:
        return [int(v.valueReference) for v in self.real_outputs]

    @property
    def log_categories(self) -> list[str]:
        return [str(c.name) for c in self.md.logCategories]

    def column(self, name: str) -> int:
        """The column of Real output ``name`` in the arrays :func:`run_steps` returns."""
        try:
            return self.real_output_names.index(name)
        except ValueError:
            raise KeyError(
                f"{name!r} is not a Real output; outputs: {self.real_output_names}"
            ) from None

    def columns(self, names: Sequence[str]) -> list[int]:
        return [self.column(n) for n in names]

    def enumeration_items(self, name: str) -> dict[str, int]:
        """Item name → value of an Enumeration variable's declared type."""
        v = self.var(name)
        assert v.type == "Enumeration", f"{name} is a {v.type}, not an Enumeration"
        assert v.declaredType is not None, f"{name} has no declaredType"
        return {str(item.name): int(str(item.value)) for item in v.declaredType.items}


def load_fmu_info(
    fmu_path: Path = FMU_PATH, unzip_dir: Path | None = None, *, extract: bool = True
) -> FmuInfo:
    """Extract the FMU (unless ``extract`` is false: already there) and read its modelDescription (validated)."""
    if unzip_dir is None:
        unzip_dir = Path(tempfile.mkdtemp(prefix="funnel-mrac-fmu-"))
    if extract:
        with zipfile.ZipFile(fmu_path) as archive:
            archive.extractall(unzip_dir)
    md = read_model_description(str(fmu_path), validate=True)
    variables = {str(v.name): v for v in md.modelVariables}
    return FmuInfo(fmu_path=fmu_path, unzip_dir=unzip_dir, md=md, variables=variables)


# --------------------------------------------------------------------------------------------------------------
# Runs


def initialize(
    slave: FmuSlave, parameters: Mapping[str, float | int | str] | None = None
) -> None:
    """setupExperiment(0) → enterInitializationMode → parameters and the start measurement → exit."""
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    slave.set_parameters(parameters or {})
    start = (*START_POSITION, *HOVER_VELOCITY, *HOVER_QUATERNION, *HOVER_OMEGA)
    slave.set_real(slave.real_block(MEASUREMENT), start)
    slave.exit_initialization_mode()


def perturbed_measurement(k: int, seed: int = 0) -> list[float]:
    """A deterministic, slowly varying measurement near hover (position, velocity, unit quaternion, ω) at tick k."""
    t = k * STEP_SIZE
    a = 0.01 * (1 + seed % 4)
    w = 1.0 + 0.37 * seed
    px, py, pz = START_POSITION
    position = [
        px + a * math.sin(w * t),
        py + a * math.cos(1.3 * w * t) - a,
        pz - 0.5 * a * math.sin(0.7 * w * t),
    ]
    velocity = [
        a * w * math.cos(w * t),
        -1.3 * a * w * math.sin(1.3 * w * t),
        -0.35 * a * w * math.cos(0.7 * w * t),
    ]
    roll, pitch, yaw = (
        0.02 * math.sin(2 * w * t),
        0.015 * math.cos(1.7 * w * t),
        0.01 * math.sin(0.5 * w * t),
    )
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    quaternion = [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
    omega = [
        0.04 * w * math.cos(2 * w * t),
        -0.03 * w * math.sin(1.7 * w * t),
        0.005 * w * math.cos(0.5 * w * t),
    ]
    return [*position, *velocity, *quaternion, *omega]


def run_steps(slave: FmuSlave, n: int, *, seed: int | None = None) -> np.ndarray:
    """n ticks from t = 0: set the measurement at t_k, doStep(t_k, h), read all Real outputs (an (n, outputs)
    array). ``seed=None`` holds the start measurement; an integer uses :func:`perturbed_measurement`."""
    inputs = slave.real_block(MEASUREMENT)
    outputs = slave.real_block(slave.names("output", ("Real",)))
    start = (*START_POSITION, *HOVER_VELOCITY, *HOVER_QUATERNION, *HOVER_OMEGA)
    rows = np.empty((n, len(outputs)), dtype=np.float64)
    for k in range(n):
        slave.set_real(
            inputs, start if seed is None else perturbed_measurement(k, seed)
        )
        slave.do_step(k * STEP_SIZE, STEP_SIZE)
        rows[k] = slave.get_real(outputs)
    return rows


def assert_bit_identical(got: np.ndarray, expected: np.ndarray, what: str) -> None:
    """Equal bit for bit (NaN-safe, distinguishes ±0); names the first differing tick and column."""
    same = got.view(np.uint64) == expected.view(np.uint64)
    if not same.all():
        tick, column = map(int, np.argwhere(~same)[0])
        raise AssertionError(
            f"{what}: first difference at tick {tick}, column {column}: "
            f"{got[tick, column]!r} vs {expected[tick, column]!r}"
        )
