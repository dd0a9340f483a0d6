"""Physical parameters of the vehicle (from its airframe file) and of the optional rope-slung ball (§2, §11, §14).

The parameters are frozen dataclasses so that a plant, once built, cannot drift away from the numbers that were logged
with it, and so that a bad number fails loudly at construction instead of as a solver divergence seconds later.
All vectors are in the vehicle's FRD body axes (x forward, y right, z down) unless a name says NED.
:class:`VehicleParams` defaults to the X8 of ``config/airframes/x8.json``; :meth:`VehicleParams.from_airframe`
builds any other (sim.plant.airframe reads the file, the controller core checks it: the vehicle's rules are the
airframe's).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from sim.plant.airframe import Airframe, load_airframe

Vec3 = tuple[float, float, float]

_X8 = load_airframe("x8")
"""The default vehicle, the paper's X8. Its offsets are the §2.1 table's differences at t = 0 (level, yaw 0):
composite COM at NED (0.0063, 0, 0.0573), tracking marker at (0.0293, 0, -0.04925), rope attachment at
(0.0078, 0, 0.0437); the motor table is point-symmetric (§14 #17), so equal thrusts give no moment."""


def _fail(cls: str, name: str, rule: str, value: object) -> ValueError:
    return ValueError(f"{cls}.{name} {rule}, got {value!r}")


def _positive(cls: str, name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise _fail(cls, name, "must be a finite number > 0", value)
    return v


def _finite(cls: str, name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise _fail(cls, name, "must be a finite number", value)
    return v


def _non_negative(cls: str, name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise _fail(cls, name, "must be a finite number >= 0", value)
    return v


def _vector(cls: str, name: str, value: Sequence[float], n: int) -> tuple[float, ...]:
    try:
        out = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise _fail(cls, name, f"must be {n} finite numbers", value) from None
    if len(out) != n or not all(math.isfinite(x) for x in out):
        raise _fail(cls, name, f"must be {n} finite numbers", value)
    return out


@dataclass(frozen=True)
class VehicleParams:
    """Rigid-body multirotor as flown by the plant (default: the X8, §14 #4: 2.025 kg with the §2.1 inertia).

    Motor thrusts act along -z_body at `motor_positions` (relative to the COM, FRD). The thrust-plane height is
    left out on purpose: a force along z_body applied anywhere on the body z line produces the same moment.
    """

    mass: float = _X8.mass
    """kg; the controller's m̂ too, so a payload-free hover is trimmed exactly."""
    inertia: tuple[Vec3, Vec3, Vec3] = _X8.inertia
    """kg m², about the COM, FRD, full 3×3 (the X8's 1e-3 product of inertia couples roll and yaw)."""
    motor_positions: tuple[tuple[float, float], ...] = tuple(
        m.position for m in _X8.motors
    )
    """(x, y) in m from the COM, FRD, motors 1..n in the airframe file's order."""
    spin: tuple[int, ...] = tuple(m.spin for m in _X8.motors)
    """+1 = CCW; sets the sign of each motor's reaction torque tau_z = -s * reaction_arm * T."""
    reaction_arm: float = _X8.reaction_torque_coefficient
    """m; K_tau / K_omega (§2.4). Deliberately not the mixer's 0.01 (§14 #16)."""
    drag_coefficient: float = _X8.drag_coefficient
    """kg/m; k_d in F_b = -k_d |v_b| (v_bx, v_by, 0) at the COM (§2.5, intended axes per §14 #2)."""
    gravity: float = 9.80665
    """m/s², along +z NED."""
    initial_marker_position: Vec3 = _X8.initial_marker_position
    """NED, m; where the tracking marker starts (level, yaw 0, at rest; §14 #18)."""
    marker_offset: Vec3 = _X8.marker_offset
    """FRD, m, from the COM to the tracking (Pixhawk) marker whose p, v the controller sees."""
    rope_attachment_offset: Vec3 = _X8.rope_attachment_offset
    """FRD, m, from the COM to the rope attachment A (X8: 15 mm below the frame COM, above the composite COM)."""
    efficiency: tuple[float, ...] = field(
        default=tuple(m.efficiency for m in _X8.motors)
    )
    """Per motor, delivered / commanded thrust (1 = healthy, 0 = failed); the controller is not told."""
    airframe: str = _X8.name
    """The airframe file's name, for the run's JSON."""

    @classmethod
    def from_airframe(cls, af: Airframe, **changes: object) -> VehicleParams:
        """The plant's parameters of an airframe (``changes``: other fields, e.g. a moved start position)."""
        values: dict[str, object] = {
            "mass": af.mass,
            "inertia": af.inertia,
            "motor_positions": tuple(m.position for m in af.motors),
            "spin": tuple(m.spin for m in af.motors),
            "reaction_arm": af.reaction_torque_coefficient,
            "drag_coefficient": af.drag_coefficient,
            "initial_marker_position": af.initial_marker_position,
            "marker_offset": af.marker_offset,
            "rope_attachment_offset": af.rope_attachment_offset,
            "efficiency": tuple(m.efficiency for m in af.motors),
            "airframe": af.name,
        }
        values.update(changes)
        return cls(**values)  # type: ignore[arg-type]  # each field's value from the airframe, checked by __post_init__

    @property
    def n_motors(self) -> int:
        return len(self.motor_positions)

    def __post_init__(self) -> None:
        # What makes these numbers a vehicle (mass > 0, a symmetric positive-definite inertia, ±1 spins, a layout
        # that spans the moments, efficiencies in [0, 1]) is the airframe's rule, decided by the core for every file
        # and override (sim.plant.airframe); here only what the plant's arithmetic needs: finite numbers, the shapes,
        # one entry per motor in each per-motor tuple.
        cls = "VehicleParams"
        object.__setattr__(self, "mass", _finite(cls, "mass", self.mass))
        rows = tuple(
            _vector(cls, f"inertia[{i}]", row, 3) for i, row in enumerate(self.inertia)
        )
        if len(rows) != 3:
            raise _fail(cls, "inertia", "must be a 3x3 matrix", self.inertia)
        object.__setattr__(self, "inertia", rows)
        object.__setattr__(
            self,
            "motor_positions",
            tuple(
                _vector(cls, f"motor_positions[{i}]", p, 2)
                for i, p in enumerate(self.motor_positions)
            ),
        )
        for name in ("spin", "efficiency"):
            values = tuple(getattr(self, name))
            if len(values) != self.n_motors:
                raise _fail(cls, name, f"must be {self.n_motors} values", values)
        object.__setattr__(self, "spin", tuple(int(s) for s in self.spin))
        object.__setattr__(
            self,
            "efficiency",
            _vector(cls, "efficiency", self.efficiency, self.n_motors),
        )
        for name in ("reaction_arm", "drag_coefficient"):
            object.__setattr__(self, name, _finite(cls, name, getattr(self, name)))
        object.__setattr__(self, "gravity", _positive(cls, "gravity", self.gravity))
        for name in (
            "initial_marker_position",
            "marker_offset",
            "rope_attachment_offset",
        ):
            object.__setattr__(self, name, _vector(cls, name, getattr(self, name), 3))

    @property
    def initial_com_position(self) -> np.ndarray:
        """NED start of the COM, the rigid body's reference point (level start, so FRD offsets map 1:1)."""
        com: np.ndarray = np.asarray(self.initial_marker_position) - np.asarray(
            self.marker_offset
        )
        return com

    @property
    def inertia_matrix(self) -> np.ndarray:
        return np.array(self.inertia, dtype=float)

    @property
    def weight(self) -> float:
        """N; what the motors must carry to hover without payload."""
        return self.mass * self.gravity


@dataclass(frozen=True)
class PayloadParams:
    """Off-nominal payload: ANCF cable rope hanging from A with a steel ball at its end (§11, §14 #3).

    The reference rope is bending-stiff for its length (EI ≈ 3.8 N m² over 0.115 m) and axially very stiff
    (EA ≈ 3.1e5 N), so the assembly swings almost as a rigid 0.142 m compound pendulum about A.
    """

    elements: int = 10
    """ANCF cable elements; the reference uses 10. Keep >= 8 if the rope may go slack (exudyn notes)."""
    length: float = 0.115
    """m, unstretched, from A to the top of the ball."""
    diameter: float = 0.014
    """m, solid circular section (sets mass, EA and EI)."""
    youngs_modulus: float = 2e9
    """Pa."""
    density: float = 1150.0
    """kg/m³; gives a rope mass of ≈ 0.0204 kg."""
    damping: float = 1e-3
    """s; stiffness-proportional coefficient alpha (axialDamping = alpha EA, bendingDamping = alpha EI, zeta = alpha
    omega / 2). The reference rope is effectively undamped (Chrono never reads its Rayleigh value); 1e-3 s damps the
    ≈ 300 Hz axial ringing (zeta ≈ 1) while leaving the 1.3 Hz pendulum swing untouched (it is not elastic)."""
    ball_mass: float = 0.530
    """kg; the paper's figure (§14 #3), not the 0.5388 kg of the reference code."""
    ball_radius: float = 0.0254
    """m; the rope end is pinned to the top of the ball, so the ball centre hangs length + radius below A."""
    clamped: bool = True
    """Also clamp the rope's end tangent to the ball's vertical axis (as the reference does); False pins only."""

    def __post_init__(self) -> None:
        cls = "PayloadParams"
        if (
            isinstance(self.elements, bool)
            or not isinstance(self.elements, int | np.integer)
            or self.elements < 1
        ):
            raise _fail(cls, "elements", "must be an integer >= 1", self.elements)
        object.__setattr__(self, "elements", int(self.elements))
        for name in (
            "length",
            "diameter",
            "youngs_modulus",
            "density",
            "ball_mass",
            "ball_radius",
        ):
            object.__setattr__(self, name, _positive(cls, name, getattr(self, name)))
        object.__setattr__(self, "damping", _non_negative(cls, "damping", self.damping))
        if not isinstance(self.clamped, bool | np.bool_):
            raise _fail(cls, "clamped", "must be a bool", self.clamped)
        object.__setattr__(self, "clamped", bool(self.clamped))

    @property
    def area(self) -> float:
        return math.pi * self.diameter**2 / 4.0

    @property
    def mass_per_length(self) -> float:
        return self.density * self.area

    @property
    def rope_mass(self) -> float:
        return self.mass_per_length * self.length

    @property
    def axial_stiffness(self) -> float:
        """EA, N."""
        return self.youngs_modulus * self.area

    @property
    def bending_stiffness(self) -> float:
        """EI, N m²."""
        return self.youngs_modulus * math.pi * self.diameter**4 / 64.0

    @property
    def ball_inertia(self) -> float:
        """kg m², solid sphere about its centre."""
        return 0.4 * self.ball_mass * self.ball_radius**2

    @property
    def total_mass(self) -> float:
        """kg, ball plus rope: what the attachment carries when everything hangs still."""
        return self.ball_mass + self.rope_mass
