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
from dataclasses import Field, asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from sim.plant.airframe import (
    DEFAULT_AIRFRAME,
    INERTIA_SCALE,
    AirframeError,
    load_airframe,
)
from sim.plant.vehicle import PayloadParams
from sim.run.config import DEFAULT_FLOOR_Z_NED, RunConfig

REFERENCE_ROPE_LENGTH = PayloadParams().length
"""m; with a longer rope the floor is moved down by the difference, so the ball starts as high above it as in the
reference scene (otherwise a 1-m rope would start with the ball 0.9 m below the floor, i.e. diverged)."""


class ScenarioError(ValueError):
    """A scenario field refused before any run: names the field, the value and the allowed range."""


SPEC = "scenario_field"
"""The key of a :class:`Scenario` field's metadata that declares it (:func:`_field`)."""


@dataclass(frozen=True)
class FieldSpec:
    """One numeric scenario field as :class:`Scenario` declares it: its type, allowed range, unit, meaning, default."""

    kind: type
    lo: float
    hi: float
    unit: str
    doc: str
    default: float
    range_text: str = ""
    """The range as the table writes it, when ``lo … hi`` in %g is not how to say it."""
    default_text: str = ""
    """The default as the table writes it, when the declared value is not what a run gets."""


def _field(
    default: float,
    lo: float,
    hi: float,
    unit: str,
    doc: str,
    *,
    range_text: str = "",
    default_text: str = "",
) -> Any:
    """A :class:`Scenario` field with everything said about it in one place: default, allowed [lo, hi], unit and
    meaning. :data:`FIELDS` and docs/campaigns.md's field table (:func:`fields_table`) are generated from these."""
    meta = {SPEC: (lo, hi, unit, doc, range_text, default_text)}
    return field(default=default, metadata=meta)


AIRFRAME = "airframe"
"""The one text field: which airframe the campaign flies (its top-level ``airframe = "quad"``)."""


@dataclass(frozen=True)
class Scenario:
    """Defaults: the paper's off-nominal plant (reference ball and rope), still air, no fault, no noise, 2 s.

    Each numeric field is declared here once, with its range, unit and meaning (:func:`_field`); their order is
    :data:`FIELDS`'s, and so the campaign store's column order (sim.campaign.store) and the table's."""

    # fmt: off
    airframe: str = DEFAULT_AIRFRAME
    """A name in config/airframes/ (or a file); the FMU flying it must be built for it (same motor count)."""
    duration: float = _field(2.0, 0.01, 60.0, "s", "simulated horizon (the mission is the FMU's lemniscate)")
    step: float = _field(0.005, 0.001, 0.02, "s", "communication step = controller tick")
    ball_mass: float = _field(PayloadParams().ball_mass, 0.0, 2.0, "kg",
                              "slung ball; 0 = no payload (X8 alone, rope fields unused)")
    rope_length: float = _field(REFERENCE_ROPE_LENGTH, 0.05, 2.0, "m", "unstretched rope length")
    rope_elements: int = _field(10, 1, 40, "", "ANCF cable elements")
    rope_youngs_modulus: float = _field(PayloadParams().youngs_modulus, 1e7, 1e11, "Pa",
                                        "rope stiffness (Ø 14 mm rope)")
    wind_n: float = _field(0.0, -15.0, 15.0, "m/s", "mean wind, NED north (air velocity)")
    wind_e: float = _field(0.0, -15.0, 15.0, "m/s", "mean wind, NED east")
    wind_d: float = _field(0.0, -5.0, 5.0, "m/s", "mean wind, NED down")
    gust_intensity: float = _field(0.0, 0.0, 5.0, "m/s", "Dryden σ_u = σ_v (horizontal gust RMS); 0 = no gusts")
    gust_altitude: float = _field(3.0, 1.0, 300.0, "m", "altitude of the Dryden low-altitude scale lengths")
    motor_fault_index: int = _field(0, 0, 16, "", "faulty motor 1..n (airframe file order); 0 = none")
    motor_fault_efficiency: float = _field(1.0, 0.0, 1.0, "", "the faulty motor's efficiency (delivered / commanded)")
    mass_scale: float = _field(1.0, 0.2, 5.0, "", "plant mass = this × the airframe file's (controller not told)")
    inertia_scale: float = _field(1.0, 0.2, 5.0, "", "plant inertia tensor = this × the file's (not told either)")
    motor_fault_time: float = _field(0.0, 0.0, 60.0, "s", "time the fault starts")
    offset_n: float = _field(0.0, -2.0, 2.0, "m", "initial position offset, NED north")
    offset_e: float = _field(0.0, -2.0, 2.0, "m", "initial position offset, NED east")
    offset_d: float = _field(0.0, -2.0, 0.2, "m", "initial position offset, NED down (+ = lower)")
    offset_vn: float = _field(0.0, -3.0, 3.0, "m/s", "initial velocity offset, NED north")
    offset_ve: float = _field(0.0, -3.0, 3.0, "m/s", "initial velocity offset, NED east")
    offset_vd: float = _field(0.0, -3.0, 3.0, "m/s", "initial velocity offset, NED down")
    noise_position: float = _field(0.0, 0.0, 1.0, "m", "σ of white measurement noise on each position axis")
    noise_velocity: float = _field(0.0, 0.0, 2.0, "m/s", "σ on each velocity axis")
    noise_attitude: float = _field(0.0, 0.0, 0.5, "rad", "σ of a random rotation about each body axis")
    noise_rate: float = _field(0.0, 0.0, 2.0, "rad/s", "σ on each body rate")
    delay_steps: int = _field(0, 0, 50, "steps", "measurement delay (the FMU sees the state of n steps ago)")
    actuator_delay_steps: int = _field(0, 0, 50, "steps",
                                       "actuator delay: the thrust computed at t_k acts from t_(k+n) (u_0 before)")
    actuator_latency: float = _field(0.0, 0.0, 0.1, "s", "actuator latency τ, added to the steps': the thrust of t_k "
                                     "acts from t_k + τ; a multiple of step / plant_substeps")
    plant_substeps: int = _field(1, 1, 20, "", "plant solver steps per communication step (5 at 5 ms: the 1-ms grid "
                                 "actuator_latency switches on)")
    declared_latency: float = _field(0.0, 0.0, 0.05, "s", "loop latency declared to the controller FMU (its `latency` "
                                     "parameter, compensation, its range); 0 = not set")
    seed: int = _field(0, 0, 2**32 - 1, "", "noise and gust seed; by default derived from the other fields",
                       range_text="0 … 2³²−1", default_text="derived from the other fields")
    # fmt: on

    def __post_init__(self) -> None:
        for f in fields(self):
            _check(f.name, getattr(self, f.name), "scenario")
        n = load_airframe(self.airframe).n_motors
        if self.motor_fault_index > n:
            raise ScenarioError(
                f"motor_fault_index = {self.motor_fault_index} but airframe {self.airframe!r} has {n} motors: "
                f"allowed 0..{n}"
            )
        if self.duration < self.step:
            raise ScenarioError(
                f"duration = {self.duration!r} s is shorter than step = {self.step!r} s: allowed duration ≥ step"
            )
        grid = self.step / self.plant_substeps
        if (
            abs(round(self.actuator_latency / grid) * grid - self.actuator_latency)
            > 1e-9 * grid
        ):
            raise ScenarioError(
                f"actuator_latency = {self.actuator_latency!r} s is not a multiple of step / plant_substeps = "
                f"{grid:g} s: the plant switches the thrust in only at a solver substep; set plant_substeps = "
                f"{max(1, round(self.step / 0.001))} for a 1-ms grid, or round the latency"
            )

    @property
    def actuator_delay(self) -> float:
        """s, the thrust's whole dead time: ``actuator_delay_steps`` steps plus ``actuator_latency``."""
        return self.actuator_delay_steps * self.step + self.actuator_latency

    @property
    def true_latency(self) -> float:
        """s, from the measured instant to the thrust acting: measurement delay plus actuator delay (what a
        correct ``declared_latency`` is)."""
        return self.delay_steps * self.step + self.actuator_delay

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
            airframe=self.airframe,
            airframe_overrides=self.airframe_overrides(),
            condition="offnominal" if self.has_payload else "nominal",
            controller=controller,  # type: ignore[arg-type]  # a ControllerName, checked by RunConfig
            duration=self.duration,
            step=self.step,
            rope_elements=self.rope_elements,
            substeps=self.plant_substeps,
            actuator_delay=self.actuator_delay,
            floor_z_ned=floor,
            max_error_norm=max_error_norm,
            gains_file=gains_file,
            # only when declared: an FMU without the parameter still flies every other scenario, bit for bit
            fmu_parameters={"latency": self.declared_latency}
            if self.declared_latency
            else {},
            payload_overrides=overrides,
        )

    def airframe_overrides(self) -> dict[str, float]:
        """The plant-only changes to the airframe file (sim.plant.airframe.load_airframe): mass and inertia scale, and a
        motor failed from t = 0 (a later fault is switched on in flight by the hooks)."""
        out: dict[str, float] = {}
        if self.mass_scale != 1.0:
            out["mass"] = load_airframe(self.airframe).mass * self.mass_scale
        if self.inertia_scale != 1.0:
            out[INERTIA_SCALE] = self.inertia_scale
        if self.motor_fault_index and self.motor_fault_time == 0.0:
            out[f"motors[{self.motor_fault_index - 1}].efficiency"] = (
                self.motor_fault_efficiency
            )
        return out

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def identity(self) -> dict[str, Any]:
        """What the run id and the derived seed hash: the fields, those added later (airframe, scales, latency)
        only when not at their defaults, so that the ids and seeds of campaigns written before them stay what they
        were."""
        return {
            k: v
            for k, v in asdict(self).items()
            if k not in _LATER_DEFAULTS or v != _LATER_DEFAULTS[k]
        }


def _spec(f: Field[Any]) -> FieldSpec:
    lo, hi, unit, doc, range_text, default_text = f.metadata[SPEC]
    kind = int if f.type in ("int", int) else float
    if not isinstance(f.default, int | float):
        raise TypeError(f"Scenario.{f.name} is declared without a numeric default")
    return FieldSpec(kind, lo, hi, unit, doc, f.default, range_text, default_text)


FIELDS: dict[str, FieldSpec] = {
    f.name: _spec(f) for f in fields(Scenario) if SPEC in f.metadata
}
"""Every numeric scenario field, in :class:`Scenario`'s order (where each is declared)."""

FIELDS_DOC = Path(__file__).resolve().parents[2] / "docs" / "campaigns.md"
"""The page whose field table :func:`write_fields_table` generates."""
TABLE_BEGIN = (
    "<!-- BEGIN scenario fields: generated from sim/campaign/scenario.py by "
    "`python -m sim.campaign.scenario`; do not edit -->"
)
TABLE_END = "<!-- END scenario fields -->"


def fields_table(indent: str = "  ") -> str:
    """The Markdown table of every field: unit, range, default, meaning (indented as the page's list item)."""
    rows = ["| field | unit | range | default | meaning |", "|---|---|---|---|---|"]
    for name, s in FIELDS.items():
        span = s.range_text or f"{s.lo:g} … {s.hi:g}"
        default = s.default_text or f"{s.default:g}"
        rows.append(f"| `{name}` | {s.unit or '–'} | {span} | {default} | {s.doc} |")
    return "\n".join(indent + r for r in rows)


def with_fields_table(text: str) -> str:
    """``text`` with the part between :data:`TABLE_BEGIN` and :data:`TABLE_END` generated again."""
    if text.count(TABLE_BEGIN) != 1 or text.count(TABLE_END) != 1:
        raise ValueError(
            f"{FIELDS_DOC} needs one {TABLE_BEGIN!r} line and one {TABLE_END!r} line around the field table"
        )
    head, rest = text.split(TABLE_BEGIN)
    _, tail = rest.split(TABLE_END)
    return f"{head}{TABLE_BEGIN}\n\n{fields_table()}\n\n  {TABLE_END}{tail}"


def write_fields_table(path: Path = FIELDS_DOC) -> bool:
    """Regenerate the table in ``path``; True when it changed."""
    text = path.read_text()
    new = with_fields_table(text)
    if new != text:
        path.write_text(new)
    return new != text


_LATER_DEFAULTS: dict[str, object] = {
    AIRFRAME: DEFAULT_AIRFRAME,
    "mass_scale": 1.0,
    "inertia_scale": 1.0,
    "actuator_delay_steps": 0,
    "actuator_latency": 0.0,
    "plant_substeps": 1,
    "declared_latency": 0.0,
}


def check_airframe(where: str, value: object) -> str:
    """An airframe name in config/airframes/ or a file, loaded once so a bad one is refused before any run."""
    if not isinstance(value, str):
        raise ScenarioError(
            f"{where}: airframe = {value!r} must be an airframe name or file"
        )
    try:
        load_airframe(value)
    except AirframeError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    return value


def _check(name: str, value: object, where: str) -> Any:
    if name == AIRFRAME:
        return check_airframe(where, value)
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
        # ignored by mypy below: values checked by _check above
        k: v if k == AIRFRAME else (float(v) if FIELDS[k].kind is float else int(v))  # type: ignore[arg-type, call-overload]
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
            json.dumps(sc.identity(), sort_keys=True).encode()
        ).digest()
        sc = replace(sc, seed=int.from_bytes(digest[:4], "little"))
    return sc


if __name__ == "__main__":
    changed = write_fields_table()
    print(f"{FIELDS_DOC}: {'written' if changed else 'up to date'}")
