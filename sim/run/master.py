"""Co-simulation master: the controller FMU and the exudyn plant, one communication step at a time.

Per step k = 0..N−1 (reference §3, "FMU mapping"):

1. read the plant state at t_k (tracking-marker p, v; quaternion body FRD → NED; ω in FRD);
2. set the FMU inputs, ``doStep(t_k, h)``: the FMU computes u_k from (y_k, measurements at t_k);
3. read ``motor.thrust[1..n]`` (after saturation; n = the airframe's motor count, 8 for the X8) and every other
   Real/Integer output;
4. ``plant.step(thrusts)``: the thrusts are held (ZOH) over [t_k, t_k + h].

Row k of the log (:mod:`sim.run.log`) is (t_k, plant state at t_k, FMU outputs of doStep(t_k)): the error at t_k
beside the u_k it caused.

**t = 0 thrust.** The plant defers its solver initialisation (and thus its initial accelerations) to its first step
and then uses the first thrust it is given; the master builds it with ``initial_thrust=None``, so the solver starts
with exactly u_0 = the output of ``doStep(0, h)``. No second evaluation of the controller (e.g. reading outputs in
initialization mode) is needed, and nothing can make the plant's initial thrust disagree with the logged u_0.

**Divergence.** A :class:`sim.plant.exudyn_plant.PlantDivergence` (solver failure, non-finite state, rope strain beyond
``max_rope_strain``), a non-finite FMU output, the ball centre (offnominal) or the COM (nominal) below the floor
(NED z > ``floor_z_ned``), ‖e‖ > ``max_error_norm``, or an FMU call failing stops the run. The CSV up to and including
the last logged row is still written, the sidecar (:class:`sim.run.record.RunRecord`) says ``"diverged": true`` with
the time and cause, and :class:`SimulationDiverged` is raised. The master's causes are
:class:`sim.run.record.MasterCause`; those that are software failures rather than findings, ``SOFTWARE_CAUSES``; a
plant that could not go on (``PLANT_FAILURE_CAUSES``) makes the sidecar's ``"status"`` ``plant_failure``, not
``diverged``, and its ``"plant_retries"`` lists every rescue of a failed plant step.
"""

from __future__ import annotations

import json
import logging
import math
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass, field, is_dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from sim.plant.airframe import DEFAULT_AIRFRAME, built_for, load_airframe
from sim.plant.exudyn_plant import MultirotorPlant, PlantDivergence, PlantState
from sim.plant.vehicle import PayloadParams, VehicleParams
from sim.run.config import RunConfig
from sim.run.fmu_slave import FmuError, FmuNotFoundError, FmuSlave, RealBlock
from sim.run.log import RunLog
from sim.run.record import (
    Divergence,
    FmuRecord,
    GainsRecord,
    MasterCause,
    RunRecord,
)
from sim.run.rope_series import RopeLog, series_path

log = logging.getLogger("sim.run.master")

DEFAULT_FMU = Path("build/FunnelMRAC.fmu")
MEASURED: tuple[str, ...] = ("pos", "vel", "quat", "omega")
"""The plant's measurement, in :class:`sim.plant.exudyn_plant.PlantState` order (position, velocity, attitude
quaternion, body rate of the tracking marker): the FMU's input groups it feeds. Their members come from the FMU."""
GAINS_SOURCE = "gains.source"
"""The controller FMU's String output naming the gains file its configuration was loaded from."""


def measurement_inputs(input_names: Iterable[str]) -> tuple[str, ...]:
    """The FMU inputs the master feeds from the plant (``pos.x`` … ``omega.z``): of ``input_names`` (an FMU's, in
    modelDescription order) the members of each :data:`MEASURED` group, group by group."""
    names = list(input_names)
    out = tuple(n for g in MEASURED for n in names if n.startswith(f"{g}."))
    missing = [g for g in MEASURED if not any(n.startswith(f"{g}.") for n in out)]
    if missing:
        raise ValueError(
            f"the FMU declares no inputs {', '.join(f'{g}.*' for g in missing)} (its inputs: {', '.join(names)}): "
            "it is not the FunnelMRAC controller this master flies; rebuild it with `make fmu`"
        )
    return out


def thrust_names(n_motors: int) -> tuple[str, ...]:
    """The FMU's thrust outputs ``motor.thrust[1..n]`` of an n-motor airframe."""
    return tuple(f"motor.thrust[{i}]" for i in range(1, n_motors + 1))


OPTIONAL_PARAMETERS = frozenset({"reference"})
"""Set only when the FMU declares them (their default is already the mission)."""

FMU_LOG_CATEGORIES: Mapping[str, tuple[str, ...] | None] = {
    "warnings": (
        "logStatusError",
        "logStatusWarning",
        "logStatusDiscard",
        "logStatusFatal",
    ),
    "all": (),  # () = every category the FMU declares
    "off": None,
}
"""fmu_logging choice → fmi2SetDebugLogging categories (None: instantiate with loggingOn = false)."""


def default_fmu(airframe: str) -> Path:
    """The controller FMU built for an airframe: build/FunnelMRAC.fmu for the X8, build/FunnelMRAC-<name>.fmu else."""
    return built_for(airframe, DEFAULT_FMU, "build/FunnelMRAC-{name}.fmu")


def make_fmu_command(airframe: str) -> str:
    name = load_airframe(airframe).name
    return "make fmu" if name == DEFAULT_AIRFRAME else f"make fmu AIRFRAME={name}"


class FmuAirframeMismatch(ValueError):
    """The controller FMU was built for another motor count than the run's airframe."""


def fmu_motor_count(slave: FmuSlave) -> int:
    """How many ``motor.thrust[i]`` outputs the FMU's modelDescription declares (its airframe's motors)."""
    return sum(
        1 for n in slave.names("output", ("Real",)) if n.startswith("motor.thrust[")
    )


def check_fmu_airframe(
    slave: FmuSlave, airframe: str, n_motors: int | None = None
) -> None:
    """Refuse, before anything flies, an FMU built for another motor count than ``airframe``'s (``n_motors``,
    read from the airframe file when not given)."""
    n = load_airframe(airframe).n_motors if n_motors is None else n_motors
    declared = fmu_motor_count(slave)
    if n != declared:
        raise FmuAirframeMismatch(
            f"{slave.path} has {declared} motor.thrust outputs but airframe {airframe!r} has {n} motors: "
            f"fly it with its own FMU (`{make_fmu_command(airframe)}`, then --fmu {default_fmu(airframe)})"
        )


class SimulationDiverged(RuntimeError):
    """A run stopped early; the partial CSV is at ``csv_path``."""

    def __init__(
        self, run_id: str, divergence: Divergence, csv_path: Path | None
    ) -> None:
        where = f"; partial log {csv_path}" if csv_path is not None else ""
        d = divergence
        what = (
            "stopped by a plant failure" if d.status == "plant_failure" else "diverged"
        )
        super().__init__(
            f"{run_id} {what} at t = {d.time:.4f} s: {d.cause} ({d.detail}){where}"
        )
        self.run_id = run_id
        self.divergence = divergence
        self.time = d.time
        self.cause = d.cause
        self.detail = d.detail
        self.csv_path = csv_path

    @property
    def is_software(self) -> bool:
        return self.divergence.is_software


class _Stop(Exception):
    """Internal: a divergence detected by the master's own checks."""

    def __init__(self, time: float, cause: str, detail: str) -> None:
        super().__init__(detail)
        self.divergence = Divergence(time, cause, detail)


LOOP_PARTS = ("fmu", "plant", "logging", "master")
"""The parts a run's stepping loop is timed in (:class:`Timers`)."""


@dataclass
class Timers:
    """Wall-clock seconds (perf_counter) spent in each part of a run.

    ``logging`` is the per-step log rows (``write`` the CSV at the end); ``master`` is the master's own per-step
    work between plant and FMU: its plant-state checks, packing the FMU inputs, checking the thrusts and the error
    bound, the progress bar."""

    setup: float = 0.0
    fmu: float = 0.0
    plant: float = 0.0
    logging: float = 0.0
    master: float = 0.0
    write: float = 0.0
    total: float = 0.0

    @property
    def loop(self) -> float:
        """Seconds in the stepping loop: the sum of the parts."""
        return float(sum(getattr(self, k) for k in LOOP_PARTS))

    def as_dict(self) -> dict[str, object]:
        loop = self.loop
        shares = {
            k: (getattr(self, k) / loop if loop > 0 else math.nan) for k in LOOP_PARTS
        }
        return {
            "setup": self.setup,
            "fmu": self.fmu,
            "plant": self.plant,
            "logging": self.logging,
            "master": self.master,
            "write": self.write,
            "loop": loop,
            "total": self.total,
            "shares_of_loop": shares,
        }


@dataclass
class RunResult:
    config: RunConfig
    csv_path: Path
    json_path: Path
    record: RunRecord
    log: RunLog
    timers: Timers = field(default_factory=Timers)

    @property
    def metadata(self) -> dict[str, object]:
        """The run's JSON sidecar as written."""
        return self.record.to_json()

    @property
    def diverged(self) -> bool:
        return self.record.diverged


PLANT_DRIVER = "run"
"""How the master drives the plant: ``MultirotorPlant.run`` with a per-step callback (recorded in each run's JSON)."""
PlantFactory = Callable[[RunConfig], MultirotorPlant]
SignalHook = Callable[[float, NDArray[np.float64]], NDArray[np.float64]]
"""(t_k, vector) → the vector to use instead; must not keep or modify its argument."""
SlaveFactory = Callable[[Path | str, str], FmuSlave]
"""(FMU path, instance name) → an :class:`FmuSlave` (e.g. one sharing a per-process extracted archive)."""


def build_plant(config: RunConfig) -> MultirotorPlant:
    """The exudyn plant for ``config``: X8 alone (nominal) or with the rope-slung ball (offnominal).

    ``initial_thrust`` is left None on purpose: the plant then initialises its solver with the first thrust it is
    stepped with, which is u_0 from ``doStep(0, h)`` (see the module docstring)."""
    payload = None
    if config.has_payload:
        # field names come from the caller's config; replace() rejects unknown ones with a TypeError naming them
        overrides: dict[str, Any] = dict(config.payload_overrides)
        payload = replace(PayloadParams(elements=config.rope_elements), **overrides)
    return MultirotorPlant(
        vehicle=plant_vehicle(config),
        payload=payload,
        step=config.step,
        initial_thrust=None,
        substeps=config.substeps,
        max_rope_strain=config.max_rope_strain,
    )


def plant_vehicle(config: RunConfig) -> VehicleParams:
    """The vehicle the plant flies: the run's airframe file with its plant-only overrides."""
    return VehicleParams.from_airframe(
        load_airframe(config.airframe, config.airframe_overrides)
    )


def _plant_metadata(plant: MultirotorPlant) -> dict[str, object]:
    out: dict[str, object] = {}
    for name in ("vehicle", "payload"):
        p = getattr(plant, name, None)
        out[name] = asdict(p) if is_dataclass(p) and not isinstance(p, type) else None
    return out


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version(), "numpy": np.__version__}
    for mod in ("fmpy", "exudyn"):
        try:
            out[mod] = str(__import__(mod).__version__)
        except (ImportError, AttributeError):  # pragma: no cover - reporting only
            out[mod] = "unknown"
    return out


def _git_commit() -> str | None:
    """The checkout's commit (and "+dirty"), so a result can be traced to the code that produced it."""
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return rev + ("+dirty" if dirty else "")


def gains_loaded(slave: FmuSlave) -> GainsRecord:
    """The gains file the configured FMU instance loaded, as the FMU reports it (output :data:`GAINS_SOURCE`,
    archive-relative when it is the FMU's own resource), with its parsed content (or why it could not be read), so
    the report can check the shared-gains premise from the run's JSON without opening the FMU. Read while the
    instance and its extraction are alive."""
    if GAINS_SOURCE not in slave.variables:
        return GainsRecord(
            "unknown",
            error=f"{slave.path} declares no output {GAINS_SOURCE}: rebuild it with `make fmu`",
        )
    path = slave.get_string(GAINS_SOURCE)
    source = slave.archive_relative(path)
    try:
        values = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        return GainsRecord(source, error=f"cannot read {source}: {exc}")
    if not isinstance(values, dict):
        return GainsRecord(source, error=f"{source} is not a JSON object")
    return GainsRecord(source, values=values)


def _resolve_parameters(
    slave: FmuSlave, params: Mapping[str, float | int | str | bool]
) -> dict[str, float | int | str | bool]:
    """Drop optional parameters the FMU does not declare (an Enumeration's item names are the FMU's to resolve)."""
    out: dict[str, float | int | str | bool] = {}
    for name, value in params.items():
        if name not in slave.variables:
            if name in OPTIONAL_PARAMETERS:
                continue
            raise KeyError(f"{slave.path.name} declares no parameter {name!r}")
        out[name] = value
    return out


def run_mission(
    config: RunConfig,
    *,
    fmu_path: Path | str = DEFAULT_FMU,
    out_dir: Path | str = "results",
    progress: bool = True,
    plant_factory: PlantFactory = build_plant,
    fmu_logging: str = "warnings",
    measure: SignalHook | None = None,
    actuate: SignalHook | None = None,
    slave_factory: SlaveFactory | None = None,
    rope_series: bool = False,
) -> RunResult:
    """Fly one run and write ``<out_dir>/<condition>/<controller>.csv`` and ``.json``.

    The plant is driven by ``plant.run`` (the product's one plant driver, :data:`PLANT_DRIVER`): exudyn owns the
    loop and calls the master back before every step, keeping its Jacobian between steps. ``plant.step`` is the
    per-step API for masters that must own the loop (the plant FMU, sim/system/plant_fmu); flying the SSP with
    ``python -m sim system --engine fmpy-gs`` reproduces this master through it (tests/python/test_system.py).
    fmu_logging: "warnings" (the FMU's errors and warnings reach Python logging), "all" (every category it
    declares, for debugging) or "off" (loggingOn = false: FMI then forbids the FMU to call the logger at all).
    measure: sensor model, applied to the 13 measurement inputs (:func:`measurement_inputs` order) at every step;
      the log keeps the true plant state. actuate: actuator model, applied to the n commanded thrusts before the
      plant (a motor at efficiency k delivering k·T); the log keeps what the controller commanded. An actuator dead
      time is the config's ``actuator_delay`` (the plant switches the thrusts in late; row k still logs the u_k of
      t_k).
    rope_series: with a payload, also log the rope's node positions every step and write them beside the CSV
      (``<controller>.rope.parquet``, :mod:`sim.run.rope_series`; the CSV is the same either way), for the animation.
    Raises :class:`SimulationDiverged` (after writing the partial log) or :class:`sim.run.fmu_slave.FmuNotFoundError`.
    """
    if fmu_logging not in FMU_LOG_CATEGORIES:
        raise ValueError(
            f"fmu_logging must be one of {', '.join(FMU_LOG_CATEGORIES)}, got {fmu_logging!r}"
        )
    timers = Timers()
    t_start = time.perf_counter()
    paths = _RunPaths.of(config, Path(out_dir))
    if not Path(fmu_path).is_file():
        raise FmuNotFoundError(
            f"{fmu_path} not found: build the controller FMU of airframe {config.airframe!r} with "
            f"`{make_fmu_command(config.airframe)}`"
        )
    slave = (
        slave_factory(fmu_path, config.controller)
        if slave_factory is not None
        else FmuSlave(fmu_path, instance_name=config.controller)
    )
    try:
        flight = _set_up(
            config, slave, fmu_path, plant_factory, fmu_logging, rope_series
        )
        timers.setup = time.perf_counter() - t_start
        outcome = _fly(flight, config, timers, progress, measure, actuate)
        if outcome.divergence is None:
            slave.terminate()
    finally:
        slave.close()
    record = _record(config, flight, outcome, paths, fmu_path, timers, t_start)
    result = RunResult(config, paths.csv, paths.json, record, flight.runlog, timers)
    if outcome.divergence is not None:
        raise SimulationDiverged(config.run_id, outcome.divergence, paths.csv)
    return result


@dataclass(frozen=True)
class _RunPaths:
    """Where a run writes: its CSV, its JSON sidecar and its rope series."""

    csv: Path
    json: Path
    rope: Path

    @classmethod
    def of(cls, config: RunConfig, out: Path) -> _RunPaths:
        """The run's paths under ``out``, with whatever an older run left there removed: a run that fails before
        it flies must not leave an older run's files to be reported as its result."""
        csv_path = out / config.condition / f"{config.controller}.csv"
        paths = cls(csv_path, csv_path.with_suffix(".json"), series_path(csv_path))
        for stale in (paths.csv, paths.json, paths.rope):
            stale.unlink(missing_ok=True)
        return paths


@dataclass
class _Flight:
    """A run set up to fly: the FMU initialized at the plant's t = 0 state, the log allocated, the I/O blocks
    resolved once."""

    slave: FmuSlave
    plant: MultirotorPlant
    inputs: RealBlock
    """The FMU's measurement inputs (:func:`measurement_inputs`); its buffer is the one the master fills every
    step."""
    outputs: RealBlock
    ints: RealBlock | None
    thrust_at: slice | NDArray[np.intp]
    """Where the thrusts are among the Real outputs."""
    err_idx: int | None
    runlog: RunLog
    rope_log: RopeLog | None
    params: dict[str, float | int | str | bool]
    gains: GainsRecord
    """The gains file the instance loaded, read while it is alive (:func:`gains_loaded`)."""


@dataclass
class _Outcome:
    """How the loop ended: steps completed, the divergence that stopped it (None: it flew to the end) and u_0."""

    steps_done: int
    divergence: Divergence | None
    initial_thrust: list[float] | None


def _set_up(
    config: RunConfig,
    slave: FmuSlave,
    fmu_path: Path | str,
    plant_factory: PlantFactory,
    fmu_logging: str,
    rope_series: bool,
) -> _Flight:
    """Build the plant, check the FMU flies its airframe, allocate the log and take the FMU through
    initialization with the plant's state at t = 0."""
    n = config.n_steps
    inputs = slave.real_block(measurement_inputs(slave.names("input", ("Real",))))
    real_names = slave.names("output", ("Real",))
    int_names = slave.names("output", ("Integer", "Enumeration"))
    plant = plant_factory(config)
    names = thrust_names(plant.n_motors)
    check_fmu_airframe(slave, config.airframe, plant.n_motors)
    outputs = slave.real_block(real_names)
    ints = slave.integer_block(int_names) if int_names else None
    thrust_idx = [real_names.index(t) for t in names]
    first = thrust_idx[0]
    # the usual case, a contiguous block: a slice instead of numpy fancy indexing every step
    thrust_at: slice | NDArray[np.intp] = (
        slice(first, first + len(thrust_idx))
        if thrust_idx == list(range(first, first + len(thrust_idx)))
        else np.array(thrust_idx)
    )
    err_idx = real_names.index("error.norm") if "error.norm" in real_names else None
    runlog = RunLog(n, real_names, int_names)
    rope_log = (
        RopeLog(n, plant.rope_nodes) if rope_series and plant.rope_nodes else None
    )
    params = _resolve_parameters(slave, config.parameters())

    categories = FMU_LOG_CATEGORIES[fmu_logging]
    slave.instantiate(logging_on=categories is not None)
    if categories is not None:
        slave.set_debug_logging(True, categories or slave.log_categories)
    slave.setup_experiment(0.0, config.stop_time)
    slave.set_parameters(params)
    slave.enter_initialization_mode()
    state0 = plant.state()
    slave.set_real(inputs, _inputs(state0))
    slave.exit_initialization_mode()
    gains = gains_loaded(slave)
    return _Flight(
        slave,
        plant,
        inputs,
        outputs,
        ints,
        thrust_at,
        err_idx,
        runlog,
        rope_log,
        params,
        gains,
    )


def _fly(
    flight: _Flight,
    config: RunConfig,
    timers: Timers,
    progress: bool,
    measure: SignalHook | None,
    actuate: SignalHook | None,
) -> _Outcome:
    """The stepping loop: ``plant.run`` calls back before every step; a divergence ends it as an outcome, not an
    exception (the partial log is still to be written)."""
    slave, plant, runlog, rope_log = (
        flight.slave,
        flight.plant,
        flight.runlog,
        flight.rope_log,
    )
    inputs, outputs, ints = flight.inputs, flight.outputs, flight.ints
    thrust_at, err_idx = flight.thrust_at, flight.err_idx
    n, h = config.n_steps, config.step
    initial_thrust: list[float] | None = None
    divergence: Divergence | None = None
    # ignored by mypy below: a Real block's buffer is float64 (RealBlock types it for either kind)
    meas: NDArray[np.float64] = inputs.buffer  # type: ignore[assignment]
    floor = config.floor_z_ned
    max_err = config.max_error_norm
    pc = time.perf_counter
    bar = tqdm(
        total=n,
        desc=config.run_id,
        unit="step",
        disable=not progress or not sys.stderr.isatty(),
        mininterval=0.25,
        leave=False,
    )
    k_box = [0]

    def tick(state: PlantState) -> list[float]:
        """Log the state at t_k, step the FMU, log its outputs, return the thrusts to hold over [t_k, t_k+h]."""
        nonlocal initial_thrust
        k = k_box[0]
        t0 = pc()
        t_k = k * h
        runlog.record_plant(k, state)
        if rope_log is not None:
            rope_log.record(k, state.time, plant.rope_node_positions())
        ta = pc()
        _check_state(state, floor, config.has_payload)
        _fill_inputs(meas, state)
        t1 = pc()
        # meas is the input block's own buffer: set_real sends it without a copy
        slave.set_real(inputs, meas if measure is None else measure(t_k, meas))
        slave.do_step(t_k, h)
        # the outputs land in the log's row k itself: no copy per step
        try:
            slave.get_real_into(outputs, runlog.real_address(k))
            if ints is not None:
                slave.get_integer_into(ints, runlog.integer_address(k))
        except FmuError:
            runlog.discard_fmu(k)
            raise
        t2 = pc()
        runlog.commit_fmu(k)
        reals = runlog.fmu_reals(k)
        tb = pc()
        thrusts: list[float] = reals[thrust_at].tolist()  # a copy the plant may keep
        if not all(map(math.isfinite, thrusts)):
            raise _Stop(t_k, MasterCause.FMU_NON_FINITE, f"motor.thrust = {thrusts}")
        if err_idx is not None and not (reals[err_idx] <= max_err):
            raise _Stop(
                t_k,
                MasterCause.ERROR_BOUND,
                f"error.norm = {reals[err_idx]:.4g} > {max_err:g}",
            )
        if k == 0:
            initial_thrust = thrusts
        if actuate is not None:
            thrusts = actuate(t_k, np.array(thrusts)).tolist()
        k_box[0] = k + 1
        if k % 20 == 0:
            bar.update(20 if k + 20 <= n else n - k)
        t3 = pc()
        timers.fmu += t2 - t1
        timers.logging += (ta - t0) + (tb - t2)
        timers.master += (t1 - ta) + (t3 - tb)
        return thrusts

    try:
        t0 = pc()
        before = timers.loop
        try:
            plant.run(n, tick, input_delay=config.input_delay_substeps)
        finally:
            # the callbacks' own parts, timed inside plant.run
            inside = timers.loop - before
            timers.plant += pc() - t0 - inside
    except PlantDivergence as exc:
        divergence = Divergence(float(exc.time), str(exc.cause), str(exc))
    except _Stop as exc:
        divergence = exc.divergence
    except FmuError as exc:
        divergence = Divergence(k_box[0] * h, MasterCause.FMU_ERROR, str(exc))
    finally:
        bar.close()
    return _Outcome(k_box[0], divergence, initial_thrust)


def _record(
    config: RunConfig,
    flight: _Flight,
    outcome: _Outcome,
    paths: _RunPaths,
    fmu_path: Path | str,
    timers: Timers,
    t_start: float,
) -> RunRecord:
    """Write the log as CSV (and the rope series), then the JSON sidecar that describes the run; return it."""
    runlog, slave, h = flight.runlog, flight.slave, config.step
    t_w = time.perf_counter()
    runlog.write_csv(paths.csv)
    if flight.rope_log is not None:
        flight.rope_log.series().write(paths.rope)
    timers.write = time.perf_counter() - t_w
    timers.total = time.perf_counter() - t_start
    steps_done = outcome.steps_done
    record = RunRecord(
        run=config.run_id,
        config=config.metadata(),
        steps_completed=steps_done,
        rows=runlog.rows,
        simulated_time=steps_done * h,
        divergence=outcome.divergence,
        initial_thrust=outcome.initial_thrust,
        plant_loop=PLANT_DRIVER,
        csv=str(paths.csv),
        columns=len(runlog.columns),
        wall_time=timers.as_dict(),
        real_time_factor=(steps_done * h) / timers.total
        if timers.total > 0
        else math.nan,
        fmu=FmuRecord(
            path=str(fmu_path),
            sha256=slave.sha256,
            guid=slave.guid,
            model_identifier=slave.model_identifier,
            generation_tool=slave.model_description.generationTool,
            parameters=dict(flight.params),
            gains=flight.gains,
        ),
        plant=_plant_metadata(flight.plant),
        plant_retries=[asdict(r) for r in flight.plant.retries],
        versions=_versions(),
        git_commit=_git_commit(),
        created=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    )
    paths.json.write_text(json.dumps(record.to_json(), indent=2, default=str) + "\n")
    return record


def _inputs(state: PlantState) -> NDArray[np.float64]:
    return np.concatenate(
        (state.position, state.velocity, state.quaternion, state.omega)
    )


def _fill_inputs(buf: NDArray[np.float64], state: PlantState) -> None:
    """The 13 measurement inputs in :data:`MEASURED` order, written into ``buf`` (one numpy call, not four slice
    assignments)."""
    np.concatenate(
        (state.position, state.velocity, state.quaternion, state.omega), out=buf
    )


def _check_state(state: PlantState, floor_z: float, payload: bool) -> None:
    """The master's own plant checks (the plant checks finiteness and rope strain itself)."""
    t = float(state.time)
    if payload and state.ball_position is not None:
        z = float(state.ball_position[2])
        if not (z <= floor_z):
            raise _Stop(
                t,
                MasterCause.BELOW_FLOOR,
                f"ball centre z_ned = {z:.4f} m > floor {floor_z:g} m",
            )
    else:
        z = float(state.com_position[2])
        if not (z <= floor_z):
            raise _Stop(
                t,
                MasterCause.BELOW_FLOOR,
                f"COM z_ned = {z:.4f} m > floor {floor_z:g} m",
            )
