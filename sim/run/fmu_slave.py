"""Thin typed wrapper over fmpy's FMU2Slave and FMU3Slave for the controller FMU (FMI 2.0 or 3.0 Co-Simulation).

* The FMU archive is read once per :class:`FmuSlave` (its SHA-256 and the extraction come from the same bytes;
  the modelDescription is read, validated, from the extracted copy); the directory goes away with
  :meth:`FmuSlave.close`. :meth:`FmuSlave.sibling` is another instance on the same extraction (a master flying
  several runs, a campaign worker process), which closing does not remove.
* The FMU's interface is read from its modelDescription, never restated: variables, their units and enumeration
  items, and (:meth:`FmuSlave.archive_relative`) where a file the FMU reports lies inside the archive.
* Variables are looked up by name; value references always come from the modelDescription. An FMI 3.0 FMU's types
  are reported in FMI 2.0's words (Float64 → Real, Int32 → Integer; Enumeration, Boolean, String as they are), so a
  master is written once for both; FMI 3.0 without Event Mode behaves as FMI 2.0 (fmu/README.md, "FMI 3.0").
* The FMU's log messages go to Python ``logging`` (logger ``sim.fmu``) through fmpy's native logger proxy, which
  does the printf formatting ctypes cannot; the last messages are kept so an :class:`FmuError` can quote them.
  The proxy stores *one* Python callback in a C global, so every instance shares one process-lifetime callback
  (:data:`LOG_ROUTER`, also used by the conformance tests' harness) that dispatches by ``componentEnvironment``:
  a callback owned by an instance could be freed while the C global still points at it.
* The hot path (:meth:`set_real` / :meth:`get_real` / :meth:`do_step`) uses value-reference arrays and value
  buffers prepared once (:meth:`real_block`), so one step allocates nothing, and calls the library's ctypes
  function pointers (the ones fmpy loaded, with its argument types) directly: fmpy's per-call wrappers (a method,
  then ``_call`` with its logging hook and status check) cost as much as the FMU's own ``fmi2SetReal``.
"""

from __future__ import annotations

import ctypes
import hashlib
import io
import itertools
import logging
import shutil
import threading
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Self, cast

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    free,
)
from fmpy.fmi3 import (
    FMU3Slave,
    fmi3IntermediateUpdateCallback,
    fmi3LogMessageCallback,
)
from fmpy.logging import addLoggerProxy
from numpy.typing import NDArray

LOGGER_NAME = "sim.fmu"
_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_WARNING = 1
"""Statuses above fmi2Warning are failures (what fmpy's wrappers raise on)."""
_HOT = ("fmi2SetReal", "fmi2GetReal", "fmi2GetInteger", "fmi2DoStep")
_INTO = ("fmi2GetReal", "fmi2GetInteger")
"""Getters also bound with a plain address for their value array (:meth:`FmuSlave.get_real_into`)."""
_FMI3 = {
    "fmi2SetReal": "fmi3SetFloat64",
    "fmi2GetReal": "fmi3GetFloat64",
    "fmi2GetInteger": "fmi3GetInt32",
    "fmi2DoStep": "fmi3DoStep",
}
"""The FMI 3.0 function behind each per-step call; they take nValues after the value array (every variable here is
a scalar, so nValues is the count of value references), and fmi3DoStep reports through four out-parameters."""
_FMI3_TYPES = {"Float64": "Real", "Int32": "Integer"}
"""FMI 3.0 types in FMI 2.0's words (the rest keep their names)."""
_LEVEL = (
    logging.INFO,
    logging.WARNING,
    logging.WARNING,
    logging.ERROR,
    logging.CRITICAL,
    logging.INFO,
)


LogSink = Callable[[int, int, str, str, str], None]
"""(environment id, status, instance name, category, message) → None."""


class LogRouter:
    """The one logger callback handed to fmpy's proxy, dispatching each message to its instance by environment id."""

    def __init__(self) -> None:
        self._sinks: dict[int, LogSink] = {}
        self._ids = itertools.count(1)
        self._lock = threading.Lock()
        self.orphans: deque[str] = deque(maxlen=100)

    def register(self, sink: LogSink) -> int:
        with self._lock:
            env = next(self._ids)
            self._sinks[env] = sink
        return env

    def unregister(self, env: int) -> None:
        with self._lock:
            self._sinks.pop(env, None)

    def __call__(
        self,
        env: int | None,
        instance: bytes | None,
        status: int,
        category: bytes | None,
        message: bytes | None,
    ) -> None:
        name = instance.decode("utf-8", "replace") if instance else ""
        cat = category.decode("utf-8", "replace") if category else ""
        text = message.decode("utf-8", "replace") if message else ""
        env_id = int(env) if env else 0
        sink = self._sinks.get(env_id) if env_id else None
        if sink is None:
            # A message from an instance we did not create (or after it was freed) is not dropped silently.
            self.orphans.append(f"{name} [{cat}] {text}")
            logging.getLogger(LOGGER_NAME).warning("%s [%s] %s", name, cat, text)
            return
        sink(env_id, status, name, cat, text)


LOG_ROUTER = LogRouter()
# Kept alive for the whole process: fmpy's proxy keeps a pointer to it in a C global.
_LOGGER_THUNK = fmi2CallbackLoggerTYPE(LOG_ROUTER)


def _log3(
    env: int | None, status: int, category: bytes | None, message: bytes | None
) -> None:
    """FMI 3.0's logger is not variadic and names no instance: straight to the router, no proxy."""
    LOG_ROUTER(env, None, status, category, message)


_LOGGER3_THUNK = fmi3LogMessageCallback(_log3)
_NO_INTERMEDIATE_UPDATE = fmi3IntermediateUpdateCallback()
"""A NULL callback: the FMU provides no intermediate update."""
_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


def _addressed(dll: ctypes.CDLL, name: str) -> Callable[..., int]:
    """A second binding of fmi2Get{Real,Integer} (or fmi3GetFloat64/Int32) whose value array is a plain address (an
    int): a master writing outputs straight into its own preallocated rows pays no ctypes pointer object per call.
    ``dll[name]`` makes a new function object, so fmpy's binding (and its argument types) stays as it is."""
    f = dll[name]
    f.argtypes = (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p)
    if name.startswith("fmi3"):
        f.argtypes += (ctypes.c_size_t,)
    f.restype = ctypes.c_int
    return cast(Callable[..., int], f)


def callbacks_for(env: int) -> fmi2CallbackFunctions:
    """A callback struct whose logger reaches :data:`LOG_ROUTER` with ``componentEnvironment = env``.

    It also re-points fmpy's process-wide proxy at the router, in case other code pointed it elsewhere. The caller
    keeps the struct alive for as long as the instance lives: fmi2Instantiate may keep a pointer to it.
    """
    cb = fmi2CallbackFunctions()
    cb.logger = _LOGGER_THUNK
    cb.allocateMemory = _ALLOCATE
    cb.freeMemory = _FREE
    cb.componentEnvironment = ctypes.c_void_p(env)
    addLoggerProxy(ctypes.byref(cb))
    return cb


class FmuNotFoundError(FileNotFoundError):
    """The FMU archive does not exist."""


class FmuError(RuntimeError):
    """An FMI call returned Discard, Error or Fatal (or the FMU could not be instantiated)."""

    def __init__(
        self, function: str, status: int | None, messages: Sequence[str] = ()
    ) -> None:
        label = (
            _STATUS[status]
            if status is not None and 0 <= status < len(_STATUS)
            else "failed"
        )
        tail = f": {messages[-1]}" if messages else ""
        super().__init__(f"{function} returned {label}{tail}")
        self.function = function
        self.status = status
        self.messages = list(messages)


@dataclass(frozen=True)
class LogRecord:
    """One call of the FMU's logger (the message already printf-formatted by fmpy's proxy)."""

    status: int
    instance: str
    category: str
    message: str


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    type: str
    """Real, Integer, Boolean, String or Enumeration."""
    causality: str
    variability: str
    initial: str | None
    start: str | None
    items: Mapping[str, int] | None = None
    """Enumeration items (name → value), None for other types."""
    unit: str | None = None
    """The declared unit (FMI 3.0: of the declared type), None for none."""


class RealBlock:
    """Value references of a fixed list of Real (or Integer) variables, with a reusable value buffer."""

    def __init__(
        self, names: Sequence[str], vrs: Sequence[int], integer: bool = False
    ) -> None:
        self.names = tuple(names)
        self.n = len(vrs)
        self._vr = (ctypes.c_uint * self.n)(*vrs)
        self.integer = integer
        self.n_values: tuple[int, ...] = ()
        """The extra nValues argument of FMI 3.0's get/set (set by :meth:`FmuSlave.real_block`)."""
        self.buffer: NDArray[np.float64] | NDArray[np.int32] = np.zeros(
            self.n, dtype=np.int32 if integer else float
        )
        ctype = ctypes.c_int if integer else ctypes.c_double
        self._ptr = self.buffer.ctypes.data_as(ctypes.POINTER(ctype))

    def __len__(self) -> int:
        return self.n


class FmuSlave:
    """One controller instance from an FMU archive. Use as a context manager, or call :meth:`close`."""

    def __init__(
        self,
        path: str | Path,
        *,
        instance_name: str = "controller",
        validate: bool = True,
        logger_name: str = LOGGER_NAME,
        keep_messages: int = 200,
    ) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FmuNotFoundError(f"{self.path} not found: run `make fmu`")
        data = self.path.read_bytes()
        self.sha256 = hashlib.sha256(data).hexdigest()
        """Of the archive's bytes as read (the run record's FMU hash)."""
        # fmpy's extract (its path checks, then ZipFile.extractall, which takes a file object) on the bytes already
        # read and hashed
        self._unzip_dir: str | None = str(extract(io.BytesIO(data)))  # type: ignore[arg-type]  # see above
        self._owns_archive = True
        try:
            self.model_description = read_model_description(
                self._unzip_dir, validate=validate
            )
            if self.model_description.coSimulation is None:
                raise FmuError(
                    "read_model_description",
                    None,
                    [f"{self.path} is not a Co-Simulation FMU"],
                )
        except BaseException:
            shutil.rmtree(self._unzip_dir, ignore_errors=True)
            raise
        self.fmi3 = str(self.model_description.fmiVersion).startswith("3.")
        self.log = logging.getLogger(logger_name)
        self._keep_messages = keep_messages
        self._new_instance(instance_name)
        self.variables: dict[str, Variable] = {}
        for v in self.model_description.modelVariables:
            items = None
            if v.type == "Enumeration" and v.declaredType is not None:
                items = {
                    str(it.name): int(str(it.value)) for it in v.declaredType.items
                }
            unit = v.unit or (
                v.declaredType.unit if v.declaredType is not None else None
            )
            self.variables[v.name] = Variable(
                name=v.name,
                vr=int(v.valueReference),
                type=_FMI3_TYPES.get(str(v.type), str(v.type)),
                causality=str(v.causality),
                variability=str(v.variability),
                initial=None if v.initial is None else str(v.initial),
                start=None if v.start is None else str(v.start),
                items=items,
                unit=None if unit is None else str(unit),
            )

    def _new_instance(self, instance_name: str) -> None:
        """The state of one instance (none instantiated yet): its name, log and FMI handles."""
        self.instance_name = instance_name
        self.messages: deque[str] = deque(maxlen=self._keep_messages)
        self.records: deque[LogRecord] = deque(maxlen=self._keep_messages)
        self._fmu: FMU2Slave | FMU3Slave | None = None
        self._hot: dict[str, Callable[..., int]] = {}
        self._component: object = None
        self._callbacks: fmi2CallbackFunctions | None = None
        self._env: int | None = None
        self._experiment: tuple[float, float | None] = (0.0, None)
        # fmi3DoStep's out-parameters, allocated once: eventHandlingNeeded, terminateSimulation, earlyReturn,
        # lastSuccessfulTime.
        self._step_out = (
            ctypes.c_bool(),
            ctypes.c_bool(),
            ctypes.c_bool(),
            ctypes.c_double(),
        )
        self._step_refs = tuple(ctypes.byref(x) for x in self._step_out)

    # ------------------------------------------------------------------------------------------------------------
    # Model description queries
    # ------------------------------------------------------------------------------------------------------------

    @property
    def guid(self) -> str:
        """The GUID (FMI 2.0) or instantiationToken (FMI 3.0)."""
        return str(self.model_description.guid)

    @property
    def model_identifier(self) -> str:
        cs = self.model_description.coSimulation
        assert cs is not None, "checked to be a Co-Simulation FMU when read"
        return str(cs.modelIdentifier)

    def variable(self, name: str) -> Variable:
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.path.name} declares no variable {name!r}") from None

    def names(self, causality: str, types: Iterable[str]) -> list[str]:
        """Variable names of a causality and base types, in modelDescription order."""
        wanted = set(types)
        return [
            v.name
            for v in self.variables.values()
            if v.causality == causality and v.type in wanted
        ]

    def units(self) -> dict[str, str]:
        """Variable name → declared unit, for the variables that declare one."""
        return {v.name: v.unit for v in self.variables.values() if v.unit}

    def archive_relative(self, path: str) -> str:
        """A path the FMU reports (e.g. its output ``gains.source``) relative to the archive's root when it lies
        in this extraction (``resources/gains/funnel.json``: the same in every run), else as reported."""
        if self._unzip_dir is None:
            return path
        try:
            return Path(path).relative_to(self._unzip_dir).as_posix()
        except ValueError:
            return path

    def enumeration_items(self, name: str) -> dict[str, int]:
        v = self.variable(name)
        if v.items is None:
            raise TypeError(f"{name} is a {v.type}, not an Enumeration")
        return dict(v.items)

    def real_block(self, names: Sequence[str]) -> RealBlock:
        bad = [n for n in names if self.variable(n).type != "Real"]
        if bad:
            raise TypeError(f"not Real variables: {', '.join(bad)}")
        return self._sized(RealBlock(names, [self.variables[n].vr for n in names]))

    def integer_block(self, names: Sequence[str]) -> RealBlock:
        bad = [
            n for n in names if self.variable(n).type not in ("Integer", "Enumeration")
        ]
        if bad:
            raise TypeError(f"not Integer/Enumeration variables: {', '.join(bad)}")
        return self._sized(
            RealBlock(names, [self.variables[n].vr for n in names], integer=True)
        )

    def _sized(self, block: RealBlock) -> RealBlock:
        """FMI 3.0's get/set take nValues after the value array (the count, every variable being a scalar)."""
        block.n_values = (block.n,) if self.fmi3 else ()
        return block

    # ------------------------------------------------------------------------------------------------------------
    # Life cycle
    # ------------------------------------------------------------------------------------------------------------

    def _on_log(
        self, _env: int, status: int, instance: str, category: str, text: str
    ) -> None:
        self.messages.append(f"[{category}] {text}" if category else text)
        self.records.append(LogRecord(status, instance, category, text))
        level = _LEVEL[status] if 0 <= status < len(_LEVEL) else logging.ERROR
        self.log.log(
            level, "%s [%s] %s", instance or self.instance_name, category, text
        )

    def _error(self, exc: FMICallException) -> FmuError:
        """fmpy's FMICallException as an :class:`FmuError` quoting the instance's last log messages."""
        return FmuError(exc.function, getattr(exc, "status", None), list(self.messages))

    def _call(self, function: str, *args: object) -> None:
        """Run ``FMU2Slave.<function>(*args)``, turning fmpy's FMICallException into :class:`FmuError`."""
        fmu = self._require()
        try:
            getattr(fmu, function)(*args)
        except FMICallException as exc:
            raise self._error(exc) from exc

    def _require(self) -> FMU2Slave | FMU3Slave:
        if self._fmu is None:
            raise RuntimeError("FMU not instantiated")
        return self._fmu

    def instantiate(self, *, logging_on: bool = False) -> None:
        if self._fmu is not None:
            raise RuntimeError("FMU already instantiated")
        self._env = LOG_ROUTER.register(self._on_log)
        kind = FMU3Slave if self.fmi3 else FMU2Slave
        fmu = kind(
            guid=self.guid,
            unzipDirectory=self._unzip_dir,
            modelIdentifier=self.model_identifier,
            instanceName=self.instance_name,
        )
        function = "fmi3InstantiateCoSimulation" if self.fmi3 else "fmi2Instantiate"
        try:
            if isinstance(fmu, FMU3Slave):
                self._instantiate3(fmu, logging_on)
            else:
                self._callbacks = callbacks_for(self._env)
                fmu.instantiate(
                    visible=False, callbacks=self._callbacks, loggingOn=logging_on
                )
        except (
            Exception
        ) as exc:  # fmpy raises a bare Exception when instantiation returns NULL
            fmu.freeLibrary()
            LOG_ROUTER.unregister(self._env)
            raise FmuError(function, None, [*self.messages, str(exc)]) from exc
        self._fmu = fmu
        names = {name: _FMI3[name] if self.fmi3 else name for name in _HOT}
        self._hot = {name: fmu._functions[real] for name, real in names.items()}
        self._hot |= {f"{name}@": _addressed(fmu.dll, names[name]) for name in _INTO}
        self._component = fmu.component

    def _instantiate3(self, fmu: FMU3Slave, logging_on: bool) -> None:
        """fmi3InstantiateCoSimulation without Event Mode, with this instance's environment id (fmpy's own
        instantiate passes none, so the router could not tell instances apart)."""
        resources = str(Path(fmu.unzipDirectory) / "resources") + "/"
        fmu.component = fmu.fmi3InstantiateCoSimulation(
            self.instance_name.encode("utf-8"),
            self.guid.encode("utf-8"),
            resources.encode("utf-8"),
            False,
            logging_on,
            False,
            False,
            None,
            0,
            ctypes.c_void_p(self._env),
            _LOGGER3_THUNK,
            _NO_INTERMEDIATE_UPDATE,
        )
        if not fmu.component:
            raise Exception("fmi3InstantiateCoSimulation returned NULL")

    @property
    def log_categories(self) -> list[str]:
        return [str(c.name) for c in self.model_description.logCategories]

    def set_debug_logging(self, on: bool, categories: Sequence[str] = ()) -> None:
        """``fmi2SetDebugLogging``; categories the FMU does not declare are left out (an FMU may refuse them)."""
        declared = set(self.log_categories)
        wanted = [c for c in categories if c in declared]
        if on and wanted:
            # FMI 2.0 says "only the given categories"; some FMUs merely switch the given ones on and keep the
            # rest as instantiated. Everything off first gives the standard's meaning with either reading.
            self._call("setDebugLogging", False, [])
        self._call("setDebugLogging", on, wanted)

    def setup_experiment(
        self, start_time: float = 0.0, stop_time: float | None = None
    ) -> None:
        """``fmi2SetupExperiment``; FMI 3.0 takes the times at fmi3EnterInitializationMode: kept until then."""
        if self.fmi3:
            self._require()
            self._experiment = (start_time, stop_time)
            return
        self._call("setupExperiment", None, start_time, stop_time)

    def enter_initialization_mode(self) -> None:
        if self.fmi3:
            start, stop = self._experiment
            self._call("enterInitializationMode", None, start, stop)
            return
        self._call("enterInitializationMode")

    def exit_initialization_mode(self) -> None:
        self._call("exitInitializationMode")

    def _hot_call(self, function: str, *args: object) -> None:
        """One of the per-step calls, straight through its function pointer; a failure as :class:`FmuError`."""
        if self._fmu is None:
            raise RuntimeError("FMU not instantiated")
        status = self._hot[function](self._component, *args)
        if status > _WARNING:
            name = function.rstrip("@")
            name = _FMI3.get(name, name) if self.fmi3 else name
            raise FmuError(name, status, list(self.messages))

    def do_step(self, t: float, h: float) -> None:
        if self.fmi3:
            self._hot_call("fmi2DoStep", t, h, True, *self._step_refs)
            return
        self._hot_call("fmi2DoStep", t, h, 1)

    def terminate(self) -> None:
        self._call("terminate")

    def reset(self) -> None:
        """``fmi2Reset``: back to the instantiated state with every start value."""
        self._call("reset")

    def sibling(self, instance_name: str) -> FmuSlave:
        """Another, not yet instantiated instance of the same FMU on this extraction (no second read of the
        archive); closing it frees its instance and leaves the extraction to this slave."""
        s = object.__new__(FmuSlave)
        s.__dict__.update(self.__dict__)
        s._owns_archive = False
        s._new_instance(instance_name)
        return s

    def close(self) -> None:
        """Free the instance (if any), unload the library and remove the extracted archive (if this slave
        extracted it). Idempotent."""
        if self._fmu is not None:
            fmu, self._fmu = self._fmu, None
            self._hot, self._component = {}, None
            try:
                fmu.freeInstance()
            except Exception:  # an instance in the fatal state may not accept anything; unload regardless
                self.log.debug("fmi2FreeInstance failed", exc_info=True)
                try:
                    fmu.freeLibrary()
                except Exception:
                    self.log.debug("freeLibrary failed", exc_info=True)
        if self._env is not None:
            LOG_ROUTER.unregister(self._env)
            self._env = None
        if self._unzip_dir is not None and self._owns_archive:
            shutil.rmtree(self._unzip_dir, ignore_errors=True)
            self._unzip_dir = None

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # ------------------------------------------------------------------------------------------------------------
    # Values
    # ------------------------------------------------------------------------------------------------------------

    def set_parameters(self, values: Mapping[str, float | int | str | bool]) -> None:
        """Set variables by name, by their declared type. An Enumeration accepts an item name or its value."""
        for name, value in values.items():
            v = self.variable(name)
            if v.type == "Real":
                self._call(
                    "setFloat64" if self.fmi3 else "setReal", [v.vr], [float(value)]
                )
            elif v.type == "Enumeration" and self.fmi3:
                self._call("setInt64", [v.vr], [self._integer_value(v, value)])
            elif v.type in ("Integer", "Enumeration"):
                setter = "setInt32" if self.fmi3 else "setInteger"
                self._call(setter, [v.vr], [self._integer_value(v, value)])
            elif v.type == "Boolean":
                self._call("setBoolean", [v.vr], [bool(value)])
            elif v.type == "String":
                self._call("setString", [v.vr], [str(value)])
            else:
                raise TypeError(f"cannot set {name}: unsupported type {v.type}")

    @staticmethod
    def _integer_value(v: Variable, value: float | str | bool) -> int:
        if isinstance(value, str):
            by_name = {k.lower(): n for k, n in (v.items or {}).items()}
            if value.lower() not in by_name:
                allowed = ", ".join(v.items) if v.items else "integers"
                raise ValueError(f"{v.name} has no item {value!r} (allowed: {allowed})")
            return by_name[value.lower()]
        if isinstance(value, float) and not value.is_integer():
            raise ValueError(f"{v.name} needs an integer, got {value!r}")
        return int(value)

    def set_real(
        self, block: RealBlock, values: NDArray[np.float64] | Sequence[float]
    ) -> None:
        """Set ``block``'s variables (in block order) from ``values`` (``block.buffer`` itself is sent as is)."""
        if values is not block.buffer:
            block.buffer[:] = values
        self._hot_call("fmi2SetReal", block._vr, block.n, block._ptr, *block.n_values)

    def get_real(self, block: RealBlock) -> NDArray[np.float64]:
        """Current values of ``block``'s Real variables; the returned array is the block's buffer (copy to keep)."""
        self._hot_call("fmi2GetReal", block._vr, block.n, block._ptr, *block.n_values)
        return block.buffer  # type: ignore[return-value]  # a Real block's buffer is float64

    def get_real_into(self, block: RealBlock, address: int) -> None:
        """fmi2GetReal of ``block``'s variables into the ``block.n`` doubles at ``address``: memory the caller owns
        and keeps alive (a row of :class:`sim.run.log.RunLog`)."""
        self._hot_call("fmi2GetReal@", block._vr, block.n, address, *block.n_values)

    def get_integer_into(self, block: RealBlock, address: int) -> None:
        """fmi2GetInteger of ``block``'s variables into the ``block.n`` int32 at ``address`` (as get_real_into)."""
        self._hot_call("fmi2GetInteger@", block._vr, block.n, address, *block.n_values)

    def get_integer(self, block: RealBlock) -> NDArray[np.int32]:
        self._hot_call(
            "fmi2GetInteger", block._vr, block.n, block._ptr, *block.n_values
        )
        return block.buffer  # type: ignore[return-value]  # an integer block's buffer is int32

    def get_string(self, name: str) -> str:
        fmu = self._require()
        try:
            value = fmu.getString([self.variable(name).vr])[0]
        except FMICallException as exc:
            raise self._error(exc) from exc
        return value.decode("utf-8") if isinstance(value, bytes) else str(value)
