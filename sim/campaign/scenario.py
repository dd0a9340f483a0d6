"""The plant scenario of one campaign run: typed, range-checked, with units, refused before anything flies.

A *run* is controller + gains file + the built-in mission + a :class:`Scenario`. Every field has a unit and an
allowed range (:data:`FIELDS`); :func:`scenario_from_mapping` refuses an unknown name, a wrong type or a value out of
range with a :class:`ScenarioError` naming the field, the value and what is allowed.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from sim.runs import DEFAULT_FLOOR_Z_NED, RunConfig
from sim.vehicle import PayloadParams

REFERENCE_ROPE_LENGTH = PayloadParams().length
"""m; with a longer rope the floor is moved down by the difference, so the ball starts as high above it as in the
reference scene (otherwise a 1-m rope would start with the ball 0.9 m below the floor, i.e. diverged)."""


class ScenarioError(ValueError):
    """A scenario field refused before any run: names the field, the value and the allowed range."""


@dataclass(frozen=True)
class FieldSpec:
    kind: type
    lo: float
    hi: float
    unit: str
    doc: str


FIELDS: dict[str, FieldSpec] = {
    "duration": FieldSpec(float, 0.01, 60.0, "s", "simulated horizon (the mission is the FMU's lemniscate)"),
    "step": FieldSpec(float, 0.001, 0.02, "s", "communication step = controller tick"),
    "ball_mass": FieldSpec(float, 0.0, 2.0, "kg", "slung ball; 0 = no payload (X8 alone, rope fields unused)"),
    "rope_length": FieldSpec(float, 0.05, 2.0, "m", "unstretched rope length"),
    "rope_elements": FieldSpec(int, 1, 40, "", "ANCF cable elements"),
    "rope_youngs_modulus": FieldSpec(float, 1e7, 1e11, "Pa", "rope stiffness (Ø 14 mm rope)"),
    "wind_n": FieldSpec(float, -15.0, 15.0, "m/s", "mean wind, NED north (air velocity)"),
    "wind_e": FieldSpec(float, -15.0, 15.0, "m/s", "mean wind, NED east"),
    "wind_d": FieldSpec(float, -5.0, 5.0, "m/s", "mean wind, NED down"),
    "gust_intensity": FieldSpec(float, 0.0, 5.0, "m/s", "Dryden σ_u = σ_v (horizontal gust RMS); 0 = no gusts"),
    "gust_altitude": FieldSpec(float, 1.0, 300.0, "m", "altitude of the Dryden low-altitude scale lengths"),
    "motor_fault_index": FieldSpec(int, 0, 8, "", "faulty motor 1..8 (simulator numbering); 0 = none"),
    "motor_fault_efficiency": FieldSpec(float, 0.0, 1.0, "", "thrust delivered / commanded by the faulty motor"),
    "motor_fault_time": FieldSpec(float, 0.0, 60.0, "s", "time the fault starts"),
    "offset_n": FieldSpec(float, -2.0, 2.0, "m", "initial position offset, NED north"),
    "offset_e": FieldSpec(float, -2.0, 2.0, "m", "initial position offset, NED east"),
    "offset_d": FieldSpec(float, -2.0, 0.2, "m", "initial position offset, NED down (+ = lower)"),
    "offset_vn": FieldSpec(float, -3.0, 3.0, "m/s", "initial velocity offset, NED north"),
    "offset_ve": FieldSpec(float, -3.0, 3.0, "m/s", "initial velocity offset, NED east"),
    "offset_vd": FieldSpec(float, -3.0, 3.0, "m/s", "initial velocity offset, NED down"),
    "noise_position": FieldSpec(float, 0.0, 1.0, "m", "σ of white measurement noise on each position axis"),
    "noise_velocity": FieldSpec(float, 0.0, 2.0, "m/s", "σ on each velocity axis"),
    "noise_attitude": FieldSpec(float, 0.0, 0.5, "rad", "σ of a random rotation about each body axis"),
    "noise_rate": FieldSpec(float, 0.0, 2.0, "rad/s", "σ on each body rate"),
    "delay_steps": FieldSpec(int, 0, 50, "steps", "measurement delay (the FMU sees the state of n steps ago)"),
    "seed": FieldSpec(int, 0, 2**32 - 1, "", "noise and gust seed; by default derived from the other fields"),
}  # fmt: skip


@dataclass(frozen=True)
class Scenario:
    """Defaults: the paper's off-nominal plant (reference ball and rope), still air, no fault, no noise, 2 s."""

    duration: float = 2.0
    step: float = 0.005
    ball_mass: float = PayloadParams().ball_mass
    rope_length: float = REFERENCE_ROPE_LENGTH
    rope_elements: int = 10
    rope_youngs_modulus: float = PayloadParams().youngs_modulus
    wind_n: float = 0.0
    wind_e: float = 0.0
    wind_d: float = 0.0
    gust_intensity: float = 0.0
    gust_altitude: float = 3.0
    motor_fault_index: int = 0
    motor_fault_efficiency: float = 1.0
    motor_fault_time: float = 0.0
    offset_n: float = 0.0
    offset_e: float = 0.0
    offset_d: float = 0.0
    offset_vn: float = 0.0
    offset_ve: float = 0.0
    offset_vd: float = 0.0
    noise_position: float = 0.0
    noise_velocity: float = 0.0
    noise_attitude: float = 0.0
    noise_rate: float = 0.0
    delay_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for f in fields(self):
            _check(f.name, getattr(self, f.name), "scenario")
        if self.duration < self.step:
            raise ScenarioError(
                f"duration = {self.duration!r} s is shorter than step = {self.step!r} s: allowed duration ≥ step"
            )

    @property
    def has_payload(self) -> bool:
        return self.ball_mass > 0.0

    @property
    def wind(self) -> tuple[float, float, float]:
        return (self.wind_n, self.wind_e, self.wind_d)

    def mission_config(
        self, controller: str, gains_file: str = "", max_error_norm: float = 50.0
    ) -> RunConfig:
        overrides: dict[str, float] = {}
        floor = DEFAULT_FLOOR_Z_NED
        if self.has_payload:
            overrides = {
                "ball_mass": self.ball_mass,
                "length": self.rope_length,
                "youngs_modulus": self.rope_youngs_modulus,
            }
            floor += self.rope_length - REFERENCE_ROPE_LENGTH
        return RunConfig(
            condition="offnominal" if self.has_payload else "nominal",
            controller=controller,  # type: ignore[arg-type]
            duration=self.duration,
            step=self.step,
            rope_elements=self.rope_elements,
            floor_z_ned=floor,
            max_error_norm=max_error_norm,
            gains_file=gains_file,
            payload_overrides=overrides,
        )

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _check(name: str, value: object, where: str) -> Any:
    spec = FIELDS.get(name)
    if spec is None:
        raise ScenarioError(
            f"{where}: unknown scenario field {name!r}; allowed: {', '.join(FIELDS)}"
        )
    unit = f" {spec.unit}" if spec.unit else ""
    allowed = (
        f"allowed {spec.kind.__name__} in [{spec.lo:g}, {spec.hi:g}]{unit} ({spec.doc})"
    )
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{where}: {name} = {value!r} is not a number; {allowed}")
    if spec.kind is int and not isinstance(value, int):
        raise ScenarioError(f"{where}: {name} = {value!r} is not an integer; {allowed}")
    if not (math.isfinite(value) and spec.lo <= value <= spec.hi):
        raise ScenarioError(f"{where}: {name} = {value!r} is out of range; {allowed}")
    return value


def check_field(name: str, value: object, where: str) -> Any:
    """One field on its own (for design bounds and values before a scenario is built)."""
    return _check(name, value, where)


def scenario_from_mapping(
    values: Mapping[str, object], where: str = "scenario", *, derive_seed: bool = True
) -> Scenario:
    """A :class:`Scenario` from plain values; ``seed`` absent → derived from the other fields, so the same scenario
    gets the same noise on any worker (seeds belong to runs, not to workers)."""
    for name, value in values.items():
        _check(name, value, where)
    clean: dict[str, Any] = {
        k: (float(v) if FIELDS[k].kind is float else int(v))  # type: ignore[arg-type, call-overload]
        for k, v in values.items()
    }
    try:
        sc = Scenario(**clean)
    except ScenarioError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    if not sc.has_payload:
        # without a payload the rope fields change nothing: one run (one id) instead of copies of it
        d = Scenario()
        sc = replace(sc, rope_length=d.rope_length, rope_elements=d.rope_elements,
                     rope_youngs_modulus=d.rope_youngs_modulus)  # fmt: skip
    if derive_seed and "seed" not in values:
        digest = hashlib.sha256(
            json.dumps(sc.as_dict(), sort_keys=True).encode()
        ).digest()
        sc = replace(sc, seed=int.from_bytes(digest[:4], "little"))
    return sc
