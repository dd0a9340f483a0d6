"""One campaign task = one run, on whatever process Dask picks; returns one result row (a plain dict).

**FMU once per process.** The FMU's bytes travel with the task (scattered once by the client, so they cross the
network once per worker, and no shared filesystem is assumed). The first task on a process checks their SHA-256,
writes and extracts them once, reads the modelDescription once and keeps the shared library loaded (one extra
``dlopen`` held for the process's life, so every later instance finds it mapped). Later tasks with the same hash
reuse all of that: :data:`STATS` counts extractions and reuses. The plant is built per task.

**Outcomes.** ``completed``, ``diverged`` (a physics result: cause and time from the master), ``plant_failure``
(the exudyn plant could not go on even after its rescue of failed steps: says nothing about the controller) or
``error`` (a software failure, including gains the FMU refuses at initialisation, with the FMU's own message). An
exception never escapes :func:`fly`, so one bad run cannot stop a campaign. ``plant_retries`` counts the failed
plant steps the run survived (sim/plant/exudyn_plant.py, "Rescue of a failed step").
"""

from __future__ import annotations

import atexit
import ctypes
import hashlib
import os
import shutil
import signal
import socket
import tempfile
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim.plant.airframe import load_airframe
from sim.report.metrics import Band
from sim.run.fmu_slave import FmuError, FmuSlave

KILL_ONCE_ENV = "SIM_CAMPAIGN_KILL_ONCE"
"""Fault injection for the tests: a path; the first run that finds it absent creates it and SIGKILLs its own
worker process 0.1 s into the flight (what a node failure mid-run looks like to Dask)."""
KILL_AT = 0.1

STATS: dict[str, int] = {"fmu_extractions": 0, "fmu_reuses": 0}


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run, all by value (no paths that exist only on the client)."""

    run_id: str
    campaign: str
    controller: str
    scenario: Mapping[str, Any]
    fmu_sha256: str
    gains_name: str = ""
    gains_bytes: bytes | None = None
    gains_sha256: str = ""
    keep_series: bool = False
    labels: Mapping[str, Any] = field(default_factory=dict)
    """Design bookkeeping copied into the row (design point index, candidate id, …)."""

    def identity(self) -> dict[str, Any]:
        """The row's columns that say which run it is (the metrics and the status come after them)."""
        return {
            "run_id": self.run_id,
            "campaign": self.campaign,
            "controller": self.controller,
            "gains": self.gains_name,
            "gains_sha256": self.gains_sha256,
            "fmu_sha256": self.fmu_sha256,
            **dict(self.labels),
            **{f"sc.{k}": v for k, v in self.scenario.items()},
        }


@dataclass
class _Extracted:
    path: Path
    template: FmuSlave
    library: ctypes.CDLL | None


_FMUS: dict[str, _Extracted] = {}
_GAINS: dict[str, Path] = {}
_WORKDIR: list[Path] = []


def _workdir() -> Path:
    if not _WORKDIR:
        d = Path(tempfile.mkdtemp(prefix="sim-campaign-"))
        atexit.register(shutil.rmtree, d, True)
        _WORKDIR.append(d)
    return _WORKDIR[0]


def cached_fmu(fmu_bytes: bytes, sha256: str) -> _Extracted:
    """The process's extracted FMU for ``sha256``; extracted on first use after checking the bytes' hash."""
    hit = _FMUS.get(sha256)
    if hit is not None:
        STATS["fmu_reuses"] += 1
        return hit
    actual = hashlib.sha256(fmu_bytes).hexdigest()
    if actual != sha256:
        raise ValueError(f"FMU bytes hash {actual[:12]}… ≠ expected {sha256[:12]}…")
    d = _workdir() / f"fmu-{sha256[:16]}"
    d.mkdir(exist_ok=True)
    path = d / "FunnelMRAC.fmu"
    path.write_bytes(fmu_bytes)
    template = FmuSlave(path, instance_name="template")
    from fmpy import platform, sharedLibraryExtension

    so = (
        Path(str(template._unzip_dir))
        / "binaries"
        / platform
        / f"{template.model_identifier}{sharedLibraryExtension}"
    )
    library = ctypes.CDLL(str(so)) if so.is_file() else None
    entry = _Extracted(path, template, library)
    _FMUS[sha256] = entry
    STATS["fmu_extractions"] += 1
    return entry


def _band(airframe: str) -> Band:
    """The airframe's per-motor thrust band, N (what the run's requested thrusts are judged against)."""
    from sim.report.results import thrust_band

    return thrust_band(load_airframe(airframe))


def _gains_path(task: RunTask) -> str:
    if task.gains_bytes is None:
        return ""
    p = _GAINS.get(task.gains_sha256)
    if p is None:
        actual = hashlib.sha256(task.gains_bytes).hexdigest()
        if actual != task.gains_sha256:
            raise ValueError(
                f"gains bytes hash {actual[:12]}… ≠ {task.gains_sha256[:12]}…"
            )
        p = _workdir() / f"gains-{task.gains_sha256[:16]}.json"
        p.write_bytes(task.gains_bytes)
        _GAINS[task.gains_sha256] = p
    return str(p)


def _maybe_kill_self() -> None:
    marker = os.environ.get(KILL_ONCE_ENV)
    if marker and not Path(marker).exists():
        Path(marker).write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)


def _with_fault_injection(actuate: Any) -> Any:
    if not os.environ.get(KILL_ONCE_ENV):
        return actuate

    def hooked(t: float, thrusts: NDArray[np.float64]) -> NDArray[np.float64]:
        if t >= KILL_AT:
            _maybe_kill_self()
        return actuate(t, thrusts)  # type: ignore[no-any-return]  # the wrapped hook is Any

    return hooked


def _read_csv(path: Path) -> dict[str, NDArray[np.float64]]:
    from pyarrow import csv

    table = csv.read_csv(path)
    return {
        n: table[n].to_numpy(zero_copy_only=False).astype(float)
        for n in table.column_names
    }


def metrics_row(
    log: Mapping[str, NDArray[np.float64]],
    band: Band,
    actuator_delay: float = 0.0,
) -> dict[str, float | int]:
    """The campaign's metrics of one (possibly partial) run log against the flown airframe's thrust ``band``;
    ``actuator_delay`` (s) aligns the true error (:func:`sim.report.metrics.true_error`)."""
    from sim.report.metrics import mission_error, rms, run_metrics, true_error

    nan = float("nan")
    if len(log.get("time", ())) == 0:
        return {}
    m = run_metrics(log, band=band)
    margin = m.funnel_margin
    tension = np.asarray(log.get("plant.rope.tension", [nan]), dtype=float)
    return {
        "rms_e": m.error.rms,
        "max_e": m.error.max,
        "l2_e": m.error.l2,
        "rms_user_e": m.user_error.rms,
        "rms_true_e": rms(true_error(log, actuator_delay)),
        "rms_mission_e": rms(mission_error(log)),
        "min_H": nan if m.min_H is None else m.min_H,
        "c5_margin_min": nan if margin is None else margin.min,
        "c5_violations": 0 if margin is None else margin.violations,
        "saturated_fraction": m.thrust.saturated_fraction,
        "saturated_fraction_after_transient": m.thrust.after_transient.saturated_fraction,
        "max_rope_tension": float(np.nanmax(tension))
        if np.isfinite(tension).any()
        else nan,
        "t_end": m.t_end,
        "steps": m.samples,
    }


def fly(task: RunTask, fmu_bytes: bytes) -> dict[str, Any]:
    """Fly one run and return its row; never raises (an exception becomes an ``error`` row)."""
    from sim.campaign.hooks import ScenarioModels
    from sim.campaign.scenario import scenario_from_mapping
    from sim.run.master import SimulationDiverged, run_mission
    from sim.run.record import stop_status

    t0 = time.perf_counter()
    c0 = time.process_time()
    row: dict[str, Any] = {
        **task.identity(),
        "status": "error",
        "cause": "",
        "stop_time": float("nan"),
        "message": "",
        "run_wall_time": float("nan"),
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    series: dict[str, NDArray[np.float64]] | None = None
    out = Path(tempfile.mkdtemp(prefix="run-", dir=_workdir()))
    try:
        fmu = cached_fmu(fmu_bytes, task.fmu_sha256)
        sc = scenario_from_mapping(task.scenario, f"run {task.run_id}")
        config = sc.mission_config(task.controller, _gains_path(task))
        models = ScenarioModels(sc)
        try:
            result = run_mission(
                config,
                fmu_path=fmu.path,
                out_dir=out,
                progress=False,
                plant_factory=models.build_plant,
                measure=models.measure,
                actuate=_with_fault_injection(models.actuate),
                slave_factory=lambda _p, name: fmu.template.sibling(name),
                fmu_logging="warnings",
            )
            series = result.log.as_dict()
            row["status"] = "completed"
            row["run_wall_time"] = float(result.timers.total)
            row["plant_retries"] = len(result.record.plant_retries or ())
        except SimulationDiverged as exc:
            row["status"] = stop_status(exc.cause)
            row.update(cause=exc.cause, stop_time=float(exc.time), message=exc.detail)
            if exc.csv_path is not None and exc.csv_path.is_file():
                series = _read_csv(exc.csv_path)
                meta = exc.csv_path.with_suffix(".json")
                if meta.is_file():
                    import json

                    sidecar = json.loads(meta.read_text())
                    row["run_wall_time"] = float(sidecar["wall_time"]["total"])
                    row["plant_retries"] = len(sidecar.get("plant_retries") or ())
        except FmuError as exc:
            # Raised before the first doStep: the FMU refused the configuration (e.g. gains breaking a
            # Theorem IV.1 condition); its own message says which.
            row.update(cause="fmu_refused", stop_time=0.0, message=str(exc))
        if series is not None:
            row.update(metrics_row(series, _band(sc.airframe), sc.actuator_delay))
    except Exception as exc:  # one broken run is a row, not the end of the campaign
        row.update(
            status="error",
            cause=type(exc).__name__,
            message=f"{exc}\n{traceback.format_exc(limit=4)}",
        )
    finally:
        shutil.rmtree(out, ignore_errors=True)
    row["fmu_extractions"] = STATS["fmu_extractions"]
    row["task_wall_time"] = time.perf_counter() - t0
    row["task_cpu_time"] = time.process_time() - c0
    if task.keep_series and series is not None:
        row["_series"] = series
    return row
