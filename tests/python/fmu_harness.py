"""A light harness for driving ``build/FunnelMRAC.fmu`` through fmpy's ``FMU2Slave``.

What it gives the tests:

* :func:`load_fmu_info` extracts the FMU once, reads its modelDescription and maps names to value references
  (the session fixture ``fmu_info`` in ``conftest.py`` calls it and *fails* when the FMU has not been built);
* :class:`Instance` wraps one FMU instance with a capturing logger (every ``fmi2CallbackLogger`` call lands
  in ``Instance.log``) and remembers the status of every FMI call;
* :func:`set_start_point` sets the reference's start measurement, :func:`run_steps` steps and records all Real
  outputs.

The variable names are the interface contract of issue 3 (``pos.x`` … ``omega.z``, ``motor.thrust[1]`` …); the
value references always come from the modelDescription.

fmpy's native logger proxy (``fmpy.logging.addLoggerProxy``) keeps *one* process-wide Python logger, so the
harness shares the master's router (``sim.fmu_slave.LOG_ROUTER``), which dispatches each message by its
``componentEnvironment`` (a per-instance id put into the callback struct); each :class:`Instance` registers a sink
that appends to its own ``log``. Messages that arrive without a known environment go to ``LOG_ROUTER.orphans``.
"""

from __future__ import annotations

import ctypes
import itertools
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import zipfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import Any, Self

import numpy as np
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.logging import addLoggerProxy
from fmpy.model_description import ModelDescription, ModelVariable

from sim.fmu_slave import LOG_ROUTER, callbacks_for

REPO_ROOT = Path(__file__).resolve().parents[2]
#: Environment for child-process probes (run from tests/python): the repository root on the import path, as pytest.ini
#: gives this process.
CHILD_ENV = {
    **os.environ,
    "PYTHONPATH": os.pathsep.join(
        p for p in (str(REPO_ROOT), os.environ.get("PYTHONPATH", "")) if p
    ),
}


def run_probe(code: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Runs ``code`` in a fresh Python in tests/python, so a crash inside the FMU fails one test, not the suite."""
    return subprocess.run(
        [sys.executable, "-c", code],
        cwd=Path(__file__).parent,
        env=CHILD_ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


FMU_PATH = REPO_ROOT / "build" / "FunnelMRAC.fmu"
MODEL_IDENTIFIER = "FunnelMRAC"

#: The controller's fixed rate (200 Hz) and the DefaultExperiment horizon.
STEP_SIZE = 0.005
STOP_TIME = 21.5
#: Per-motor thrust saturation of the X8 mixer, N (reference §3).
THRUST_MIN = 0.6275
THRUST_MAX = 10.625
#: The controller's mass estimate and gravity: hover needs m̂·g ≈ 19.86 N in total.
VEHICLE_MASS = 2.025
GRAVITY = 9.80665
HOVER_THRUST = VEHICLE_MASS * GRAVITY

#: The reference's start point: the tracking marker's NED position at t = 0 (reference §2.1). The reference
#: model starts at x_ref = 0, so this start has an error e(0) ≈ 5.7 cm and a transient; and since nothing
#: here closes the loop (the measurement does not respond to the thrust), a mission-mode run drifts far from
#: hover. A true hover is the origin with ``reference = external`` and a zero command (:func:`set_origin`).
START_POSITION = (0.0293, 0.0, -0.04925)
ORIGIN = (0.0, 0.0, 0.0)
HOVER_VELOCITY = (0.0, 0.0, 0.0)
HOVER_QUATERNION = (1.0, 0.0, 0.0, 0.0)
HOVER_OMEGA = (0.0, 0.0, 0.0)


def _xyz(prefix: str) -> tuple[str, str, str]:
    return (f"{prefix}.x", f"{prefix}.y", f"{prefix}.z")


def _motors(prefix: str) -> tuple[str, ...]:
    return tuple(f"{prefix}[{i}]" for i in range(1, 9))


# The interface of issue 3, by group.
POSITION = _xyz("pos")
VELOCITY = _xyz("vel")
QUATERNION = ("quat.w", "quat.x", "quat.y", "quat.z")
OMEGA = _xyz("omega")
MEASUREMENT = POSITION + VELOCITY + QUATERNION + OMEGA
CMD_POSITION = _xyz("cmd.pos")
CMD_VELOCITY = _xyz("cmd.vel")
CMD_ACCELERATION = _xyz("cmd.acc")
CMD_YAW = "cmd.yaw"
MOTOR_THRUST = _motors("motor.thrust")
MOTOR_REQUESTED = _motors("motor.requested")
MOTOR_COMMAND = _motors("motor.command")
USER_POSITION = _xyz("user.pos")
USER_VELOCITY = _xyz("user.vel")
USER_YAW = "user.yaw"
REF_POSITION = _xyz("ref.pos")
REF_VELOCITY = _xyz("ref.vel")
FUNNEL_SCALARS = (
    "funnel.eta_max",
    "funnel.delta1",
    "funnel.delta2",
    "funnel.delta3",
    "funnel.diameter0",
    "funnel.e_min",
    "funnel.u_max",
    "funnel.u_min",
    "funnel.du_min",
    "funnel.nu",
)

#: Every function of the FMI 2.0 Co-Simulation interface (FMI 2.0.5 §2.1, §4.2).
FMI2_CS_FUNCTIONS: frozenset[str] = frozenset(
    {
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2SetDebugLogging",
        "fmi2Instantiate",
        "fmi2FreeInstance",
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset",
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
        "fmi2SetReal",
        "fmi2SetInteger",
        "fmi2SetBoolean",
        "fmi2SetString",
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2GetDirectionalDerivative",
        "fmi2SetRealInputDerivatives",
        "fmi2GetRealOutputDerivatives",
        "fmi2DoStep",
        "fmi2CancelStep",
        "fmi2GetStatus",
        "fmi2GetRealStatus",
        "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus",
        "fmi2GetStringStatus",
    }
)


class Status(IntEnum):
    """fmi2Status."""

    OK = 0
    WARNING = 1
    DISCARD = 2
    ERROR = 3
    FATAL = 4
    PENDING = 5


# --------------------------------------------------------------------------------------------------------------
# Logging


@dataclass(frozen=True)
class LogRecord:
    """One call of the FMU's logger callback (the message is already printf-formatted by fmpy's proxy)."""

    status: int
    category: str
    message: str
    instance: str

    def __str__(self) -> str:
        label = (
            Status(self.status).name
            if self.status in Status._value2member_map_
            else str(self.status)
        )
        return f"[{label}] {self.category}: {self.message}"


# --------------------------------------------------------------------------------------------------------------
# The FMU on disk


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
        return {str(item.name): int(item.value) for item in v.declaredType.items}

    def unused_value_reference(self) -> int:
        """A value reference no variable of any type uses."""
        return max(int(v.valueReference) for v in self.md.modelVariables) + 1000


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


def copy_unzipped(info: FmuInfo, target: Path) -> FmuInfo:
    """A private copy of the extracted FMU (for tests that write into resources/)."""
    shutil.copytree(info.unzip_dir, target)
    return FmuInfo(
        fmu_path=info.fmu_path, unzip_dir=target, md=info.md, variables=info.variables
    )


# --------------------------------------------------------------------------------------------------------------
# Instances


class FMU2TrackingSlave(FMU2Slave):
    """``FMU2Slave`` that remembers the status of every FMI call (fmpy raises on status > Warning).

    The name must start with ``FMU2``: fmpy picks the FMI version of the functions it binds from the class name.
    """

    def __init__(self, **kwargs: Any) -> None:
        self.calls: list[tuple[str, int]] = []
        self.saw_fatal = False
        super().__init__(**kwargs)

    def _call(self, fname: str, *args: Any) -> Any:
        f = self._functions[fname]
        if f.restype is not ctypes.c_int:
            return super()._call(fname, *args)
        try:
            res = super()._call(fname, *args)
        except FMICallException as e:
            self.calls.append((fname, e.status))
            self.saw_fatal = self.saw_fatal or e.status == Status.FATAL
            raise
        self.calls.append((fname, int(res)))
        return res


ParameterValue = float | int | bool | str
_instance_numbers = itertools.count(1)
_chdir_lock = (
    threading.Lock()
)  # FMU2Slave.__init__ changes the working directory while it loads the library


class Instance:
    """One FMU instance with a capturing logger. ``inst.fmu`` is the fmpy slave; ``inst.log`` the records."""

    def __init__(
        self,
        info: FmuInfo,
        name: str | None = None,
        *,
        logging_on: bool = True,
        guid: str | None = None,
        instantiate: bool = True,
    ) -> None:
        self.info = info
        self.name = name or f"ctl{next(_instance_numbers)}"
        self.log: list[LogRecord] = []
        self.env = LOG_ROUTER.register(self._record)
        self._callbacks = callbacks_for(self.env)
        with _chdir_lock:
            self.fmu = FMU2TrackingSlave(
                guid=guid if guid is not None else info.guid,
                unzipDirectory=str(info.unzip_dir),
                modelIdentifier=info.model_identifier,
                instanceName=self.name,
            )
        self.instantiated = False
        self.freed = False
        self.k = 0  # communication points done since the last initialization
        self.t0 = 0.0
        if instantiate:
            self.instantiate(logging_on=logging_on)

    def _record(
        self, _env: int, status: int, instance: str, category: str, message: str
    ) -> None:
        self.log.append(LogRecord(status, category, message, instance))

    # -- lifecycle ---------------------------------------------------------------------------------------------

    def instantiate(self, *, logging_on: bool = True) -> None:
        addLoggerProxy(ctypes.byref(self._callbacks))
        self.fmu.instantiate(
            visible=False, callbacks=self._callbacks, loggingOn=logging_on
        )
        self.instantiated = True

    def initialize(
        self,
        *,
        start_time: float = 0.0,
        stop_time: float | None = STOP_TIME,
        hover: bool = True,
        parameters: Mapping[str, ParameterValue] | None = None,
        in_init: Callable[[Instance], None] | None = None,
    ) -> None:
        """parameters → setupExperiment → enterInitializationMode → (hover inputs, ``in_init``) → exit."""
        for name, value in (parameters or {}).items():
            self.set_parameter(name, value)
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        if hover:
            set_start_point(self)
        if in_init is not None:
            in_init(self)
        self.fmu.exitInitializationMode()
        self.k = 0
        self.t0 = start_time

    @property
    def time(self) -> float:
        return self.t0 + self.k * STEP_SIZE

    def step(self) -> None:
        self.fmu.doStep(
            currentCommunicationPoint=self.time, communicationStepSize=STEP_SIZE
        )
        self.k += 1

    def reset(self) -> None:
        self.fmu.reset()
        self.k = 0

    def free(self) -> None:
        """fmi2FreeInstance (skipped after fmi2Fatal, where no call is allowed), then unload and unregister."""
        if self.freed:
            return
        self.freed = True
        try:
            if (
                self.instantiated
                and self.fmu.component is not None
                and not self.fmu.saw_fatal
            ):
                self.fmu.freeInstance()
            elif not self.fmu.saw_fatal:
                self.fmu.freeLibrary()
        finally:
            LOG_ROUTER.unregister(self.env)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.free()

    # -- values ------------------------------------------------------------------------------------------------

    def set_reals(self, values: Mapping[str, float]) -> None:
        self.fmu.setReal(self.info.vrs(list(values)), list(values.values()))

    def get_reals(self, names: Sequence[str]) -> list[float]:
        return self.fmu.getReal(self.info.vrs(names))

    def get_real(self, name: str) -> float:
        return self.get_reals([name])[0]

    def set_parameter(self, name: str, value: ParameterValue) -> None:
        """Set one variable through the fmi2Set* function of its type (Enumeration items by name)."""
        v = self.info.var(name)
        vr = [int(v.valueReference)]
        if v.type == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger(vr, [int(value)])
        elif v.type == "Enumeration":
            items = self.info.enumeration_items(name)
            code = items[value] if isinstance(value, str) else int(value)
            self.fmu.setInteger(vr, [code])
        elif v.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        elif v.type == "String":
            self.fmu.setString(vr, [str(value)])
        else:  # pragma: no cover - the modelDescription has no other types
            raise TypeError(f"{name} has unsupported type {v.type}")

    def outputs(self) -> np.ndarray:
        """All Real outputs, in modelDescription order."""
        return np.array(self.fmu.getReal(self.info.real_output_vrs), dtype=np.float64)

    def thrusts(self) -> np.ndarray:
        return np.array(self.fmu.getReal(self.info.vrs(MOTOR_THRUST)), dtype=np.float64)

    # -- log ---------------------------------------------------------------------------------------------------

    def errors(self) -> list[LogRecord]:
        return [r for r in self.log if r.status >= Status.ERROR]

    def log_text(self) -> str:
        if self.log:
            return "\n".join(str(r) for r in self.log)
        stray = "\n".join(f"  {r}" for r in list(LOG_ROUTER.orphans)[-10:])
        return "(nothing logged for this instance's componentEnvironment)" + (
            f"; records without a known componentEnvironment:\n{stray}" if stray else ""
        )


def set_start_point(inst: Instance) -> None:
    """The start measurement: marker at (0.0293, 0, −0.04925) m NED, at rest, level (q = 1)."""
    set_measurement(
        inst, [*START_POSITION, *HOVER_VELOCITY, *HOVER_QUATERNION, *HOVER_OMEGA]
    )


def set_origin(inst: Instance) -> None:
    """At rest and level at the origin, where the reference model starts: e = 0."""
    set_measurement(inst, [*ORIGIN, *HOVER_VELOCITY, *HOVER_QUATERNION, *HOVER_OMEGA])


def set_measurement(inst: Instance, values: Sequence[float]) -> None:
    """position, velocity, quaternion (w, x, y, z), ω: the 13 measurement inputs in :data:`MEASUREMENT` order."""
    inst.fmu.setReal(inst.info.vrs(MEASUREMENT), list(values))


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


def run_steps(
    inst: Instance,
    n: int,
    *,
    seed: int | None = None,
    hold: Callable[[Instance], None] | None = None,
) -> np.ndarray:
    """n ticks: set the measurement at t_k, doStep(t_k, h), read all Real outputs. Returns an (n, outputs) array.

    ``seed=None`` holds a fixed measurement (``hold``, by default :func:`set_start_point`); an integer uses
    :func:`perturbed_measurement`, so two runs from the same state and tick see the same inputs.
    """
    vrs = inst.info.vrs(MEASUREMENT)
    out_vrs = inst.info.real_output_vrs
    rows = np.empty((n, len(out_vrs)), dtype=np.float64)
    for i in range(n):
        if seed is None:
            (hold or set_start_point)(inst)
        else:
            inst.fmu.setReal(vrs, perturbed_measurement(inst.k, seed))
        inst.step()
        rows[i] = inst.fmu.getReal(out_vrs)
    return rows


def bits(a: np.ndarray) -> np.ndarray:
    """The IEEE-754 bit patterns, for bit-exact comparisons (NaN-safe, distinguishes ±0)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_bit_identical(
    a: np.ndarray, b: np.ndarray, info: FmuInfo, what: str
) -> None:
    """a and b agree bit for bit; otherwise name the first differing step and output."""
    assert a.shape == b.shape, f"{what}: shapes {a.shape} and {b.shape}"
    diff = np.argwhere(bits(a) != bits(b))
    if diff.size:
        step, col = (int(x) for x in diff[0])
        raise AssertionError(
            f"{what}: {len(diff)} values differ; first at step {step}, {info.real_output_names[col]}: "
            f"{a[step, col]!r} vs {b[step, col]!r}"
        )


def expect_fmi_error(
    fn: Callable[..., object], *args: Any, **kwargs: Any
) -> FMICallException:
    """Call fn, which must fail with exactly fmi2Error."""
    try:
        fn(*args, **kwargs)
    except FMICallException as e:
        assert e.status == Status.ERROR, (
            f"{e.function} returned {Status(e.status).name}, expected ERROR"
        )
        return e
    raise AssertionError(
        f"{getattr(fn, '__name__', fn)}{args} succeeded, expected fmi2Error"
    )


def error_records(
    inst: Instance, *needles: str, category: str | None = "logStatusError"
) -> list[LogRecord]:
    """The Error records (under ``category``, if given) whose message contains every needle (case-insensitive)."""
    return [
        r
        for r in inst.log
        if r.status == Status.ERROR
        and (category is None or r.category == category)
        and all(n.lower() in r.message.lower() for n in needles)
    ]


def assert_logged_error(
    inst: Instance, *needles: str, category: str | None = "logStatusError"
) -> None:
    assert error_records(inst, *needles, category=category), (
        f"no fmi2Error record under {category} containing {needles!r}; the log was:\n{inst.log_text()}"
    )


def assert_usable_after_reset(inst: Instance, steps: int = 20) -> None:
    """fmi2Reset, then a fresh initialization and a few steps succeed with finite outputs."""
    inst.reset()
    inst.initialize()
    rows = run_steps(inst, steps)
    assert np.isfinite(rows).all(), (
        "non-finite outputs after fmi2Reset and a new initialization"
    )
