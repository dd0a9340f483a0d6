"""``python -m sim system``: fly the SSP (build/FunnelMRAC-X8.ssp) in a co-simulation engine, compare with
sim.run.master.

Engines (5-ms step, the run's SSD variant promoted to SystemStructure.ssd, see :mod:`sim.system.ssp`):

* ``libcosim``: libcosimpy 0.0.6, ``CosimExecution.from_ssp_file``, its fixed-step algorithm.
* ``fmpy``: fmpy 0.3.x's SSP support (``fmpy.ssp``: ``read_ssd``, ``set_parameters``, ``do_step``) in the loop of
  ``fmpy.ssp.simulation.simulate_ssp``, with one change: simulate_ssp starts every connector at 0.0 and leaves
  initialization mode before any exchange, so the controller's first step sees the quaternion (0, 0, 0, 0) and
  fails (fmi2Error "quat has norm 0"). Here the inputs start at their FMU start values and the t = 0 outputs are
  exchanged in initialization mode, as libcosim does.
* ``fmpy-gs``: the same with Gauss-Seidel exchange (controller steps, its thrusts go to the plant, the plant steps):
  the exchange order of sim/run/master.py, to show that the engines' difference is their exchange order alone.

**Exchange semantics.** sim/run/master.py is Gauss-Seidel: u_k = C(y_k), then the plant flies [t_k, t_k + h] with
u_k. libcosim and fmpy.ssp are Jacobi: every FMU steps from the values exchanged after the previous step, so the
plant flies [t_k, t_k + h] with u_{k−1} (u_0 for the first two steps): a one-step (5 ms) input delay in the loop,
exactly the master's ``RunConfig.actuator_delay`` = h (tested). It is the engines' documented semantics, not a bug
of either FMU. So the Jacobi engines fly the SSP's ``-jacobi`` variants, which declare that step to the controller
as its ``latency`` (its prediction over the delay); ``--compensation off`` flies the plain variants instead, and
``--step`` shortens the step (and with it the delay) for the macro-step comparison.

Stock libcosimpy 0.0.6 ignores FMI Enumeration variables ("Enumeration variable type not supported"), so
the SSD's ``controller`` parameter is dropped by libcosim with a warning and the controller comes from the String
parameter ``gains_file`` (the FMU's gains file names it). fmpy.ssp cannot set String parameters, so for fmpy the
String bindings are left out and ``controller`` (Integer code) selects it. Both bind the same run.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from sim.run.config import PAPER_RUNS, RunConfig
from sim.system.args import ENGINES, JACOBI_ENGINES, SYSTEM_DESCRIPTION, add_arguments
from sim.system.ssp import CONTROLLER, PLANT, bound_latency, run_ssp

POSITION = ("pos.x", "pos.y", "pos.z")
VELOCITY = ("vel.x", "vel.y", "vel.z")
NS = 1_000_000_000
TOLERANCE = 1e-6
"""m; an engine "matches" sim/run/master.py when max_k ‖Δp(t_k)‖ stays below this (fmpy-gs: ≈ 1e-10 m over 21.5 s)."""
RECORDED = (
    "error.norm",
    "funnel.weighted_error",
    "funnel.diameter",
    *(f"ref.{q}.{a}" for q in ("pos", "vel") for a in "xyz"),
)
"""The controller outputs recorded per step: its tracking error, C5's two sides, and the reference model's state
(with the plant's, the vehicle's true error, :func:`sim.report.metrics.true_error`)."""


@dataclass
class EngineRun:
    """Plant positions at t_k (k = 0..steps) from one engine, and how the run ended."""

    engine: str
    condition: str
    controller: str
    times: NDArray[np.float64]
    positions: NDArray[np.float64]
    completed: bool
    wall_time: float
    failure: str | None = None
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    """Per t_k: the controller's :data:`RECORDED` outputs of its tick at t_k, the plant's ``plant.vel.*`` and
    ``floor.z``."""
    latency: float = 0.0
    """s the SSD declared to the controller (its ``latency``): one step in a compensated Jacobi variant."""


@dataclass(frozen=True)
class LoopMetrics:
    rms_e: float
    """RMS ‖e‖ of the vehicle's true state (:func:`sim.report.metrics.true_error`): what the verdicts use."""
    rms_controller_e: float
    """RMS of the controller's own error.norm (of the state it was given or, with a latency, predicted)."""
    c5_held: bool | None
    """Funnel only: weighted error < diameter at every tick."""


def loop_metrics(
    controller: str,
    times: NDArray[np.float64],
    positions: NDArray[np.float64],
    extra: dict[str, NDArray[np.float64]],
    actuator_delay: float = 0.0,
) -> LoopMetrics:
    """The run's RMS ‖e‖, true and the controller's, and for the funnel whether C5 held at every recorded tick;
    ``actuator_delay``: s from a tick to its thrust acting (one step in a Jacobi engine)."""
    from sim.report.metrics import rms, true_error

    n = min(len(times), len(positions))
    log = {
        "time": times[:n],
        **{f"plant.pos.{a}": positions[:n, i] for i, a in enumerate("xyz")},
        **{k: v[:n] for k, v in extra.items()},
    }
    e = extra["error.norm"]
    c5 = None
    if controller == "funnel":
        margin = extra["funnel.diameter"] - extra["funnel.weighted_error"]
        margin = margin[np.isfinite(margin)]
        c5 = bool(margin.size and np.all(margin > 0.0))
    return LoopMetrics(rms(true_error(log, actuator_delay)), rms(e[np.isfinite(e)]), c5)


def _engine_run(
    engine: str,
    ssp: Path,
    config: RunConfig,
    k: int,
    times: NDArray[np.float64],
    pos: NDArray[np.float64],
    rec: NDArray[np.float64],
    vel: NDArray[np.float64],
    floor_z: NDArray[np.float64],
    failure: str | None,
    wall: float,
) -> EngineRun:
    """An engine's run from its recorded arrays, cut after t_k (the last step it flew)."""
    return EngineRun(
        engine,
        config.condition,
        config.controller,
        times[: k + 1],
        pos[: k + 1],
        failure is None,
        wall,
        failure,
        {
            **{name: rec[: k + 1, i] for i, name in enumerate(RECORDED)},
            **{f"plant.{name}": vel[: k + 1, i] for i, name in enumerate(VELOCITY)},
            "floor.z": floor_z[: k + 1],
        },
        bound_latency(ssp),
    )


class EngineError(RuntimeError):
    """The engine could not load or run the SSP (not a divergence of the flight)."""


def _fly_libcosim(ssp: Path, config: RunConfig) -> EngineRun:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    h_ns = round(config.step * NS)
    t0 = time.perf_counter()
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=h_ns)
    if execution is None or execution.num_slaves() != 2:
        raise EngineError(f"libcosim could not load {ssp} (its log is on stderr)")
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    plant = slaves[PLANT]
    vrs = {v.name.decode(): v.reference for v in execution.slave_variables(plant)}
    pos_vrs = [vrs[n] for n in POSITION]
    vel_vrs = [vrs[n] for n in VELOCITY]
    floor_vr = vrs[_floor_signal(config)]
    ctl = slaves[CONTROLLER]
    ctl_vrs = {v.name.decode(): v.reference for v in execution.slave_variables(ctl)}
    rec_vrs = [ctl_vrs[name] for name in RECORDED]
    last = CosimObserver.create_last_value()
    execution.add_observer(observer=last)
    n = config.n_steps
    pos = np.full((n + 1, 3), np.nan)
    vel = np.zeros((n + 1, 3))  # at rest at t = 0, where the observer has no sample
    floor_z = np.full(n + 1, np.nan)
    rec = np.full((n + 1, len(RECORDED)), np.nan)
    failure = None
    k = 0
    for k in range(n):
        if not execution.step(1):
            failure = f"libcosim step {k} (t = {k * config.step:.3f} s) failed (its log is on stderr)"
            break
        pos[k + 1] = last.last_real_values(plant, pos_vrs)
        vel[k + 1] = last.last_real_values(plant, vel_vrs)
        floor_z[k + 1] = last.last_real_values(plant, [floor_vr])[0]
        rec[k] = last.last_real_values(ctl, rec_vrs)
    else:
        k = n
    wall = time.perf_counter() - t0
    # The observer has no sample before the first step; the plant starts at rest at the vehicle's start point.
    pos[0] = _initial_position(config)
    times = np.arange(n + 1, dtype=np.float64) * config.step
    return _engine_run(
        "libcosim", ssp, config, k, times, pos, rec, vel, floor_z, failure, wall
    )


def _floor_signal(config: RunConfig) -> str:
    """What sim/run/master.py checks against the floor: the ball centre (offnominal) or the COM (nominal)."""
    return "ball.z" if config.has_payload else "com.z"


def flight_divergence(run: EngineRun, config: RunConfig) -> str | None:
    """Where sim/run/master.py's own checks would have stopped this flight (its error bound and floor), or None.

    The engines fly on regardless; this says whether the trajectory they return is still a flight."""
    err = run.extra.get("error.norm", np.array([]))
    z = run.extra.get("floor.z", np.array([]))
    hits: list[tuple[float, str]] = []
    over = np.flatnonzero(err > config.max_error_norm)
    if over.size:
        hits.append(
            (float(run.times[over[0]]), f"error.norm > {config.max_error_norm:g}")
        )
    low = np.flatnonzero(z > config.floor_z_ned)
    if low.size:
        what = "ball centre" if config.has_payload else "COM"
        hits.append((float(run.times[low[0]]), f"{what} below the floor"))
    if not hits:
        return None
    t, cause = min(hits)
    return f"{cause} at t = {t:.3f} s"


def _initial_position(config: RunConfig) -> NDArray[np.float64]:
    from sim.run.master import plant_vehicle

    return np.asarray(plant_vehicle(config).initial_marker_position, dtype=float)


def _fly_fmpy(ssp: Path, config: RunConfig, gauss_seidel: bool) -> EngineRun:
    from fmpy import extract
    from fmpy.ssp.simulation import add_path, do_step, get_value, set_value
    from fmpy.ssp.ssd import (
        ParameterSet,
        find_components,
        get_connections,
        read_ssd,
    )

    t0 = time.perf_counter()
    ssd = read_ssd(str(ssp))
    add_path(ssd.system)
    components = find_components(ssd.system)
    connections = get_connections(ssd.system)
    params = ParameterSet(name=config.run_id)
    for comp in components:
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    if p.type == "String":
                        continue  # fmpy.ssp's set_value handles no Strings (module docstring)
                    p.name = f"{comp.name}.{p.name}"
                    if p.type == "Boolean":
                        p.value = 1.0 if p.value in ("true", "1") else 0.0
                    params.parameters.append(p)
    unzipdir = extract(str(ssp))
    by_name = {c.name: c for c in components}
    order = [by_name[CONTROLLER], by_name[PLANT]]
    n = config.n_steps
    h = config.step
    pos = np.full((n + 1, 3), np.nan)
    vel = np.full((n + 1, 3), np.nan)
    floor_z = np.full(n + 1, np.nan)
    rec = np.full((n + 1, len(RECORDED)), np.nan)
    failure = None
    k = 0
    try:
        for comp in order:
            _instantiate(comp, unzipdir, config.stop_time, params)
        # simulate_ssp starts every connector at 0.0 and leaves initialization mode before any exchange; here the
        # inputs start at their FMU start values and the t = 0 outputs are exchanged in initialization mode (twice:
        # the controller's outputs depend on the plant's), as libcosim does.
        for comp in order:
            for conn in comp.connectors:
                v = comp.variables[conn.name]
                conn.value = float(v.start) if v.start is not None else 0.0
        for _ in range(2):
            for comp in order:
                for conn in comp.connectors:
                    if conn.kind == "input":
                        set_value(comp, conn.name, conn.value)
                for conn in comp.connectors:
                    if conn.kind == "output":
                        conn.value = get_value(comp, conn.name)
            for a, b in connections:
                b.value = a.value
        for comp in order:
            comp.fmu.exitInitializationMode()
        plant = by_name[PLANT]
        pos_conns = [
            next(c for c in plant.connectors if c.name == name) for name in POSITION
        ]
        vel_conns = [
            next(c for c in plant.connectors if c.name == name) for name in VELOCITY
        ]
        pos[0] = [c.value for c in pos_conns]
        vel[0] = [c.value for c in vel_conns]
        floor_conn = next(
            c for c in plant.connectors if c.name == _floor_signal(config)
        )
        ctl_conns = {c.name: c for c in by_name[CONTROLLER].connectors}
        rec_conns = [ctl_conns[name] for name in RECORDED]
        floor_z[0] = floor_conn.value
        for k in range(n):
            t = k * h
            for comp in order:
                try:
                    do_step(comp, t, h)
                except (
                    Exception
                ) as exc:  # fmpy raises FMICallException on Discard/Error
                    failure = f"{comp.name} fmi2DoStep at t = {t:.3f} s: {exc}"
                    break
                if gauss_seidel:
                    for a, b in connections:
                        b.value = a.value
            if failure is not None:
                break
            if not gauss_seidel:
                for a, b in connections:
                    b.value = a.value
            pos[k + 1] = [c.value for c in pos_conns]
            vel[k + 1] = [c.value for c in vel_conns]
            floor_z[k + 1] = floor_conn.value
            rec[k] = [c.value for c in rec_conns]
        else:
            k = n
    finally:
        for comp in order:
            fmu = getattr(comp, "fmu", None)
            if fmu is not None:
                try:
                    fmu.terminate()
                except (
                    Exception
                ):  # an FMU in the error state may refuse; freeing is what matters
                    pass
                fmu.freeInstance()
            shutil.rmtree(getattr(comp, "unzipdir", ""), ignore_errors=True)
        shutil.rmtree(unzipdir, ignore_errors=True)
    wall = time.perf_counter() - t0
    times = np.arange(n + 1, dtype=np.float64) * h
    engine = "fmpy-gs" if gauss_seidel else "fmpy"
    return _engine_run(
        engine, ssp, config, k, times, pos, rec, vel, floor_z, failure, wall
    )


def _instantiate(comp: object, unzipdir: str, stop_time: float, params: object) -> None:
    """fmpy.ssp's instantiate_fmu up to (not including) fmi2ExitInitializationMode, so that the master can exchange
    the t = 0 values in initialization mode."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.ssp.simulation import set_parameters

    fmu_file = str(Path(unzipdir) / comp.source)  # type: ignore[attr-defined]  # fmpy.ssp's untyped Component
    comp.unzipdir = extract(fmu_file)  # type: ignore[attr-defined]  # as above
    md = read_model_description(fmu_file, validate=False)
    if md.coSimulation is None:
        raise ValueError(f"{fmu_file} has no Co-Simulation interface")
    comp.variables = {v.name: v for v in md.modelVariables}  # type: ignore[attr-defined]  # as above
    comp.fmu = FMU2Slave(  # type: ignore[attr-defined]  # as above
        guid=md.guid,
        unzipDirectory=comp.unzipdir,  # type: ignore[attr-defined]  # as above
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=comp.name,  # type: ignore[attr-defined]  # as above
    )
    comp.fmu.instantiate()  # type: ignore[attr-defined]  # as above
    comp.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)  # type: ignore[attr-defined]  # as above
    set_parameters(comp, params)
    comp.fmu.enterInitializationMode()  # type: ignore[attr-defined]  # as above


def fly(
    engine: str, ssp: Path, config: RunConfig, workdir: Path, compensate: bool = True
) -> EngineRun:
    """Fly ``config``'s run of ``ssp`` in ``engine``; a Jacobi engine flies the run's ``-jacobi`` variant (its
    one-step delay declared to the controller) unless ``compensate`` is false."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if not ssp.is_file():
        raise FileNotFoundError(f"{ssp} is missing: run `make ssp` first")
    jacobi = compensate and engine in JACOBI_ENGINES
    variant = run_ssp(ssp, config.condition, config.controller, workdir, jacobi)
    if engine == "libcosim":
        return _fly_libcosim(variant, config)
    return _fly_fmpy(variant, config, gauss_seidel=engine == "fmpy-gs")


MASTER_RECORDED = (*RECORDED, *(f"plant.{n}" for n in VELOCITY))


@dataclass
class MasterRun:
    times: NDArray[np.float64]
    positions: NDArray[np.float64]
    completed: bool
    wall_time: float
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    """Per t_k: the controller's :data:`RECORDED` outputs and the plant's ``plant.vel.*``."""


def fly_master(config: RunConfig, out_dir: Path) -> MasterRun:
    """sim/run/master.py's run of the same configuration (plant positions at t_k)."""
    from sim.run.master import SimulationDiverged, default_fmu, run_mission

    t0 = time.perf_counter()
    try:
        result = run_mission(
            config,
            fmu_path=default_fmu(config.airframe),
            out_dir=out_dir,
            progress=False,
        )
        log = result.log
    except SimulationDiverged as exc:
        # the partial log up to the divergence (genfromtxt drops the dots from the column names)
        if exc.csv_path is None:
            raise
        data = np.genfromtxt(exc.csv_path, delimiter=",", names=True)
        times = np.atleast_1d(data["time"])
        pos = np.column_stack([np.atleast_1d(data[f"plantpos{a}"]) for a in "xyz"])
        extra = {n: np.atleast_1d(data[n.replace(".", "")]) for n in MASTER_RECORDED}
        return MasterRun(times, pos, False, time.perf_counter() - t0, extra)
    times = log.column("time").copy()
    pos = np.column_stack([log.column(f"plant.pos.{a}") for a in "xyz"])
    extra = {n: log.column(n).copy() for n in MASTER_RECORDED}
    return MasterRun(times, pos, True, time.perf_counter() - t0, extra)


def position_difference(
    run: EngineRun, reference: MasterRun | EngineRun
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(t_k, ‖p_run(t_k) − p_reference(t_k)‖) over the steps both have."""
    n = min(len(run.times), len(reference.times))
    if not np.allclose(run.times[:n], reference.times[:n], atol=1e-9):
        raise ValueError("the two runs sample different times")
    d = np.linalg.norm(run.positions[:n] - reference.positions[:n], axis=1)
    return run.times[:n], d


def max_position_difference(run: EngineRun, reference: MasterRun | EngineRun) -> float:
    """max_k ‖p_run(t_k) − p_reference(t_k)‖ (m)."""
    _, d = position_difference(run, reference)
    return float(np.nanmax(d)) if d.size else math.nan


def first_departure(
    run: EngineRun, reference: MasterRun | EngineRun, tolerance: float
) -> float:
    """The first t_k at which ‖Δp‖ exceeds ``tolerance`` (NaN if never)."""
    t, d = position_difference(run, reference)
    over = np.flatnonzero(d > tolerance)
    return float(t[over[0]]) if over.size else math.nan


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m sim.system.engines", description=SYSTEM_DESCRIPTION
    )
    add_arguments(p)
    return p


def _runs(args: argparse.Namespace) -> list[RunConfig]:
    runs = [
        (c, k)
        for c, k in PAPER_RUNS
        if args.condition in ("paper", c) and args.controller in ("paper", k)
    ]
    return [
        RunConfig(
            condition=c,
            controller=k,
            duration=args.duration,
            step=args.step,
            airframe=args.airframe,
        )
        for c, k in runs
    ]


COMPENSATION = {"on": (True,), "off": (False,), "both": (False, True)}
"""--compensation → the Jacobi engines' variants to fly (plain, then -jacobi)."""


def run(args: argparse.Namespace) -> int:
    """The ``system`` subcommand: fly, compare, print and write the engine × run table; returns an exit status."""
    from sim.run.config import DEFAULT_STEP
    from sim.system.ssp import rewritten_for_step, ssp_path

    engines = list(ENGINES) if args.engine == "all" else [args.engine]
    args.ssp = args.ssp or ssp_path(args.airframe)
    if not args.ssp.is_file():
        raise FileNotFoundError(f"{args.ssp} is missing: run `make ssp` first")
    rows: list[dict[str, object]] = []
    out = Path(args.out) / "system"
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="sim_system_") as tmp:
        ssp = args.ssp
        if args.step != DEFAULT_STEP:
            ssp = rewritten_for_step(args.ssp, args.step, args.airframe, Path(tmp))
        for config in _runs(args):
            master = None
            if not args.no_compare:
                master = fly_master(config, Path(tmp) / "master")
                rows.append(_row("master", config, master.completed, master.wall_time))
                rows[-1]["max_position_difference_m"] = 0.0
                _metrics_into(
                    rows[-1],
                    loop_metrics(
                        config.controller, master.times, master.positions, master.extra
                    ),
                )
                rows[-1]["rms_vs_master"] = 1.0
                print(_format(rows[-1]), flush=True)
            for compensate in COMPENSATION[args.compensation]:
                flown: dict[str, EngineRun] = {}
                for engine in engines:
                    if (
                        engine not in JACOBI_ENGINES
                        and not compensate
                        and args.compensation == "both"
                    ):
                        continue  # nothing to compensate: flown once
                    r = flown[engine] = fly(engine, ssp, config, Path(tmp), compensate)
                    rows.append(_engine_row(engine, config, r, master, flown))
                    print(_format(rows[-1]), flush=True)
    (out / "table.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "table.md").write_text(table_markdown(rows))
    print(table_markdown(rows))
    return 0 if all(r["completed"] for r in rows) else 3


def _engine_row(
    engine: str,
    config: RunConfig,
    r: EngineRun,
    master: MasterRun | None,
    flown: dict[str, EngineRun],
) -> dict[str, object]:
    row = _row(engine, config, r.completed, r.wall_time, r.failure)
    row["latency_declared_s"] = r.latency
    row["flight_diverged"] = flight_divergence(r, config)
    delay = config.step if engine in JACOBI_ENGINES else 0.0
    metrics = loop_metrics(config.controller, r.times, r.positions, r.extra, delay)
    _metrics_into(row, metrics)
    if master is not None:
        row["max_position_difference_m"] = max_position_difference(r, master)
        row["departs_from_master_at_s"] = first_departure(r, master, TOLERANCE)
        reference = loop_metrics(
            config.controller, master.times, master.positions, master.extra
        )
        row["rms_vs_master"] = metrics.rms_e / reference.rms_e
    if engine == "libcosim" and "fmpy" in flown:
        row["max_position_difference_vs_fmpy_m"] = max_position_difference(
            r, flown["fmpy"]
        )
        row["departs_from_fmpy_at_s"] = first_departure(r, flown["fmpy"], TOLERANCE)
    return row


def _metrics_into(row: dict[str, object], m: LoopMetrics) -> None:
    row["rms_e"], row["rms_controller_e"], row["c5_held"] = (
        m.rms_e,
        m.rms_controller_e,
        m.c5_held,
    )


def _row(
    engine: str,
    config: RunConfig,
    completed: bool,
    wall: float,
    failure: str | None = None,
) -> dict[str, object]:
    return {
        "engine": engine,
        "run": config.run_id,
        "step_s": config.step,
        "latency_declared_s": 0.0,
        "duration": config.stop_time,
        "completed": completed,
        "max_position_difference_m": math.nan,
        "max_position_difference_vs_fmpy_m": math.nan,
        "departs_from_master_at_s": math.nan,
        "departs_from_fmpy_at_s": math.nan,
        "wall_time_s": wall,
        "failure": failure,
        "flight_diverged": None,
        "rms_e": math.nan,
        "rms_controller_e": math.nan,
        "rms_vs_master": math.nan,
        "c5_held": None,
    }


def _format(row: dict[str, object]) -> str:
    return (
        # ignored by mypy below: rows hold floats as object
        f"{row['engine']:9s} {row['run']:22s} h={1e3 * row['step_s']:g} ms "  # type: ignore[operator]
        # ignored by mypy below: as above
        f"latency={1e3 * row['latency_declared_s']:g} ms completed={row['completed']} "  # type: ignore[operator]
        f"RMS ‖e‖={row['rms_e']:.4g} ({row['rms_vs_master']:.3g}× master) C5={row['c5_held']} "
        f"max|Δp| vs master={row['max_position_difference_m']:.3g} m "
        f"(> 1 µm from t = {row['departs_from_master_at_s']:.3f} s), "
        f"vs fmpy={row['max_position_difference_vs_fmpy_m']:.3g} m, wall={row['wall_time_s']:.1f} s"
        + (f" ({row['failure']})" if row["failure"] else "")
        + (
            f"; the master would have stopped it: {row['flight_diverged']}"
            if row["flight_diverged"]
            else ""
        )
    )


def _num(x: object) -> str:
    return "—" if isinstance(x, float) and math.isnan(x) else f"{x:.3g}"


def table_markdown(rows: Sequence[dict[str, object]]) -> str:
    lines = [
        "| engine | run | step (ms) | latency declared (ms) | completed | still a flight (master's checks) "
        "| RMS ‖e‖ (true state) | × the master's | C5 | max ‖Δp‖ vs sim/run/master.py (m) | ‖Δp‖ > 1 µm from t = (s) "
        "| max ‖Δp‖ vs fmpy, Jacobi (m) | ‖Δp‖ vs fmpy > 1 µm from t = (s) | wall time (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        done = "yes" if r["completed"] else f"no: {r['failure']}"
        flight = f"no: {r['flight_diverged']}" if r["flight_diverged"] else "yes"
        c5 = "—" if r["c5_held"] is None else ("held" if r["c5_held"] else "violated")
        lines.append(
            # ignored by mypy below: rows hold floats as object
            f"| {r['engine']} | {r['run']} | {1e3 * r['step_s']:g} | {1e3 * r['latency_declared_s']:g} "  # type: ignore[operator]
            f"| {done} | {flight} | {r['rms_e']:.4g} | {r['rms_vs_master']:.3g} | {c5} "
            f"| {_num(r['max_position_difference_m'])} | {_num(r['departs_from_master_at_s'])} "
            f"| {_num(r['max_position_difference_vs_fmpy_m'])} | {_num(r['departs_from_fmpy_at_s'])} "
            f"| {r['wall_time_s']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    return run(_parser().parse_args(argv))


if __name__ == "__main__":
    import sys

    sys.exit(main())
