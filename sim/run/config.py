"""Run configurations of the paper's experiment (§V): which condition, which controller, how long, how fine.

A :class:`RunConfig` is everything the co-simulation master needs to fly one run: the plant to build (its airframe,
default the X8; nominal = the vehicle alone, offnominal = plus the rope-slung ball the controller knows nothing
about), the FMU parameters to set,
the horizon and the communication step, and the divergence bounds that stop a run that has left physics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal, get_args

from sim.plant.airframe import DEFAULT_AIRFRAME, load_airframe

Condition = Literal["nominal", "offnominal"]
ControllerName = Literal["funnel", "classical", "baseline"]
YawReferenceName = Literal["smooth", "tangent_step"]

CONDITIONS: tuple[Condition, ...] = get_args(Condition)
CONTROLLERS: tuple[ControllerName, ...] = get_args(ControllerName)
YAW_REFERENCES: tuple[YawReferenceName, ...] = get_args(YawReferenceName)
"""The FMU's ``yaw_reference``: smooth (C², default) or tangent_step (the reference simulator's step at take-off)."""

#: The four runs the paper's claims are about (Figs. 4–7); baseline runs are reported beside them, never claimed.
PAPER_RUNS: tuple[tuple[Condition, ControllerName], ...] = (
    ("nominal", "funnel"),
    ("nominal", "classical"),
    ("offnominal", "funnel"),
    ("offnominal", "classical"),
)
ALL_RUNS: tuple[tuple[Condition, ControllerName], ...] = (
    *PAPER_RUNS,
    ("nominal", "baseline"),
    ("offnominal", "baseline"),
)

DEFAULT_DURATION = 21.5
"""s; the paper's horizon (reference §10.3): trajectory to 20.16 s, then hover at the last waypoint."""
DEFAULT_STEP = 0.005
"""s; 200 Hz, one controller tick per communication step (reference §3)."""
DEFAULT_ROPE_ELEMENTS = 10
"""ANCF cable elements of the reference rope (§11)."""

DEFAULT_FLOOR_Z_NED = 0.25
"""m, NED z of the reference scene's floor top (Chrono Y = −0.25 m, §11). The run is declared diverged when the ball
centre (offnominal) or the vehicle COM (nominal) goes below it, i.e. z_ned > this. Nothing collides with the floor in
the reference either, so passing through it means the vehicle fell; the ball starts 0.066 m above it."""
DEFAULT_MAX_ROPE_STRAIN = 0.05
"""Relative rope elongation (stretch / unstretched length) beyond which the rope model has blown up: the hanging ball
strains the reference rope by ≈ 2e-5, and even 10 g of acceleration stays below 1e-3."""
DEFAULT_MAX_ERROR_NORM = 50.0
"""‖e‖ above which the vehicle has flown away (the mission spans a few metres)."""


def _check_choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(allowed)}, got {value!r}")


@dataclass(frozen=True)
class RunConfig:
    """One co-simulation run. ``fmu_parameters`` overrides/extends what :meth:`parameters` sets on the FMU."""

    condition: Condition
    controller: ControllerName
    yaw_reference: YawReferenceName = "smooth"
    duration: float = DEFAULT_DURATION
    step: float = DEFAULT_STEP
    rope_elements: int = DEFAULT_ROPE_ELEMENTS
    substeps: int = 1
    """Plant solver substeps per communication step (thrusts held across them)."""
    actuator_delay: float = 0.0
    """s; the plant's actuator dead time: the thrusts the FMU computed at t_k act from t_k + this (the first thrust
    until then). A whole number of solver substeps (step / substeps each), so that the plant can switch the thrust
    exactly there (:meth:`sim.plant.exudyn_plant.MultirotorPlant.run`'s ``input_delay``). 0: the thrusts act over
    [t_k, t_k + h]."""
    floor_z_ned: float = DEFAULT_FLOOR_Z_NED
    max_rope_strain: float = DEFAULT_MAX_ROPE_STRAIN
    max_error_norm: float = DEFAULT_MAX_ERROR_NORM
    gains_file: str = ""
    """Empty: the FMU's built-in gains for the selected controller."""
    mission_file: str = ""
    """Empty: the FMU's built-in lemniscate mission."""
    fmu_parameters: Mapping[str, float | int | str | bool] = field(default_factory=dict)
    payload_overrides: Mapping[str, float | int | bool] = field(default_factory=dict)
    """Fields of :class:`sim.plant.vehicle.PayloadParams` to change (offnominal only), e.g. for a diverging test."""
    airframe: str = DEFAULT_AIRFRAME
    """The vehicle: a name in config/airframes/ or the path of an airframe file (sim.plant.airframe); the plant is built
    from it and its FMU is build/FunnelMRAC-<name>.fmu (the X8's: build/FunnelMRAC.fmu)."""
    airframe_overrides: Mapping[str, float] = field(default_factory=dict)
    """Plant-only changes to the airframe (``mass``, ``inertia_scale``, ``motors[0].efficiency``, …): the plant
    flies them, the controller FMU keeps its nominal airframe and is not told."""

    def __post_init__(self) -> None:
        _check_choice("condition", self.condition, CONDITIONS)
        _check_choice("controller", self.controller, CONTROLLERS)
        _check_choice("yaw_reference", self.yaw_reference, YAW_REFERENCES)
        if not (self.duration > 0.0):
            raise ValueError(f"duration must be > 0 s, got {self.duration!r}")
        if not (self.step > 0.0):
            raise ValueError(f"step must be > 0 s, got {self.step!r}")
        if self.duration < self.step:
            raise ValueError(
                f"duration {self.duration} s is shorter than one step {self.step} s"
            )
        if int(self.rope_elements) != self.rope_elements or self.rope_elements < 1:
            raise ValueError(
                f"rope elements must be an integer >= 1, got {self.rope_elements!r}"
            )
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        if not (math.isfinite(self.actuator_delay) and self.actuator_delay >= 0.0):
            raise ValueError(
                f"actuator_delay must be a finite number >= 0 s, got {self.actuator_delay!r}"
            )
        grid = self.step / self.substeps
        if abs(self.input_delay_substeps * grid - self.actuator_delay) > 1e-9 * max(
            grid, self.actuator_delay
        ):
            raise ValueError(
                f"actuator_delay = {self.actuator_delay!r} s is not a whole number of plant substeps "
                f"(step / substeps = {grid:g} s): the plant switches the thrust only at a substep; "
                f"raise substeps (e.g. {round(self.step / 0.001)} for a 1-ms grid) or round the delay"
            )
        # refused here, before any FMU is loaded or plant built (AirframeError is a ValueError)
        load_airframe(self.airframe, self.airframe_overrides)

    @property
    def run_id(self) -> str:
        """``"<condition>/<controller>"``, the key of the run in ``summary.json``."""
        return f"{self.condition}/{self.controller}"

    @property
    def has_payload(self) -> bool:
        return self.condition == "offnominal"

    @property
    def n_steps(self) -> int:
        """Communication steps k = 0..N−1, each from t_k = k·h to t_k + h; N·h is the horizon rounded to a step."""
        return max(1, round(self.duration / self.step))

    @property
    def input_delay_substeps(self) -> int:
        """:attr:`actuator_delay` in plant solver substeps."""
        return round(self.actuator_delay * self.substeps / self.step)

    @property
    def stop_time(self) -> float:
        return self.n_steps * self.step

    def parameters(self) -> dict[str, float | int | str | bool]:
        """FMU parameters by variable name; ``controller`` is the enumeration item name, resolved by the wrapper."""
        params: dict[str, float | int | str | bool] = {
            "controller": self.controller,
            "reference": "mission",
            "yaw_reference": self.yaw_reference,
        }
        if self.gains_file:
            params["gains_file"] = self.gains_file
        if self.mission_file:
            params["mission_file"] = self.mission_file
        params.update(self.fmu_parameters)
        return params

    def metadata(self) -> dict[str, object]:
        return {
            "condition": self.condition,
            "controller": self.controller,
            "yaw_reference": self.yaw_reference,
            "duration": self.duration,
            "step": self.step,
            "n_steps": self.n_steps,
            "rope_elements": self.rope_elements if self.has_payload else None,
            "substeps": self.substeps,
            "actuator_delay": self.actuator_delay,
            "payload": self.has_payload,
            "payload_overrides": dict(self.payload_overrides),
            "airframe": self.airframe,
            "airframe_overrides": dict(self.airframe_overrides),
            "divergence_bounds": {
                "floor_z_ned": self.floor_z_ned,
                "floor_applies_to": "ball centre"
                if self.has_payload
                else "vehicle COM",
                "max_rope_strain": self.max_rope_strain,
                "max_error_norm": self.max_error_norm,
            },
            "fmu_parameters": self.parameters(),
        }


def parse_run_id(run_id: str) -> tuple[Condition, ControllerName]:
    """``"<condition>/<controller>"`` → its parts; raises ValueError naming the valid ids."""
    for condition, controller in ALL_RUNS:
        if run_id == f"{condition}/{controller}":
            return condition, controller
    valid = ", ".join(f"{c}/{k}" for c, k in ALL_RUNS)
    raise ValueError(f"unknown run id {run_id!r}; one of {valid}")
