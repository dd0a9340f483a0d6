"""A tuning spec's envelope: ranges of scenario fields, drawn into a tuning set and an independent validation set.

```toml
[envelope]
sampler = "sobol"            # "sobol" (scrambled; n a power of 2) | "lhs" (Latin hypercube, any n)
seed = 7
tuning = 32                  # scenarios the optimiser flies every candidate on
validation = 64              # scenarios it never sees (start vs tuned gains)
[envelope.fields]            # any scenario field (sim.campaign.scenario.FIELDS) = [lo, hi]
ball_mass = [0.0, 1.0]
rope_length = [0.1, 0.7]
gust_intensity = [0.0, 1.5]
actuator_latency = { range = [0.0, 0.01], resolution = 0.001 }   # rounded to a multiple of 1 ms
wind_speed = [0.0, 5.0]      # with wind_heading: the mean wind in polar form (below)
wind_heading = [0.0, 360.0]
```

**Independent, disjoint, seeded.** The two sets come from two streams of ``numpy.random.SeedSequence(seed)``
(``spawn(2)``), each scrambling its own design, so the validation set is not the continuation of the tuning set's
sequence and a seed fixes both. A scenario in both sets would make the validation partly a re-test; with
continuous fields that has probability 0, but rounded and integer fields can collide, so a shared scenario is
refused (so is a drawn one equal to a hand-listed ``[[tuning]]``/``[[validation]]`` table of the other set).

**Polar wind.** The scenario's mean wind is ``wind_n``/``wind_e`` (air velocity, NED); "mean wind 0–5 m/s from
any direction" is not a box in those, so the envelope also takes ``wind_speed`` (m/s) and ``wind_heading`` (deg,
the direction the air moves towards, clockwise from north): wind_n = s cos ψ, wind_e = s sin ψ. A heading
without a speed, or either with ``wind_n``/``wind_e``, is refused.

Common random numbers come with the scenarios: a scenario's noise and gust seed is derived from its fields
(:func:`sim.campaign.scenario.scenario_from_mapping`), so every candidate flies the same realisation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.campaign.scenario import (
    FIELDS,
    Scenario,
    ScenarioError,
    check_field,
    scenario_from_mapping,
)
from sim.campaign.spec import (
    SpecError,
    field_value,
    scenario_id,
    unit_design,
    unknown_keys,
)

SAMPLERS = ("sobol", "lhs")
KEYS = {"sampler", "seed", "tuning", "validation", "fields"}
WIND_SPEED, WIND_HEADING = "wind_speed", "wind_heading"
POLAR: dict[str, tuple[float, float, str]] = {
    WIND_SPEED: (0.0, 15.0, "m/s"),
    WIND_HEADING: (-360.0, 360.0, "deg"),
}
"""The envelope-only coordinates (not scenario fields): allowed bounds and unit."""


@dataclass(frozen=True)
class Range:
    name: str
    lo: float
    hi: float
    resolution: float | None = None

    def value(self, u: float) -> float | int:
        """The value at the unit coordinate ``u`` (as a campaign design maps it), then on the resolution's grid."""
        if self.name in POLAR:
            v: float | int = self.lo + u * (self.hi - self.lo)
        else:
            v = field_value(self.name, self.lo, self.hi, u)
        if self.resolution is None or isinstance(v, int):
            return v
        q = round(v / self.resolution) * self.resolution
        # 0.003, not 0.0030000000000000005: the value prints, and hashes into the run id, as written
        return round(min(max(q, self.lo), self.hi), 12)


@dataclass(frozen=True)
class Envelope:
    sampler: str
    seed: int
    n_tuning: int
    n_validation: int
    ranges: tuple[Range, ...]

    def draw(self) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """(tuning points, validation points): scenario field → value, from two independent streams."""
        streams = np.random.SeedSequence(self.seed).spawn(2)
        d = len(self.ranges)
        tuning, validation = (
            [
                self._point(u)
                for u in unit_design(self.sampler, n, d, np.random.default_rng(st))
            ]
            for n, st in zip((self.n_tuning, self.n_validation), streams, strict=True)
        )
        return tuning, validation

    def _point(self, unit: Sequence[float]) -> dict[str, Any]:
        raw = {
            r.name: r.value(float(u)) for r, u in zip(self.ranges, unit, strict=True)
        }
        if WIND_SPEED in raw:
            speed = float(raw.pop(WIND_SPEED))
            heading = math.radians(float(raw.pop(WIND_HEADING, 0.0)))
            raw["wind_n"] = round(speed * math.cos(heading), 12)
            raw["wind_e"] = round(speed * math.sin(heading), 12)
        return raw

    def coordinates(self, values: Mapping[str, Any]) -> dict[str, float]:
        """Where a scenario lies on each of the envelope's ranges: range name → value (the polar wind recovered
        from ``wind_n``/``wind_e``, the heading within [lo, lo + 360); a field the scenario leaves out at the
        scenario's default, as for a hand-listed one)."""
        default = Scenario()

        def get(name: str) -> float:
            return float(values.get(name, getattr(default, name)))

        out = {}
        for r in self.ranges:
            if r.name == WIND_SPEED:
                out[r.name] = math.hypot(get("wind_n"), get("wind_e"))
            elif r.name == WIND_HEADING:
                heading = math.degrees(math.atan2(get("wind_e"), get("wind_n")))
                out[r.name] = r.lo + (heading - r.lo) % 360.0
            else:
                out[r.name] = get(r.name)
        return out


def _bounds(where: str, spec: Any) -> tuple[float, float, float | None]:
    if isinstance(spec, Mapping):
        unknown_keys(where, spec, {"range", "resolution"})
        rng, res = spec.get("range"), spec.get("resolution")
    else:
        rng, res = spec, None
    if (
        not isinstance(rng, list)
        or len(rng) != 2
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in rng)
        or not rng[0] < rng[1]
    ):
        raise SpecError(
            f"{where} = {spec!r}: allowed [lo, hi] with lo < hi, or {{ range = [lo, hi], resolution = r }}"
        )
    if res is not None and (
        isinstance(res, bool)
        or not isinstance(res, int | float)
        or not 0 < res <= rng[1] - rng[0]
    ):
        raise SpecError(
            f"{where}.resolution = {res!r}: allowed a number in (0, hi − lo]"
        )
    return float(rng[0]), float(rng[1]), None if res is None else float(res)


def load_envelope(where: str, doc: Any) -> Envelope | None:
    """The ``[envelope]`` table, checked (None when absent)."""
    if doc is None:
        return None
    if not isinstance(doc, dict):
        raise SpecError(f"{where} must be a table ([envelope]), got {doc!r}")
    unknown_keys(where, doc, KEYS)
    sampler = doc.get("sampler", "sobol")
    if sampler not in SAMPLERS:
        raise SpecError(f"{where}.sampler = {sampler!r}: allowed {', '.join(SAMPLERS)}")
    counts = {}
    for key in ("seed", "tuning", "validation"):
        v = doc.get(key, 0 if key == "seed" else None)
        least, most = (0, 2**32 - 1) if key == "seed" else (1, 4096)
        if isinstance(v, bool) or not isinstance(v, int) or not least <= v <= most:
            raise SpecError(
                f"{where}.{key} = {v!r}: allowed an integer in [{least}, {most}]"
            )
        if sampler == "sobol" and key != "seed" and v & (v - 1):
            raise SpecError(
                f"{where}.{key} = {v}: a Sobol design keeps its balance only at a power of 2 "
                f"(e.g. {1 << (v.bit_length() - 1)} or {1 << v.bit_length()}); or use sampler = 'lhs'"
            )
        counts[key] = v
    fields_ = doc.get("fields")
    if not isinstance(fields_, dict) or not fields_:
        raise SpecError(
            f"{where}.fields must be a non-empty table of scenario field = [lo, hi]"
        )
    ranges = []
    for name, spec in fields_.items():
        w = f"{where}.fields.{name}"
        lo, hi, res = _bounds(w, spec)
        if name in POLAR:
            plo, phi, unit = POLAR[name]
            if not plo <= lo < hi <= phi:
                raise SpecError(
                    f"{w} = {spec!r}: allowed [lo, hi] within [{plo:g}, {phi:g}] {unit}"
                )
        elif name in FIELDS:
            for bound in (lo, hi):
                try:
                    is_int = FIELDS[name].kind is int
                    check_field(name, round(bound) if is_int else bound, w)
                except ScenarioError as exc:
                    raise SpecError(str(exc)) from None
        else:
            raise SpecError(
                f"{w}: unknown scenario field; allowed: {', '.join([*FIELDS, *POLAR])}"
            )
        ranges.append(Range(name, lo, hi, res))
    if WIND_HEADING in fields_ and WIND_SPEED not in fields_:
        raise SpecError(
            f"{where}.fields: {WIND_HEADING} needs {WIND_SPEED} (the polar mean wind)"
        )
    if WIND_SPEED in fields_ and {"wind_n", "wind_e"} & set(fields_):
        raise SpecError(
            f"{where}.fields: {WIND_SPEED} sets wind_n and wind_e; give the wind in polar form or per axis, not both"
        )
    return Envelope(
        sampler, counts["seed"], counts["tuning"], counts["validation"], tuple(ranges)
    )


def check_disjoint(
    where: str,
    tuning: Sequence[Mapping[str, Any]],
    validation: Sequence[Mapping[str, Any]],
) -> None:
    """Refuses a scenario (with its derived seed) that is in both sets: validation must be on unseen plants."""
    ids = {}
    for i, values in enumerate(tuning):
        ids[scenario_id(scenario_from_mapping(values, where).identity())] = i
    for j, values in enumerate(validation):
        same = ids.get(scenario_id(scenario_from_mapping(values, where).identity()))
        if same is not None:
            raise SpecError(
                f"{where}: tuning scenario {same} and validation scenario {j} are the same plant ({dict(values)}): "
                "the validation would re-test what was tuned; widen a range, refine a resolution or change the seed"
            )
