"""What the master records of a run: its JSON sidecar (``<out>/<condition>/<controller>.json``, beside the CSV) and
the divergence taxonomy the master decides with.

The master writes a :class:`RunRecord`; the report reads it back with :meth:`RunRecord.from_json`, which also
accepts the sidecars of older versions (fields they lack are None). Kept free of the plant and the FMU wrapper so
that ``python -m sim report`` loads neither.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import ClassVar

from sim.records import JsonRecord


class MasterCause(StrEnum):
    """Why the master itself stopped a run (the plant's own causes are
    :class:`sim.plant.exudyn_plant.PlantDivergence`'s:
    solver failure, non-finite state, rope overstretch, invalid thrust)."""

    BELOW_FLOOR = "below_floor"
    """The ball centre (offnominal) or the COM (nominal) went below the floor: the vehicle fell."""
    ERROR_BOUND = "error_bound"
    """‖e‖ beyond the run's bound: the vehicle flew away."""
    FMU_NON_FINITE = "fmu_non_finite_output"
    """The FMU returned a non-finite thrust."""
    FMU_ERROR = "fmu_error"
    """An FMU call failed."""


SOFTWARE_CAUSES: frozenset[str] = frozenset(
    {MasterCause.FMU_ERROR, MasterCause.FMU_NON_FINITE}
)
"""Divergence causes that are software failures (the FMU failed), a bug to fix: ``python -m sim`` exits non-zero for
them. Every other cause is a plant that left physics, a finding, except the plant failures below."""
PLANT_FAILURE_CAUSES: frozenset[str] = frozenset({"solver_failure"})
"""Causes where the instrument, not the controller, could not go on: exudyn's Newton failed even after the plant's
rescue (``sim.plant.exudyn_plant.PlantDivergence.SOLVER``; sim/plant/exudyn_plant.py, "Rescue of a failed step"). Such
a run says nothing about the controller, so its status is ``plant_failure``, counted apart from ``diverged``."""


def stop_status(cause: str) -> str:
    """The status of a run stopped early for ``cause``: ``error`` (software), ``plant_failure`` or ``diverged``."""
    if cause in SOFTWARE_CAUSES:
        return "error"
    return "plant_failure" if cause in PLANT_FAILURE_CAUSES else "diverged"


@dataclass(frozen=True)
class Divergence(JsonRecord):
    """Why and when a run stopped early."""

    time: float
    cause: str
    detail: str

    @property
    def is_software(self) -> bool:
        return self.cause in SOFTWARE_CAUSES

    @property
    def status(self) -> str:
        """:func:`stop_status` of the cause."""
        return stop_status(self.cause)

    def text(self) -> str:
        return f"stopped at t = {self.time:.3f} s: {self.cause} ({self.detail})"

    @classmethod
    def from_json(cls, d: object) -> Divergence | None:
        """The sidecar's ``"divergence"`` (None when the run completed); raises ValueError on a malformed one."""
        if d is None:
            return None
        if not isinstance(d, Mapping) or not {"time", "cause", "detail"} <= d.keys():
            raise ValueError(
                f"divergence must be null or {{time, cause, detail}}, got {d!r}"
            )
        return cls(float(d["time"]), str(d["cause"]), str(d["detail"]))


@dataclass(frozen=True)
class GainsRecord(JsonRecord):
    """The gains file the FMU instance loaded: its parsed content, or why it could not be read."""

    OPTIONAL: ClassVar[frozenset[str]] = frozenset({"values", "error"})

    source: str
    values: dict[str, object] | None = None
    error: str | None = None

    @classmethod
    def from_json(cls, d: object) -> GainsRecord | None:
        if not isinstance(d, Mapping) or "source" not in d:
            return None
        values = d.get("values")
        error = d.get("error")
        return cls(
            str(d["source"]),
            dict(values) if isinstance(values, Mapping) else None,
            str(error) if error is not None else None,
        )


@dataclass(frozen=True)
class FmuRecord(JsonRecord):
    """Which FMU flew the run, with which parameters and gains."""

    path: str
    sha256: str | None
    guid: str | None
    model_identifier: str | None
    generation_tool: str | None
    parameters: Mapping[str, object]
    gains: GainsRecord | None
    """None in sidecars written before the master recorded the gains."""

    @property
    def yaw_reference(self) -> str | None:
        """The ``yaw_reference`` the run set; None for a run that predates the parameter."""
        y = self.parameters.get("yaw_reference")
        return None if y is None else str(y)

    @classmethod
    def from_json(cls, d: object) -> FmuRecord | None:
        if not isinstance(d, Mapping) or "path" not in d:
            return None
        params = d.get("parameters")

        def text(key: str) -> str | None:
            v = d.get(key)
            return None if v is None else str(v)

        return cls(
            path=str(d["path"]),
            sha256=text("sha256"),
            guid=text("guid"),
            model_identifier=text("model_identifier"),
            generation_tool=text("generation_tool"),
            parameters=dict(params) if isinstance(params, Mapping) else {},
            gains=GainsRecord.from_json(d.get("gains")),
        )


def _float(d: Mapping[str, object], key: str) -> float | None:
    v = d.get(key)
    return float(v) if isinstance(v, int | float) else None


@dataclass(frozen=True)
class RunRecord(JsonRecord):
    """The run's JSON sidecar. ``config`` is :meth:`sim.run.config.RunConfig.metadata`, written inline after ``run``."""

    run: str
    config: dict[str, object]
    steps_completed: int | None
    rows: int | None
    simulated_time: float | None
    divergence: Divergence | None
    initial_thrust: list[float] | None
    plant_loop: str | None
    csv: str | None
    columns: int | None
    wall_time: dict[str, object] | None
    """:meth:`sim.run.master.Timers.as_dict`: seconds per part of the run."""
    real_time_factor: float | None
    fmu: FmuRecord | None
    plant: dict[str, object] | None
    plant_retries: list[dict[str, object]] | None
    """Each rescue of a failed plant step (``sim.plant.exudyn_plant.PlantRetry``: time, action, detail); [] when none
    was needed, None in sidecars written before the plant had the rescue."""
    versions: dict[str, str] | None
    git_commit: str | None
    created: str | None

    INITIAL_THRUST_NOTE: ClassVar[str] = (
        "u_0 from doStep(0, h); the plant initialised its solver with it (initial_thrust=None)"
    )

    @property
    def diverged(self) -> bool:
        return self.divergence is not None

    @property
    def status(self) -> str:
        """``completed``, or the :func:`stop_status` of why it stopped."""
        return "completed" if self.divergence is None else self.divergence.status

    def wall_total(self) -> float | None:
        w = self.wall_time
        total = w.get("total") if w is not None else None
        return float(total) if isinstance(total, int | float) else None

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {"run": self.run, **self.config}
        for key, value in super().to_json().items():
            if key in ("run", "config"):
                continue
            if key == "divergence":
                out["status"] = self.status
                out["diverged"] = self.diverged
            out[key] = value
            if key == "initial_thrust":
                out["initial_thrust_note"] = self.INITIAL_THRUST_NOTE
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, object]) -> RunRecord:
        """A sidecar as read back; raises ValueError (naming the field) on a malformed one."""
        if not isinstance(d.get("run"), str):
            raise ValueError(f'no "run" id (got {d.get("run")!r})')

        def mapping(key: str) -> dict[str, object] | None:
            v = d.get(key)
            return dict(v) if isinstance(v, Mapping) else None

        def integer(key: str) -> int | None:
            v = d.get(key)
            return v if isinstance(v, int) and not isinstance(v, bool) else None

        def text(key: str) -> str | None:
            v = d.get(key)
            return None if v is None else str(v)

        thrust = d.get("initial_thrust")
        versions = mapping("versions")
        known = set(cls.__dataclass_fields__) | {
            "status",
            "diverged",
            "initial_thrust_note",
        }
        diverged = d.get("diverged")
        divergence = Divergence.from_json(d.get("divergence"))
        if isinstance(diverged, bool) and diverged != (divergence is not None):
            raise ValueError(
                f'"diverged" is {diverged} but "divergence" is {d.get("divergence")!r}'
            )
        return cls(
            run=str(d["run"]),
            config={k: v for k, v in d.items() if k not in known},
            steps_completed=integer("steps_completed"),
            rows=integer("rows"),
            simulated_time=_float(d, "simulated_time"),
            divergence=divergence,
            initial_thrust=[float(x) for x in thrust]
            if isinstance(thrust, list)
            else None,
            plant_loop=text("plant_loop"),
            csv=text("csv"),
            columns=integer("columns"),
            wall_time=mapping("wall_time"),
            real_time_factor=_float(d, "real_time_factor"),
            fmu=FmuRecord.from_json(d.get("fmu")),
            plant=mapping("plant"),
            plant_retries=[dict(r) for r in retries if isinstance(r, Mapping)]
            if isinstance(retries := d.get("plant_retries"), list)
            else None,
            versions={str(k): str(v) for k, v in versions.items()}
            if versions is not None
            else None,
            git_commit=text("git_commit"),
            created=text("created"),
        )
