"""Airframe files (``config/airframes/<name>.json``): the vehicle as data, read and checked before anything runs.

One file describes one multirotor for both sides of the loop: the controller FMU is built from it
(``make fmu AIRFRAME=<name>``) and the exudyn plant is built from it here. The plant reads the physical fields
(mass, inertia, motor ``position``, ``spin``, ``reaction_torque_coefficient``, ``efficiency``, drag, offsets);
the mixer fields (``mixer_position``, ``yaw_torque_coefficient``, ``command_polynomial``, thrust limits) are
checked here too, so a file is refused whole, once, with the file and the field named::

    config/airframes/quad.json: motors[2].spin must be +1 or -1, got 0

Plant-only variations (a campaign's heavier vehicle, a weaker motor) are *overrides* applied to the file's values
before the check (:func:`load_airframe`): the controller is not told, its FMU keeps the nominal file.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

AIRFRAME_DIR = Path(__file__).resolve().parent.parent / "config" / "airframes"
"""Where named airframes live (``--airframe quad`` = ``config/airframes/quad.json``)."""
DEFAULT_AIRFRAME = "x8"

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]

_REQUIRED = (
    "name",
    "description",
    "source",
    "mass",
    "inertia",
    "motors",
    "yaw_torque_coefficient",
    "reaction_torque_coefficient",
    "command_polynomial",
    "drag_coefficient",
    "initial_marker_position",
    "marker_offset",
    "rope_attachment_offset",
)
_OPTIONAL: tuple[str, ...] = ()
_MOTOR_REQUIRED = ("position", "mixer_position", "spin", "thrust_min", "thrust_max")
_MOTOR_OPTIONAL = ("name", "efficiency")

INERTIA_SCALE = "inertia_scale"
"""Override key (not a file field): multiplies the whole inertia tensor (a campaign axis)."""


class AirframeError(ValueError):
    """An airframe file (or an override of it) that cannot be flown: names the file, the field and the rule."""


@dataclass(frozen=True)
class Motor:
    position: Vec2
    """m, (x, y) from the COM, FRD: where the plant applies the thrust (along −z body)."""
    mixer_position: Vec2
    """m, (x, y) the controller's allocation assumes (the X8's reference l_x, l_y differ from the physical ones)."""
    spin: int
    """+1 = CCW seen from above; its reaction torque is −spin · reaction_torque_coefficient · T about z body."""
    thrust_min: float
    """N, the controller's lower saturation."""
    thrust_max: float
    """N, the controller's upper saturation."""
    efficiency: float = 1.0
    """Delivered / commanded thrust in the plant (1 = healthy, 0 = failed); the controller does not know it."""
    name: str = ""


@dataclass(frozen=True)
class Airframe:
    name: str
    mass: float
    """kg."""
    inertia: tuple[Vec3, Vec3, Vec3]
    """kg m², about the COM, FRD, full 3×3."""
    motors: tuple[Motor, ...]
    yaw_torque_coefficient: float
    """m, the mixer's c_t (yaw moment per newton of thrust)."""
    reaction_torque_coefficient: float
    """m, the plant's K_τ/K_ω (the reference keeps it different from the mixer's c_t)."""
    command_polynomial: tuple[float, ...]
    """thrust (N) → normalized command, highest power first (the FMU's ``motor.command``)."""
    drag_coefficient: float
    """kg/m, k_d in F_b = −k_d ‖v_b‖ (v_bx, v_by, 0) at the COM."""
    initial_marker_position: Vec3
    """m, NED, where the tracking marker starts (level, yaw 0, at rest)."""
    marker_offset: Vec3
    """m, FRD, COM → tracking marker (whose p, v the controller sees)."""
    rope_attachment_offset: Vec3
    """m, FRD, COM → the off-nominal rope's attachment point."""
    description: str = ""
    path: str = ""
    """The file it was read from, as given (for messages and the run's JSON)."""

    @property
    def n_motors(self) -> int:
        return len(self.motors)


def known_airframes() -> list[str]:
    """Names of the airframes under :data:`AIRFRAME_DIR`, sorted."""
    return sorted(p.stem for p in AIRFRAME_DIR.glob("*.json"))


def airframe_path(source: str | Path) -> Path:
    """A name (``quad``) or a path to a ``.json`` file → the file; an unknown name lists the known ones."""
    s = str(source)
    if s.endswith(".json") or "/" in s:
        p = Path(s)
        if not p.is_file():
            raise AirframeError(f"{s}: no such airframe file")
        return p
    p = AIRFRAME_DIR / f"{s}.json"
    if not p.is_file():
        known = ", ".join(known_airframes()) or "none"
        raise AirframeError(
            f"unknown airframe {s!r}; known: {known} (files in {_shown(AIRFRAME_DIR)}/), "
            "or give the path of a .json airframe file"
        )
    return p


def _shown(p: Path) -> str:
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)


def built_for(airframe: str, x8: Path, pattern: str) -> Path:
    """A build artefact of an airframe: the X8's keeps its original name ``x8``; another airframe's is
    ``pattern`` with ``{name}`` filled in (as the Makefile names ``make fmu AIRFRAME=<name>``'s FMU)."""
    name = load_airframe(airframe).name
    return x8 if name == DEFAULT_AIRFRAME else Path(pattern.format(name=name))


def load_airframe(
    source: str | Path = DEFAULT_AIRFRAME,
    overrides: Mapping[str, float] | None = None,
) -> Airframe:
    """Read and check an airframe (a known name or a file path), with optional plant-side ``overrides``.

    ``overrides`` maps a field path to a number: ``mass``, ``drag_coefficient``, ``motors[0].efficiency``, any
    numeric field of the file, or ``inertia_scale`` (the whole tensor times that factor). They are applied to the
    file's values before the check, so an override out of range is refused like a bad file.
    """
    path = airframe_path(source)
    where = _shown(path)
    try:
        raw = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise AirframeError(f"{where}: cannot read: {exc}") from None
    except json.JSONDecodeError as exc:
        raise AirframeError(f"{where}: not valid JSON: {exc}") from None
    if overrides:
        raw = apply_overrides(raw, overrides, where)
        # a value refused now may be the override's, not the file's: say both
        where = f"{where} with the overrides {dict(overrides)}"
    return parse_airframe(raw, where)


_PATH_PART = re.compile(r"^([a-z_]+)(?:\[(\d+)\])?$")


def apply_overrides(
    raw: Any, overrides: Mapping[str, float], where: str
) -> dict[str, Any]:
    """A copy of the file's JSON with each ``field.path[i].sub`` set (module docstring, :func:`load_airframe`)."""
    if not isinstance(raw, dict):
        raise AirframeError(f"{where}: the top level must be a JSON object")
    doc: dict[str, Any] = json.loads(json.dumps(raw))
    for key, value in overrides.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise AirframeError(
                f"{where}: override {key} must be a number, got {value!r}"
            )
        if key == INERTIA_SCALE:
            if not (math.isfinite(value) and value > 0.0):
                raise AirframeError(
                    f"{where}: override {INERTIA_SCALE} must be a finite number > 0, got {value!r}"
                )
            try:
                doc["inertia"] = [
                    [float(x) * value for x in row] for row in doc["inertia"]
                ]
            except (KeyError, TypeError, ValueError):
                raise AirframeError(
                    f"{where}: inertia must be a 3x3 matrix of finite numbers before it can be scaled"
                ) from None
            continue
        node: Any = doc
        parts = key.split(".")
        for n, part in enumerate(parts):
            m = _PATH_PART.match(part)
            if m is None or not isinstance(node, dict) or m.group(1) not in node:
                raise AirframeError(
                    f"{where}: override {key}: no field {part!r} there; e.g. mass, {INERTIA_SCALE}, "
                    "motors[0].efficiency"
                )
            last = n == len(parts) - 1
            name, index = m.group(1), m.group(2)
            if index is not None:
                seq = node[name]
                i = int(index)
                if not isinstance(seq, list) or i >= len(seq):
                    size = len(seq) if isinstance(seq, list) else 0
                    raise AirframeError(
                        f"{where}: override {key}: {name} has {size} entries (0..{size - 1})"
                    )
                if last:
                    seq[i] = float(value)
                else:
                    node = seq[i]
            elif last:
                if isinstance(node[name], dict | list):
                    raise AirframeError(
                        f"{where}: override {key}: {name} is not a number field"
                    )
                node[name] = float(value)
            else:
                node = node[name]
    return doc


def parse_airframe(raw: Any, where: str) -> Airframe:
    """Check a parsed airframe document; every error names ``where`` and the field."""

    def fail(field: str, rule: str, value: object) -> AirframeError:
        return AirframeError(f"{where}: {field} {rule}, got {value!r}")

    if not isinstance(raw, dict):
        raise AirframeError(f"{where}: the top level must be a JSON object")
    missing = [k for k in _REQUIRED if k not in raw]
    if missing:
        raise AirframeError(
            f"{where}: missing field(s) {', '.join(missing)} (see README, 'Fly your own vehicle')"
        )
    extra = sorted(set(raw) - set(_REQUIRED) - set(_OPTIONAL))
    if extra:
        raise AirframeError(
            f"{where}: unknown field(s) {', '.join(extra)}; allowed: "
            f"{', '.join((*_REQUIRED, *_OPTIONAL))}"
        )

    def number(
        field: str, value: Any, lo: float | None = None, strict: bool = False
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise fail(field, "must be a number", value)
        v = float(value)
        if not math.isfinite(v):
            raise fail(field, "must be finite", value)
        if lo is not None and (v <= lo if strict else v < lo):
            raise fail(field, f"must be {'>' if strict else '>='} {lo:g}", value)
        return v

    def vector(field: str, value: Any, n: int) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != n:
            raise fail(field, f"must be a list of {n} numbers", value)
        return tuple(number(f"{field}[{i}]", x) for i, x in enumerate(value))

    name = raw["name"]
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        raise fail("name", "must be a non-empty word of letters, digits, - or _", name)
    mass = number("mass", raw["mass"], 0.0, strict=True)
    inertia = _inertia(raw["inertia"], fail, number)

    motors_raw = raw["motors"]
    if not isinstance(motors_raw, list) or len(motors_raw) < 4:
        raise fail("motors", "must be a list of at least 4 motors", motors_raw)
    motors: list[Motor] = []
    for i, m in enumerate(motors_raw):
        at = f"motors[{i}]"
        if not isinstance(m, dict):
            raise fail(at, "must be an object", m)
        miss = [k for k in _MOTOR_REQUIRED if k not in m]
        if miss:
            raise AirframeError(f"{where}: {at} is missing {', '.join(miss)}")
        extra = sorted(set(m) - set(_MOTOR_REQUIRED) - set(_MOTOR_OPTIONAL))
        if extra:
            raise AirframeError(
                f"{where}: {at} has unknown field(s) {', '.join(extra)}; allowed: "
                f"{', '.join((*_MOTOR_REQUIRED, *_MOTOR_OPTIONAL))}"
            )
        spin = m["spin"]
        if isinstance(spin, bool) or spin not in (1, -1):
            raise fail(f"{at}.spin", "must be +1 or -1", spin)
        lo = number(f"{at}.thrust_min", m["thrust_min"], 0.0)
        hi = number(f"{at}.thrust_max", m["thrust_max"], 0.0, strict=True)
        if hi <= lo:
            raise AirframeError(
                f"{where}: {at}.thrust_max must be > thrust_min ({lo!r}), got {m['thrust_max']!r}"
            )
        pos, mix = (
            vector(f"{at}.position", m["position"], 2),
            vector(f"{at}.mixer_position", m["mixer_position"], 2),
        )
        label = m.get("name", "")
        if not isinstance(label, str):
            raise fail(f"{at}.name", "must be a string", label)
        motors.append(
            Motor(
                position=(pos[0], pos[1]),
                mixer_position=(mix[0], mix[1]),
                spin=int(spin),
                thrust_min=lo,
                thrust_max=hi,
                efficiency=_efficiency(at, m.get("efficiency", 1.0), number, fail),
                name=label,
            )
        )
    yaw_c = number(
        "yaw_torque_coefficient", raw["yaw_torque_coefficient"], 0.0, strict=True
    )
    react_c = number(
        "reaction_torque_coefficient", raw["reaction_torque_coefficient"], 0.0, True
    )
    for what, key, c in (("position", "reaction_torque_coefficient", react_c),
                         ("mixer_position", "yaw_torque_coefficient", yaw_c)):  # fmt: skip
        _check_layout(where, motors, what, key, c)
    poly = raw["command_polynomial"]
    if not isinstance(poly, list) or not poly:
        raise fail(
            "command_polynomial",
            "must be a non-empty list of numbers (highest power first)",
            poly,
        )
    description = raw["description"]
    for key in ("description", "source"):
        if not isinstance(raw[key], str):
            raise fail(key, "must be a string", raw[key])
    v3 = {
        k: vector(k, raw[k], 3)
        for k in ("initial_marker_position", "marker_offset", "rope_attachment_offset")
    }
    return Airframe(
        name=name,
        mass=mass,
        inertia=inertia,
        motors=tuple(motors),
        yaw_torque_coefficient=yaw_c,
        reaction_torque_coefficient=react_c,
        command_polynomial=tuple(
            number(f"command_polynomial[{i}]", x) for i, x in enumerate(poly)
        ),
        drag_coefficient=number("drag_coefficient", raw["drag_coefficient"], 0.0),
        initial_marker_position=_v3(v3["initial_marker_position"]),
        marker_offset=_v3(v3["marker_offset"]),
        rope_attachment_offset=_v3(v3["rope_attachment_offset"]),
        description=description,
        path=where,
    )


def _efficiency(at: str, value: Any, number: Any, fail: Any) -> float:
    e = float(number(f"{at}.efficiency", value, 0.0))
    if e > 1.0:
        raise fail(
            f"{at}.efficiency", "must lie in [0, 1] (delivered / commanded)", value
        )
    return e


def _v3(v: tuple[float, ...]) -> Vec3:
    return (v[0], v[1], v[2])


def _inertia(value: Any, fail: Any, number: Any) -> tuple[Vec3, Vec3, Vec3]:
    rule = "must be a 3x3 matrix (list of 3 rows of 3 numbers)"
    if (
        not isinstance(value, list)
        or len(value) != 3
        or not all(isinstance(r, list) and len(r) == 3 for r in value)
    ):
        raise fail("inertia", rule, value)
    rows = [
        tuple(number(f"inertia[{i}][{j}]", x) for j, x in enumerate(r))
        for i, r in enumerate(value)
    ]
    j = np.array(rows)
    if not np.allclose(j, j.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(j).max()))):
        raise fail("inertia", "must be symmetric", value)
    ev = np.linalg.eigvalsh(j)
    if ev[0] <= 0.0:
        raise fail("inertia", "must be positive definite", value)
    if ev[0] + ev[1] < ev[2] * (1.0 - 1e-9):
        raise fail(
            "inertia",
            "must satisfy the triangle inequality of principal moments",
            value,
        )
    return (_v3(rows[0]), _v3(rows[1]), _v3(rows[2]))


def _check_layout(
    where: str, motors: list[Motor], what: str, key: str, c: float
) -> None:
    """The motors at ``what`` must span thrust, roll, pitch and yaw (rank-4 effectiveness matrix).

    A layout that cannot make one of the moments is not a vehicle that can be flown (nor trimmed in hover)."""
    rows = np.array(
        [
            [1.0] * len(motors),
            [-getattr(m, what)[1] for m in motors],
            [getattr(m, what)[0] for m in motors],
            [-m.spin * c for m in motors],
        ]
    )
    rank = int(
        np.linalg.matrix_rank(rows, tol=1e-9 * max(1.0, float(np.abs(rows).max())))
    )
    if rank < 4:
        raise AirframeError(
            f"{where}: motors[*].{what} with spins and {key} = {c!r} cannot produce thrust, roll, pitch "
            f"and yaw moments independently (effectiveness matrix rank {rank} < 4); move a motor or flip a spin"
        )
