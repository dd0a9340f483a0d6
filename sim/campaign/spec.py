"""Campaign files (TOML or JSON) and their designs: grid, seeded Latin hypercube, seeded uniform random.

```toml
controllers = ["funnel", "classical"]     # any of funnel, classical, baseline
airframe = "x8"                           # optional: config/airframes/<name>.json (its FMU: --fmu)
replicates = 1                            # noise/gust seeds per design point
[gains]                                   # optional, per controller; default: the FMU's built-in gains
funnel = "config/gains/funnel.json"
[base]                                    # scenario fields shared by every run (sim.campaign.scenario.FIELDS)
duration = 2.0
[design]
kind = "grid"                             # grid: every combination of the listed values
[design.fields]
ball_mass = [0.0, 0.5, 1.0]
[design.zip]                              # grid only: fields varied together, one axis of the grid (equal lengths)
actuator_latency = [0.0, 0.005, 0.005]
declared_latency = [0.0, 0.0, 0.005]
# kind = "lhs" | "random": samples = N, seed = S, fields = {name = [lo, hi]}; integer fields are rounded
```

``[[design]]`` (an array of such tables) flies the union of their points: several designs in one campaign, e.g. a
dense sweep in one condition and a few cross-checks in another.

Everything is checked here, before a cluster is started: :class:`SpecError` names the file, the key, the value and
what is allowed (the CLI exits 2).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim.campaign.scenario import (
    FIELDS,
    ScenarioError,
    check_field,
    scenario_from_mapping,
)
from sim.campaign.scenario import (
    check_airframe as check_scenario_airframe,
)
from sim.campaign.worker import RunTask
from sim.plant.airframe import DEFAULT_AIRFRAME
from sim.run.config import CONTROLLERS

DESIGNS = ("grid", "lhs", "random")
TOP_KEYS = {
    "name",
    "controllers",
    "replicates",
    "gains",
    "base",
    "design",
    "description",
    "airframe",
}
DESIGN_KEYS = {"kind", "fields", "zip", "samples", "seed"}


class SpecError(ValueError):
    """A campaign or tuning file that cannot be run as written."""


def sha256_bytes(b: bytes) -> str:
    return hashlib.sha256(b).hexdigest()


def load_document(path: Path) -> dict[str, Any]:
    """A TOML (``.toml``) or JSON (``.json``) file as a dict; refuses other suffixes and parse errors."""
    if not path.is_file():
        raise SpecError(f"{path}: no such file")
    text = path.read_bytes()
    try:
        if path.suffix == ".toml":
            return tomllib.loads(text.decode())
        if path.suffix == ".json":
            data = json.loads(text)
            if not isinstance(data, dict):
                raise SpecError(f"{path}: the top level must be an object")
            return data
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise SpecError(f"{path}: cannot parse: {exc}") from None
    raise SpecError(f"{path}: spec must be .toml or .json, got {path.suffix!r}")


def unknown_keys(where: str, got: Mapping[str, Any], allowed: set[str]) -> None:
    extra = sorted(set(got) - allowed)
    if extra:
        raise SpecError(
            f"{where}: unknown key(s) {', '.join(extra)}; allowed: {', '.join(sorted(allowed))}"
        )


def read_gains(
    where: str, gains: Any, controllers: Sequence[str], root: Path
) -> dict[str, tuple[str, bytes]]:
    """controller → (path as given, bytes); each must be a readable JSON object."""
    if gains is None:
        return {}
    if not isinstance(gains, dict):
        raise SpecError(
            f'{where}.gains must be a table controller = "file", got {gains!r}'
        )
    out: dict[str, tuple[str, bytes]] = {}
    for ctrl, p in gains.items():
        if ctrl not in controllers:
            raise SpecError(
                f"{where}.gains.{ctrl}: not one of the campaign's controllers {list(controllers)}"
            )
        if not isinstance(p, str):
            raise SpecError(
                f"{where}.gains.{ctrl} must be a file path string, got {p!r}"
            )
        path = Path(p) if Path(p).is_absolute() or Path(p).is_file() else root / p
        if not path.is_file():
            raise SpecError(f"{where}.gains.{ctrl} = {p!r}: no such file")
        data = path.read_bytes()
        try:
            if not isinstance(json.loads(data), dict):
                raise ValueError("not a JSON object")
        except ValueError as exc:
            raise SpecError(
                f"{where}.gains.{ctrl} = {p!r}: not a gains JSON object ({exc})"
            ) from None
        out[ctrl] = (p, data)
    return out


def check_controllers(where: str, value: Any) -> list[str]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise SpecError(
            f"{where}.controllers must be a non-empty list of {', '.join(CONTROLLERS)}, got {value!r}"
        )
    for c in value:
        if c not in CONTROLLERS:
            raise SpecError(
                f"{where}.controllers: {c!r} is not one of {', '.join(CONTROLLERS)}"
            )
    return list(dict.fromkeys(value))


def check_base(where: str, base: Any) -> dict[str, Any]:
    if base is None:
        return {}
    if not isinstance(base, dict):
        raise SpecError(
            f"{where}.base must be a table of scenario fields, got {base!r}"
        )
    try:
        scenario_from_mapping(base, f"{where}.base")
    except ScenarioError as exc:
        raise SpecError(str(exc)) from None
    return dict(base)


def check_airframe(where: str, value: Any) -> str:
    """The campaign's airframe (a name in config/airframes/ or a file), refused with the known names."""
    try:
        return check_scenario_airframe(f"{where}.airframe", value)
    except ScenarioError as exc:
        raise SpecError(str(exc)) from None


def campaign_airframe(path: Path) -> str:
    """The airframe a campaign file names (default the X8), to pick its FMU before the campaign is loaded."""
    return check_airframe(
        str(path), load_document(path).get("airframe", DEFAULT_AIRFRAME)
    )


def _positive_int(where: str, value: Any, hi: int = 100_000) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= hi:
        raise SpecError(f"{where} = {value!r}: allowed an integer in [1, {hi}]")
    return value


def design_points(where: str, design: Any) -> tuple[list[dict[str, Any]], list[str]]:
    """The design's points (field → value) and the swept field names; a list of designs: the union of theirs."""
    if design is None:
        return [{}], []
    if isinstance(design, list):
        if not design:
            raise SpecError(f"{where}.design: an empty list of designs")
        points: list[dict[str, Any]] = []
        names: list[str] = []
        for i, d in enumerate(design):
            p, n = _design_points(f"{where}.design[{i}]", d)
            points += p
            names += [x for x in n if x not in names]
        return points, names
    return _design_points(f"{where}.design", design)


def _checked_values(w: str, name: str, spec: Any, kind: str) -> None:
    if name not in FIELDS:
        raise SpecError(f"{w}: unknown scenario field; allowed: {', '.join(FIELDS)}")
    if not isinstance(spec, list) or not spec:
        raise SpecError(
            f"{w} must be a list ({'values' if kind == 'grid' else '[lo, hi]'}), got {spec!r}"
        )
    for v in spec:
        try:
            check_field(name, v, w)
        except ScenarioError as exc:
            raise SpecError(str(exc)) from None


def _design_points(w: str, design: Any) -> tuple[list[dict[str, Any]], list[str]]:
    if not isinstance(design, dict):
        raise SpecError(f"{w} must be a table, got {design!r}")
    unknown_keys(w, design, DESIGN_KEYS)
    kind = design.get("kind", "grid")
    if kind not in DESIGNS:
        raise SpecError(f"{w}.kind = {kind!r}: allowed {', '.join(DESIGNS)}")
    fields_ = design.get("fields", {})
    zipped = design.get("zip", {})
    if not isinstance(zipped, dict) or (kind != "grid" and zipped):
        raise SpecError(
            f"{w}.zip must be a table of equally long value lists, in a grid design only"
        )
    if not isinstance(fields_, dict) or not (fields_ or zipped):
        raise SpecError(f"{w}.fields must be a non-empty table of scenario fields")
    names = list(fields_)
    for name, spec in fields_.items():
        _checked_values(f"{w}.fields.{name}", name, spec, kind)
        if kind != "grid" and len(spec) != 2:
            raise SpecError(
                f"{w}.fields.{name} = {spec!r}: a {kind} design needs [lo, hi]"
            )
        if kind != "grid" and not spec[0] < spec[1]:
            raise SpecError(f"{w}.fields.{name} = {spec!r}: allowed lo < hi")
    for name, spec in zipped.items():
        _checked_values(f"{w}.zip.{name}", name, spec, kind)
        if name in fields_:
            raise SpecError(
                f"{w}.zip.{name}: already in {w}.fields; a field is swept once"
            )
    lengths = {name: len(v) for name, v in zipped.items()}
    if len(set(lengths.values())) > 1:
        raise SpecError(
            f"{w}.zip: its lists are varied together and must be equally long, got "
            + ", ".join(f"{k} {n}" for k, n in lengths.items())
        )
    if kind == "grid":
        if "samples" in design or "seed" in design:
            raise SpecError(
                f"{w}: samples/seed apply to lhs and random designs, not to a grid"
            )
        axes = list(fields_.values())
        if zipped:
            axes.append(
                [
                    dict(zip(zipped, values, strict=True))
                    for values in zip(*zipped.values(), strict=True)
                ]
            )
        points: list[dict[str, Any]] = []
        for combo in itertools.product(*axes):
            point = dict(zip(names, combo[: len(names)], strict=True))
            if zipped:
                point.update(combo[-1])
            points.append(point)
        return points, names + list(zipped)
    n = _positive_int(f"{w}.samples", design.get("samples"))
    seed = design.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SpecError(f"{w}.seed = {seed!r}: allowed an integer ≥ 0")
    points = []
    for row in unit_design(kind, n, len(names), seed):
        p: dict[str, Any] = {}
        for u, name in zip(row, names, strict=True):
            lo, hi = fields_[name]
            p[name] = field_value(name, lo, hi, float(u))
        points.append(p)
    return points, names


def unit_design(kind: str, n: int, d: int, seed: Any) -> Any:
    """n points in [0, 1)^d: ``lhs`` (Latin hypercube), ``random`` (uniform) or ``sobol`` (scrambled; n must be
    a power of 2, where its balance holds). ``seed``: an int or a numpy Generator."""
    import numpy as np
    from scipy.stats import qmc

    if kind == "lhs":
        return qmc.LatinHypercube(d=d, seed=seed).random(n)
    if kind == "sobol":
        return qmc.Sobol(d=d, scramble=True, seed=seed).random_base2(n.bit_length() - 1)
    return np.random.default_rng(seed).random((n, d))


def field_value(name: str, lo: float, hi: float, u: float) -> float | int:
    """A scenario field's value at the unit coordinate ``u`` of a design over [lo, hi] (integers rounded)."""
    v = lo + u * (hi - lo)
    return round(v) if FIELDS[name].kind is int else float(v)


@dataclass
class Campaign:
    name: str
    path: Path
    document: dict[str, Any]
    controllers: list[str]
    swept: list[str]
    tasks: list[RunTask]
    fmu_sha256: str
    gains: dict[str, tuple[str, bytes]] = field(default_factory=dict)

    def hashes(self) -> dict[str, Any]:
        return {
            "fmu_sha256": self.fmu_sha256,
            "gains": {
                c: {"file": p, "sha256": sha256_bytes(b)}
                for c, (p, b) in self.gains.items()
            },
        }


def run_id(
    controller: str, scenario: Mapping[str, Any], gains_sha: str, fmu_sha: str
) -> str:
    """Hash of the complete configuration: the same run gets the same id on any machine and in any campaign."""
    blob = json.dumps(
        {
            "controller": controller,
            "scenario": dict(scenario),
            "gains": gains_sha,
            "fmu": fmu_sha,
            "mission": "built-in",
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def scenario_id(scenario: Mapping[str, Any]) -> str:
    return hashlib.sha256(
        json.dumps(dict(scenario), sort_keys=True).encode()
    ).hexdigest()[:16]


def make_tasks(
    campaign: str,
    controllers: Sequence[str],
    scenarios: Sequence[tuple[Mapping[str, Any], Mapping[str, Any]]],
    gains: Mapping[str, tuple[str, bytes]],
    fmu_sha: str,
    keep_series: bool = False,
) -> list[RunTask]:
    """(scenario values, labels) × controllers → tasks with complete, seeded scenarios."""
    tasks = []
    for values, labels in scenarios:
        sc = scenario_from_mapping(values, campaign)
        full, ident = sc.as_dict(), sc.identity()
        sid = scenario_id(ident)
        for c in controllers:
            gname, gbytes = gains.get(c, ("", None))
            gsha = sha256_bytes(gbytes) if gbytes is not None else ""
            tasks.append(
                RunTask(
                    run_id=run_id(c, ident, gsha, fmu_sha),
                    campaign=campaign,
                    controller=c,
                    scenario=full,
                    fmu_sha256=fmu_sha,
                    gains_name=gname,
                    gains_bytes=gbytes,
                    gains_sha256=gsha,
                    keep_series=keep_series,
                    labels={"scenario_id": sid, **labels},
                )
            )
    return tasks


def load_campaign(
    path: Path, fmu_bytes: bytes, keep_series: bool = False, root: Path = Path(".")
) -> Campaign:
    doc = load_document(path)
    where = str(path)
    unknown_keys(where, doc, TOP_KEYS)
    controllers = check_controllers(
        where, doc.get("controllers", ["funnel", "classical", "baseline"])
    )
    replicates = _positive_int(f"{where}.replicates", doc.get("replicates", 1), 1000)
    gains = read_gains(where, doc.get("gains"), controllers, root)
    airframe = check_airframe(where, doc.get("airframe", DEFAULT_AIRFRAME))
    base = {**check_base(where, doc.get("base"))}
    if airframe != DEFAULT_AIRFRAME:
        base["airframe"] = airframe
    points, swept = design_points(where, doc.get("design"))
    name = doc.get("name", path.stem)
    if not isinstance(name, str) or not name or "/" in name:
        raise SpecError(
            f"{where}.name = {name!r}: allowed a non-empty string without '/'"
        )
    scenarios = []
    try:
        for i, p in enumerate(points):
            values = {**base, **p}
            seed0 = scenario_from_mapping(values, f"{where} point {i}").seed
            for r in range(replicates):
                v = dict(values)
                if replicates > 1 or "seed" in values:
                    v["seed"] = (int(values.get("seed", seed0)) + r) % 2**32
                scenarios.append((v, {"point": i, "replicate": r}))
        fmu_sha = sha256_bytes(fmu_bytes)
        tasks = make_tasks(name, controllers, scenarios, gains, fmu_sha, keep_series)
    except ScenarioError as exc:
        raise SpecError(str(exc)) from None
    return Campaign(name, path, doc, controllers, swept, tasks, fmu_sha, gains)
