"""Airframe files (``config/airframes/<name>.json``): the vehicle as data, read and checked before anything runs.

One file describes one multirotor for both sides of the loop: the controller FMU is built from it
(``make fmu AIRFRAME=<name>``) and the exudyn plant is built from it here. What makes a file valid is decided in
one place, the controller core (``funnel_mrac::airframe``, Rust): :func:`load_airframe` asks its command line,
``funnel-mrac check-airframe`` (crate ``cli/``, built by ``make funnel-mrac``), and maps the normalized airframe
it prints to :class:`Airframe`. A file is refused whole, once, with the file and the field named, in the core's
words::

    config/airframes/quad.json: `motors[2].spin`: must be +1 (counter-clockwise) or -1 (clockwise), got 0

Plant-only variations (a campaign's heavier vehicle, a weaker motor) are *overrides* the checker applies to the
file's values before its check (:func:`load_airframe`): the controller is not told, its FMU keeps the nominal file.
Each document is checked once per process (verdicts are kept by the hash of its bytes and overrides); a plant FMU,
which cannot run the checker, carries the verdicts of its airframe files (:func:`save_verdict`).
"""

from __future__ import annotations

import hashlib
import json
import numbers
import subprocess
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from sim.programs import RELEASE_DIR, workspace_program

_ROOT = Path(__file__).resolve().parents[2]
AIRFRAME_DIR = _ROOT / "config" / "airframes"
"""Where named airframes live (``--airframe quad`` = ``config/airframes/quad.json``)."""
DEFAULT_AIRFRAME = "x8"

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]

INERTIA_SCALE = "inertia_scale"
"""Override key (not a file field): multiplies the whole inertia tensor (a campaign axis; the checker's
``funnel_mrac_cli::INERTIA_SCALE``)."""
PROGRAM_ENV = "FUNNEL_MRAC_CLI"
"""Environment variable naming the ``funnel-mrac`` program to use instead of the workspace's release build."""
BUILT_PROGRAM = RELEASE_DIR / "funnel-mrac"
CHECKED = "checked"
"""Where verdicts stand beside the files they judge (``<dir>/checked/<hash>.json``, the checker's output): a plant
FMU carries them (:func:`save_verdict`); a checkout has none."""
_CHECK_TIMEOUT_S = 60.0


class AirframeError(ValueError):
    """An airframe file (or an override of it) that cannot be flown: names the file, the field and the rule."""


class CheckerError(RuntimeError):
    """The airframe checker (``funnel-mrac``) is not built or did not answer: says how to build it."""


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
    numeric field of the file, or ``inertia_scale`` (the whole tensor times that factor). The checker applies them
    to the file's values before its check, so an override out of range is refused like a bad file.
    """
    path = airframe_path(source)
    where = _shown(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise AirframeError(f"{where}: cannot read: {exc}") from None
    settings = _settings(overrides or {})
    if settings:
        # a value refused now may be the override's, not the file's: say both
        where = f"{where} with the overrides {dict(overrides or {})}"
    verdict = _verdict(text, settings, where, path.parent / CHECKED)
    return _from_checked(json.loads(verdict), where)


def save_verdict(path: Path) -> Path:
    """Check the airframe file ``path`` and write the checker's verdict beside it (:data:`CHECKED`), where
    :func:`load_airframe` finds it without the checker (the plant FMU's packager): returns the written file."""
    text = path.read_text(encoding="utf-8")
    verdicts = path.parent / CHECKED
    out = verdicts / f"{_key(text, ())}.json"
    verdicts.mkdir(exist_ok=True)
    out.write_text(_verdict(text, (), _shown(path), verdicts) + "\n")
    return out


_Settings = tuple[tuple[str, str], ...]
_VERDICTS: dict[str, str] = {}
"""Accepted documents' normalized airframes (JSON text), by :func:`_key`: a campaign loads the same file per run."""


def _settings(overrides: Mapping[str, float]) -> _Settings:
    return tuple((key, _text(value)) for key, value in overrides.items())


def _text(value: object) -> str:
    """An override's value for the checker, which parses it exactly: a number as the float Python computes with
    (a numpy float32's too), in the shortest text that reads back as it; anything else as written, to be refused."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return repr(float(value))
    return str(value)


def _key(text: str, settings: _Settings) -> str:
    return hashlib.sha256(json.dumps([text, settings]).encode()).hexdigest()


def _verdict(text: str, settings: _Settings, where: str, verdicts: Path) -> str:
    """The normalized airframe the checker prints for ``text`` with ``settings`` (kept, or stored in
    ``verdicts``), or its refusal raised."""
    key = _key(text, settings)
    normalized = _VERDICTS.get(key)
    if normalized is None:
        # by the file's directory, not this module's: a process imports the plant modules once, from the first
        # plant FMU it loads, and then flies other FMUs' files with them
        stored = verdicts / f"{key}.json"
        normalized = stored.read_text().strip() if stored.is_file() else None
    if normalized is None:
        sets = [arg for k, v in settings for arg in ("--set", f"{k}={v}")]
        try:
            proc = subprocess.run(
                [str(program()), "check-airframe", "-", *sets, "--json"],
                input=text,
                capture_output=True,
                text=True,
                timeout=_CHECK_TIMEOUT_S,
                check=False,
            )
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise CheckerError(f"{program()} did not run: {exc}") from None
        if proc.returncode == 1:
            raise AirframeError(f"{where}: {_refusal(proc.stdout)}")
        if proc.returncode != 0:
            raise CheckerError(
                f"{program()} failed (exit status {proc.returncode}) on {where}: {proc.stderr.strip()}"
            )
        normalized = proc.stdout.strip()
    _VERDICTS[key] = normalized
    return normalized


def _refusal(stdout: str) -> str:
    """The checker's message (the core's ``ConfigError``: `field`: rule) from its ``--json`` refusal."""
    try:
        message = json.loads(stdout)["message"]
    except (ValueError, KeyError, TypeError):
        raise CheckerError(
            f"{program()} refused without its JSON answer: {stdout!r}"
        ) from None
    return str(message)


@cache
def program() -> Path:
    """The ``funnel-mrac`` to run: :data:`PROGRAM_ENV`, else the workspace's release build."""
    exe = workspace_program(PROGRAM_ENV, BUILT_PROGRAM, CheckerError)
    if exe is None:
        raise CheckerError(
            f"{BUILT_PROGRAM} is not built, and airframe files are checked by it: build it with "
            "`make funnel-mrac` (cargo build --release -p funnel-mrac-cli)"
        )
    return exe


def _from_checked(doc: dict[str, Any], where: str) -> Airframe:
    """The checker's normalized airframe as the plant's :class:`Airframe` (every field present and valid)."""

    def vec3(v: list[float]) -> Vec3:
        return (v[0], v[1], v[2])

    return Airframe(
        name=doc["name"],
        mass=doc["mass"],
        inertia=(
            vec3(doc["inertia"][0]),
            vec3(doc["inertia"][1]),
            vec3(doc["inertia"][2]),
        ),
        motors=tuple(
            Motor(
                position=(m["position"][0], m["position"][1]),
                mixer_position=(m["mixer_position"][0], m["mixer_position"][1]),
                spin=m["spin"],
                thrust_min=m["thrust_min"],
                thrust_max=m["thrust_max"],
                efficiency=m["efficiency"],
                name=m["name"],
            )
            for m in doc["motors"]
        ),
        yaw_torque_coefficient=doc["yaw_torque_coefficient"],
        reaction_torque_coefficient=doc["reaction_torque_coefficient"],
        command_polynomial=tuple(doc["command_polynomial"]),
        drag_coefficient=doc["drag_coefficient"],
        initial_marker_position=vec3(doc["initial_marker_position"]),
        marker_offset=vec3(doc["marker_offset"]),
        rope_attachment_offset=vec3(doc["rope_attachment_offset"]),
        description=doc["description"],
        path=where,
    )
