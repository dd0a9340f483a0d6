"""A multirotor from its airframe file (default the X8) + optional rope-slung ball as an exudyn multibody model,
stepped by a co-simulation master.

**Frames.** The model is built directly in NED with gravity (0, 0, +g), so no frame conversion happens at the
interface: positions and velocities are NED, body rates and loads are FRD, quaternions are (w, x, y, z) body → NED.
p and v are those of the tracking (Pixhawk) marker, not of the COM (reference §1).

**Loads.** One rigid body (the airframe file's mass and full inertia tensor; the X8: 2.025 kg, §2.1) on a
rotation-vector (Lie group) node, whose mass matrix is constant: with the cable's and the clamped ball's constant
too, exudyn builds the system mass matrix once, not every step as Euler parameters made it (0.86× the
instructions of a mission step; the flights moved ≤ 6.2e-7 m, docs/performance.md). The quaternion handed out is
computed from the node's rotation matrix, its sign kept continuous. The n thrusts
act along −z_body at the motors' physical (x, y) positions, each times its `efficiency` (a failed motor delivers
k_i·T_i; the controller is not told); for a rigid body that is exactly one body-fixed force −Σk_i·T_i and one
body-fixed torque Σ r_i × (0, 0, −k_i·T_i) + (0, 0, −s_i·c·k_i·T_i) at the COM (c = reaction_torque_coefficient,
0.0353 m on the X8), so exudyn gets 2 load updates per step, not 2n + 1.
Inputs are zero-order-hold: the thrusts given to `step` are held over the whole communication step (and all its
substeps). The quadratic drag −k_d‖v_b‖(v_bx, v_by, 0) is held the same way, from the start-of-step state the
controller saw: at flight speeds (≤ 3 m/s, ≈ 0.4 N) it changes far less over 5 ms than the thrusts do, and an
in-solver drag would need a Python callback in every Newton iteration.

**Payload.** ANCF cable (`ObjectANCFCable`, `exudyn.beams.GenerateBeamElementsAlongLine`), first node pinned to A.
The rope starts pre-stretched to its static hanging strain, so the stiff rope does not ring at its ≈ 300 Hz axial
mode, and the solver's initial accelerations include the first thrust (`initial_thrust`, or the first `step`).

*Clamped* (`clamped=True`, the product, as the reference): the ball is rigidly fixed to the last node with its axis
along the rope's end tangent, so its centre is c = r + R û, û = s/|s| (r, s: the end node's position and slope;
R the radius). A clamped sphere does not spin about û (isotropic inertia; neither the clamp's reaction torques nor
the loads at its centre have a component along û; it starts at rest), so its kinetic energy is exactly
½ m |ṙ + R dû/dt|² + ½ I_b |dû/dt|², I_b = 2/5 m R². The plant carries û in 7 auxiliary coordinates a = (p, q, l),
p = l + û and q = l − û per component, l = |s|: then s = l û reads s_i = (p_i² − q_i²)/4, and the 7 equations
(those 3, p_i + q_i equal for all i, l = (p_0 + q_0)/2, l² = |s|²) are one `ObjectConnectorCoordinateVector` with
constant linear and squared-coordinate terms: exudyn's C++, no user function. c and û are linear in (r, p, q), so
the ball is a constant 13 × 13 mass matrix on (end node, a) (`ObjectGenericODE2`), and its weight and disturbance
force F enter as their virtual work δc·F. These are the equations of motion of a rigid ball clamped by
g = [e_x·s, e_y·s] = 0 (its body axes e_x, e_y ⊥ s), which the plant used to evaluate in Python inside every Newton
iteration (now the test reference, tests/python/clamp_reference.py): the off-nominal missions agree with those
flights to 1.5e-8 m (docs/performance.md, "The clamp in C++"). Not taken: c = r + R s without the normalisation,
linear in the node's coordinates with no extra equation and 18 % fewer instructions per step, but the ball's R·F
then loads the end slope's stretch, which the cable resists only weakly (≈ 400 N m per unit stretch at 10
elements): |s| − 1 = 3.3e-4 instead of the rope's 1.7e-5, the ball hangs 8e-6 m low, and the funnel mission moved
by 4.5e-5 m.

*Pinned* (`clamped=False`): a rigid ball (Euler parameters) on a spherical joint at its top, free to rotate.

**Stepping.** Implicit generalized-α (ρ∞ = 0.9; 1.0 diverged with a stiff rope; explicit integrators reject the
rope's joints and would need h ≲ 1e-6 s). Two drivers over the same model, same results (tested):

* `run(n, controller)` is the product driver: exudyn owns the loop through a pre-step callback and keeps its
  Jacobian between steps, 2–4× cheaper than `step` with the rope. The controller sees the start-of-step state.
  `adaptiveStep` is off (exactly one callback per solver step, i.e. per substep); a Newton failure there is
  rescued (below).
* `step(thrusts)` is the per-step API for a master that must own the loop (an FMI plant FMU's `doStep`): one
  persistent `MainSolverImplicitSecondOrder`, `SolveSteps` up to (k+1)·h per call, which refactorises the
  Jacobian every call. `adaptiveStep` stays on: with it off, repeated `SolveSteps` calls are silently wrong; with
  it on, a Newton failure is retried with a cut step (counted in `reduced_steps`).

**Rescue of a failed step** (beyond the paper: an instrument's safeguard, not a model change). When Newton fails
in `run`, the flight goes on from the start of the failed step on the per-step solver (a fresh
`MainSolverImplicitSecondOrder` started from that state, cut steps allowed, the same held thrust): the
restart re-derives the generalized-α accelerations from the equations of motion instead of carrying the
algorithmic ones. On the plant of issue 25 (commit a8f43f4, before the rotation-vector node) the payload
campaign's 0.25-kg ball on the 0.1-m rope failed at t = 3.38–3.83 s under all three controllers; one restart each
flew the mission through (the plant of today flies that point without one). An actuator dead time (`run`'s
`input_delay`) carries over: the thrusts still on their way switch in at the same substeps as before the failure
(a step with a switch mid-step is solved in two spans). `step` gets the same restart after
its cut steps fail. Should the restarted step fail too, it is
tried again at 10× and then 100× the relative Newton tolerance, that step only (the next one is back at the
plant's own). Each retry is counted in `retries` and logged (logger `sim.plant.exudyn_plant`); a run that needs none
takes none, so it is bit-identical with the plant before the rescue existed. A step that none of this solves raises
`PlantDivergence` with cause `solver_failure`: the plant, not the controller, failed (the campaign's
`plant_failure`).

**Newton tolerance.** With 20 or 40 elements of the reference rope (EI/l_e³ = 2e7 and 1.6e8 N/m) exudyn's default
relative tolerance 1e-8 lies below the residual's round-off floor: Newton stalls and the run fails at any step size.
1e-6 removes that (1e-7 still failed at 40 elements) and moves a 10-element flight by < 3 µm, so `newton_tolerance`
defaults to 1e-8 while EI/l_e³ ≤ 5e6 N/m (the reference rope at 10 elements: 2.5e6) and to 1e-6 above it. The
clamped ball's auxiliary coordinates raise that floor as well: at 1e-8 the off-nominal funnel mission stalled at
t = 8.4 s (residual 8.3e-8 after 25 iterations), so a clamped ball gets 1e-7, which moved the classical mission (the
one that flew through at 1e-8) by ≤ 1e-9 m.

**Input lag.** Generalized-α carries its algorithmic acceleration across a load jump, so a held thrust acts
h/(2·substeps) late: a +1 N thrust step on the X8 alone, held 0.5 s, moved it like an exact solution delayed by
2.49 / 1.25 / 0.63 ms with 1 / 2 / 4 substeps (velocity short by a·h/2 at 1 substep); a master that cares should ask
for substeps.

**Divergence** raises `PlantDivergence` naming the time and the cause: a thrust that is NaN, negative or absurd
(`PlantInputError`, refused before stepping, so nothing is lost), a failed solve, a non-finite state, or a rope
strain beyond `max_rope_strain`.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
from exudyn import beams
from exudyn.rigidBodyUtilities import InertiaSphere, RigidBodyInertia
from numpy.typing import NDArray

from sim.plant.vehicle import PayloadParams, VehicleParams

log = logging.getLogger("sim.plant.exudyn_plant")
_OV = exu.OutputVariableType
_CONFIG = exu.ConfigurationType
_DEFAULT_VEHICLE = VehicleParams()
_ZERO3 = (0.0, 0.0, 0.0)
Vector = Sequence[float] | NDArray[np.float64]
"""Numbers the plant takes (thrusts, forces): a sequence or a float array; it copies them as floats."""
_ORIGIN = [0.0, 0.0, 0.0]
_NodeOutput = Callable[[Any, Any], NDArray[np.float64]]


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    """Σ a_i b_i summed left to right, as `_dot8` does (the same rounding for any motor count)."""
    s = a[0] * b[0]
    for i in range(1, len(a)):
        s += a[i] * b[i]
    return s


def _dot8(a: Sequence[float], b: Sequence[float]) -> float:
    return (
        a[0] * b[0]
        + a[1] * b[1]
        + a[2] * b[2]
        + a[3] * b[3]
        + a[4] * b[4]
        + a[5] * b[5]
        + a[6] * b[6]
        + a[7] * b[7]
    )


@dataclass(frozen=True)
class PlantState:
    """Snapshot handed to the controller and the master's log; its arrays are fresh (views of one fresh vector
    when the plant made it), safe to keep."""

    time: float
    """s since the start."""
    position: np.ndarray
    """NED, m, of the tracking marker (what the controller tracks, §1), not of the COM."""
    velocity: np.ndarray
    """NED, m/s, of the tracking marker."""
    quaternion: np.ndarray
    """(w, x, y, z), body FRD → NED; w ≥ 0 not enforced (it stays near +1 in normal flight)."""
    omega: np.ndarray
    """rad/s, body rates in FRD."""
    com_position: np.ndarray
    """NED, m, of the UAV's COM (the rigid body's reference point); for diagnostics and drag."""
    ball_position: np.ndarray | None
    """NED, m, ball centre; None without payload."""
    rope_tension: float | None
    """N, axial force of the first rope element at the UAV end; negative means compression (slack rope)."""
    rope_stretch: float | None
    """End-to-end distance over the unstretched length (1.0 = nominal; < 1 when bowed)."""
    packed: np.ndarray | None = field(default=None, repr=False, compare=False)
    """Every value in one float64 vector, :data:`PACKED_FIELDS` order (the arrays above are views of it), as the
    plant hands states out: the master's log stacks a mission's states in one call (:meth:`pack` for the rest)."""

    @classmethod
    def from_packed(
        cls,
        packed: np.ndarray,
        tension: float | None = None,
        stretch: float | None = None,
    ) -> PlantState:
        """The state whose values are ``packed`` (tension and stretch also as the floats they were)."""
        ball = packed[17:20] if packed.shape[0] == PACKED_WIDTH_WITH_BALL else None
        return cls(
            float(packed[0]),
            packed[1:4],
            packed[4:7],
            packed[7:11],
            packed[11:14],
            packed[14:17],
            ball,
            tension,
            stretch,
            packed,
        )

    def pack(self) -> np.ndarray:
        """The :attr:`packed` vector (built from the fields when the state was made from them)."""
        if self.packed is not None:
            return self.packed
        parts: list[Sequence[float] | np.ndarray] = [
            (self.time,),
            self.position,
            self.velocity,
            self.quaternion,
            self.omega,
            self.com_position,
        ]
        if self.ball_position is not None:
            rope = (
                math.nan if self.rope_tension is None else self.rope_tension,
                math.nan if self.rope_stretch is None else self.rope_stretch,
            )
            parts += [self.ball_position, rope]
        return np.concatenate(parts).astype(np.float64, copy=False)


PACKED_FIELDS = (
    "time",
    "position",
    "velocity",
    "quaternion",
    "omega",
    "com_position",
    "ball_position",
    "rope_tension",
    "rope_stretch",
)
"""The order of :attr:`PlantState.packed`: 1 + 3 + 3 + 4 + 3 + 3 = 17 values, then 3 + 1 + 1 with a ball."""
PACKED_WIDTH = 17
PACKED_WIDTH_WITH_BALL = 22


class PlantDivergence(RuntimeError):
    """The plant cannot be trusted beyond `time`; `cause` says why, in a short machine-friendly word."""

    SOLVER = "solver_failure"
    NON_FINITE = "non_finite_state"
    ROPE_STRETCH = "rope_overstretch"

    INVALID_THRUST = "invalid_thrust"

    def __init__(self, message: str, *, time: float, cause: str) -> None:
        super().__init__(message)
        self.time = time
        self.cause = cause


class PlantInputError(PlantDivergence, ValueError):
    """Thrusts the plant refuses to apply (NaN, negative, absurdly large), raised before the step is taken.

    A PlantDivergence, so a co-simulation master that stops on divergence keeps its log up to this step; also a
    ValueError, because the fault is in the input, not in the plant.
    """


def _add_clamped_ball(
    mbs: exu.MainSystem, p: PayloadParams, end: int, g: float
) -> tuple[int, int]:
    """The ball rigidly clamped to the rope's end node: its mass on (r, û) with û = s/|s| exact (module docstring).

    Returns the ball's object (an `ObjectGenericODE2` on the end node and an auxiliary node) and the auxiliary node.
    """
    m, radius = p.ball_mass, p.ball_radius
    # û is carried by 7 auxiliary coordinates a = (p, q, l) with p = l + û and q = l − û componentwise, l = |s|: then
    # s = l û reads s_i = (p_i² − q_i²)/4, which exudyn's coordinate constraint expresses in C++ (linear terms plus
    # squares of single coordinates); the 7 equations (3 of s, 2 making p_i + q_i the same for all i, l = (p_0 + q_0)/2
    # and l² = |s|²) fix a uniquely from s near the start (û = +s/|s|): Jacobian regular while |s| ≠ 0.
    s0 = [
        float(x) + float(y)
        for x, y in zip(
            mbs.GetNodeParameter(end, "referenceCoordinates")[3:],
            mbs.GetNodeParameter(end, "initialCoordinates")[3:],
            strict=True,
        )
    ]
    length = math.sqrt(s0[0] * s0[0] + s0[1] * s0[1] + s0[2] * s0[2])
    u0 = [x / length for x in s0]
    aux = mbs.AddNode(
        eii.NodeGenericODE2(
            referenceCoordinates=[0.0] * 7,
            initialCoordinates=[length + x for x in u0]
            + [length - x for x in u0]
            + [length],
            initialCoordinates_t=[0.0] * 7,
            numberOfODE2Coordinates=7,
        )
    )
    # Coordinates of the object: r 0-2, s 3-5 (end node), p 6-8, q 9-11, l 12 (aux); c = r + R û, û = (p − q)/2.
    eye, zero = np.eye(3), np.zeros((3, 3))
    centre = np.hstack(
        [eye, zero, 0.5 * radius * eye, -0.5 * radius * eye, np.zeros((3, 1))]
    )
    tangent = np.hstack([zero, zero, 0.5 * eye, -0.5 * eye, np.zeros((3, 1))])
    mass = m * centre.T @ centre + 0.4 * m * radius * radius * tangent.T @ tangent
    ball = mbs.AddObject(
        eii.ObjectGenericODE2(
            nodeNumbers=[end, aux],
            massMatrix=mass,
            forceVector=_ball_force(radius, (0.0, 0.0, m * g)),
        )
    )
    linear, squares = np.zeros((7, 13)), np.zeros((7, 13))
    for i in range(3):  # (p_i² − q_i²)/4 − s_i
        squares[i, 6 + i], squares[i, 9 + i], linear[i, 3 + i] = 0.25, -0.25, -1.0
    linear[3, [6, 9, 7, 10]] = [1.0, 1.0, -1.0, -1.0]  # p_0 + q_0 − p_1 − q_1
    linear[4, [7, 10, 8, 11]] = [1.0, 1.0, -1.0, -1.0]  # p_1 + q_1 − p_2 − q_2
    linear[5, [12, 6, 9]] = [1.0, -0.5, -0.5]  # l − (p_0 + q_0)/2
    squares[6, 12], squares[6, 3:6] = 1.0, -1.0  # l² − |s|²
    # One marker over the object's 13 coordinates against ground: two node markers allocated twice as much per call
    # in exudyn, enough for its allocation warning (docs/performance.md, "The clamp in C++").
    ground = mbs.AddNode(eii.NodePointGround())
    mbs.AddObject(
        eii.ObjectConnectorCoordinateVector(
            markerNumbers=[
                mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=ground)),
                mbs.AddMarker(eii.MarkerObjectODE2Coordinates(objectNumber=ball)),
            ],
            scalingMarker0=np.zeros((7, 0)),
            scalingMarker1=linear,
            quadraticTermMarker0=np.zeros((7, 0)),
            quadraticTermMarker1=squares,
            offset=[0.0] * 7,
        )
    )
    return ball, aux


def _ball_force(radius: float, force: Sequence[float]) -> list[float]:
    """Generalized force of F at the clamped ball's centre on (r, s, p, q, l): δc·F with c = r + R (p − q)/2."""
    h = 0.5 * radius
    return [
        *force,
        0.0,
        0.0,
        0.0,
        *(h * f for f in force),
        *(-h * f for f in force),
        0.0,
    ]


Quaternion = tuple[float, float, float, float]


def _quaternion(r: Sequence[float], near: Quaternion) -> Quaternion:
    """The unit quaternion (w, x, y, z) of a row-major rotation matrix, of the two signs the one nearer ``near``
    (Shepperd: the largest of the four candidate divisors, so no cancellation near any rotation).

    The UAV's rotation-vector node has no quaternion coordinates of its own; choosing the sign by the previous
    step's quaternion keeps it continuous, as integrated Euler parameters are: the mission yaws through ±180°,
    where a fixed w ≥ 0 would flip it."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    trace = r00 + r11 + r22
    if not math.isfinite(trace + r01 + r02 + r10 + r12 + r20 + r21):
        # a diverged state: the caller's finiteness check reports it
        return (math.nan, math.nan, math.nan, math.nan)
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = (0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s)
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        q = ((r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s)
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        q = ((r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        q = ((r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s)
    if q[0] * near[0] + q[1] * near[1] + q[2] * near[2] + q[3] * near[3] >= 0.0:
        return q
    return (-q[0], -q[1], -q[2], -q[3])


RELAXED_TOLERANCE_FACTORS = (10.0, 100.0)
"""Multiples of the plant's Newton tolerance a failed step is retried at once a restart alone did not solve it
(module docstring, "Rescue of a failed step"); 1e-6 instead of 1e-8 moved a 10-element flight by < 3 µm."""


@dataclass(frozen=True)
class PlantRetry:
    """One rescue of a failed step (module docstring, "Rescue of a failed step")."""

    time: float
    """s, the start of the step that failed (a cut step's, with cut steps)."""
    action: str
    """``restart`` (a fresh solver from that state) or ``relaxed_tolerance`` (the same at a looser tolerance)."""
    detail: str
    """What failed, and the tolerance the retry used."""


_STIFF_ELEMENT = 5e6
"""N/m, EI/l_e³ above which exudyn's default Newton tolerance stalls at round-off (module docstring)."""
_CLAMPED_TOLERANCE = 1e-7
"""The clamped ball's auxiliary coordinates raise the round-off floor: at 1e-8 Newton stalled (module docstring)."""


def _default_newton_tolerance(payload: PayloadParams | None) -> float:
    if payload is None:
        return 1e-8
    element = payload.length / payload.elements
    if payload.bending_stiffness / element**3 > _STIFF_ELEMENT:
        return 1e-6
    return _CLAMPED_TOLERANCE if payload.clamped else 1e-8


class MultirotorPlant:
    """Multirotor rigid body (+ ANCF rope and ball) advanced in fixed communication steps with held inputs.

    `run` is the product driver (exudyn owns the loop, keeps its Jacobian); `step` is the per-step API for a master
    that owns the loop (module docstring). Same results either way.
    """

    def __init__(
        self,
        vehicle: VehicleParams = _DEFAULT_VEHICLE,
        payload: PayloadParams | None = None,
        step: float = 0.005,
        initial_thrust: Sequence[float] | None = None,
        substeps: int = 1,
        *,
        spectral_radius: float = 0.9,
        max_rope_strain: float = 0.05,
        max_motor_thrust: float = 100.0,
        newton_tolerance: float | None = None,
        hold_uav: bool = False,
        air_velocity: Callable[[float], Sequence[float] | np.ndarray] | None = None,
    ) -> None:
        """Build and assemble the model at rest, level, yaw 0, with the tracking marker at its start position.

        initial_thrust: the thrust the controller outputs at t = 0. exudyn computes the initial accelerations when the
          solver is initialised, so they must already include it; otherwise the stiff rope starts with a jolt and
          rings. None defers initialisation to the first `step`/`run`, which then uses that first thrust.
        substeps: solver steps per communication step, all with the same held input; more of them reduce the
          generalized-α lag behind input jumps (≈ h/2) and help a stiffer or slacker rope.
        spectral_radius: generalized-α ρ∞; < 1 damps the unresolved rope modes (1.0 diverged with a stiff rope).
        max_rope_strain: end-to-end rope strain beyond which the run is declared diverged (a real rope would have
          failed long before, and the ANCF solution is meaningless there).
        max_motor_thrust: N per motor; a thrust outside [0, max_motor_thrust] (or NaN) is refused with a
          PlantInputError before stepping. The default is ≈ 10× the X8's 10.625 N saturation: beyond it the input
          comes from a broken controller, not from a flight.
        newton_tolerance: exudyn's relative Newton tolerance (residual reduction per step); None: 1e-8 (exudyn's
          default), or 1e-6 for a rope whose element bending stiffness EI/l_e³ exceeds 5e6 N/m. With such a rope
          (the reference rope from 20 elements on) 1e-8 lies below the round-off floor of the residual: Newton
          stalls and the step fails at any step size (module docstring). 1e-6 moves a flight by < 3 µm.
        hold_uav: clamp the UAV to the ground (all 6 DOF) to study the payload alone; a test and diagnostic aid.
        air_velocity: wind, t (s) → NED air velocity (m/s), read at the start of each step; the drag law then acts on
          the air-relative velocity v − w (a vehicle at rest in a wind is pushed along with it). None: still air.
          Only the vehicle sees the wind (the plant has no drag on the ball or the rope).
        """
        if not (isinstance(step, float | int) and math.isfinite(step) and step > 0.0):
            raise ValueError(f"step must be a finite number > 0 s, got {step!r}")
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
        if not (math.isfinite(spectral_radius) and 0.0 <= spectral_radius <= 1.0):
            raise ValueError(
                f"spectral_radius must lie in [0, 1], got {spectral_radius!r}"
            )
        if not (math.isfinite(max_rope_strain) and max_rope_strain > 0.0):
            raise ValueError(
                f"max_rope_strain must be a finite number > 0, got {max_rope_strain!r}"
            )
        if not (math.isfinite(max_motor_thrust) and max_motor_thrust > 0.0):
            raise ValueError(
                f"max_motor_thrust must be a finite number > 0 N, got {max_motor_thrust!r}"
            )
        self.max_motor_thrust = float(max_motor_thrust)
        if newton_tolerance is None:
            newton_tolerance = _default_newton_tolerance(payload)
        if not (math.isfinite(newton_tolerance) and 0.0 < newton_tolerance < 1.0):
            raise ValueError(
                f"newton_tolerance must lie in (0, 1), got {newton_tolerance!r}"
            )
        self.newton_tolerance = float(newton_tolerance)
        self.reduced_steps = 0
        """Communication steps in which exudyn had to cut the step (Newton failed at the full step); `step` only."""
        self.retries: list[PlantRetry] = []
        """Every rescue of a failed step, in order (module docstring, "Rescue of a failed step")."""
        self._failure: PlantDivergence | None = None
        self.vehicle = vehicle
        self.payload = payload
        self.h = float(step)
        self.substeps = substeps
        self.max_rope_strain = float(max_rope_strain)
        self._k = 0  # communication steps taken
        self._solver: exu.MainSolverImplicitSecondOrder | None = None
        self._ran = False

        # Thrust vector T (n) → body wrench: F_z = -ΣT; M = Σ r_i × (0, 0, -T_i) + (0, 0, -s_i c T_i).
        self.n_motors = vehicle.n_motors
        self._dot = _dot8 if self.n_motors == 8 else _dot
        # A healthy airframe skips the product (× 1.0 is exact anyway; the X8's results stay bit-identical).
        eff = vehicle.efficiency
        self._efficiency = None if all(e == 1.0 for e in eff) else list(eff)
        xy = np.array(vehicle.motor_positions)
        spin = np.array(vehicle.spin, dtype=float)
        moment_map = np.vstack([-xy[:, 1], xy[:, 0], -spin * vehicle.reaction_arm])
        self._moment_rows = tuple(tuple(row) for row in moment_map.tolist())
        self._marker_offset = tuple(vehicle.marker_offset)
        self._kd = vehicle.drag_coefficient
        self._rot: list[float] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        # the sign reference of the next state's quaternion
        self._quat: Quaternion = (1.0, 0.0, 0.0, 0.0)
        self._v_com: list[float] = [0.0, 0.0, 0.0]
        self._air_velocity = air_velocity

        self._build(spectral_radius, float(newton_tolerance), hold_uav)
        self._state = self._read_state(check=False)
        if initial_thrust is not None:
            self._initialize_solver(self._checked_thrusts(initial_thrust))

    # ----------------------------------------------------------------------------------------------------------------
    # model
    def _build(
        self, spectral_radius: float, newton_tolerance: float, hold_uav: bool
    ) -> None:
        v, p = self.vehicle, self.payload
        gvec = [0.0, 0.0, v.gravity]
        self._sc = exu.SystemContainer()
        mbs = self._mbs = self._sc.AddSystem()
        ground = mbs.CreateGround()
        com0 = v.initial_com_position
        uav = mbs.CreateRigidBody(
            inertia=RigidBodyInertia(v.mass, inertiaTensor=v.inertia_matrix),
            referencePosition=com0,
            gravity=gvec,
            # A rotation-vector (Lie group) node: its mass matrix is constant, so with the cable's and the
            # clamped ball's exudyn builds the system mass matrix once instead of every step (Euler parameters make
            # it configuration-dependent): 0.86× the instructions of an off-nominal mission step.
            nodeType=exu.NodeType.RotationRotationVector,
            returnDict=True,
        )
        self._uav_body, self._uav_node = uav["bodyNumber"], uav["nodeNumber"]
        m_com = mbs.AddMarker(
            eii.MarkerBodyRigid(bodyNumber=self._uav_body, localPosition=list(_ZERO3))
        )
        # Thrust and drag combine into one body-fixed force and one body-fixed torque at the COM: for a rigid body that
        # is exactly the n forces at the motor positions, at 2 instead of 2n + 1 load updates per step.
        self._load_force = mbs.AddLoad(
            eii.LoadForceVector(
                markerNumber=m_com, loadVector=list(_ZERO3), bodyFixed=True
            )
        )
        self._load_torque = mbs.AddLoad(
            eii.LoadTorqueVector(
                markerNumber=m_com, loadVector=list(_ZERO3), bodyFixed=True
            )
        )
        self._load_dist_uav = mbs.AddLoad(
            eii.LoadForceVector(markerNumber=m_com, loadVector=list(_ZERO3))
        )
        if hold_uav:
            m_g = mbs.AddMarker(
                eii.MarkerBodyRigid(bodyNumber=ground, localPosition=list(com0))
            )
            mbs.AddObject(
                eii.ObjectJointGeneric(
                    markerNumbers=[m_g, m_com], constrainedAxes=[1] * 6
                )
            )

        self._ball_node = self._ball_body = None
        self._rope_nodes: list[int] = []
        # rope_node_positions' (node, axis) → coordinate index, and the nodes' reference positions
        self._rope_index: NDArray[np.intp] | None = None
        self._rope_reference: NDArray[np.float64] = np.zeros((0, 3))
        self._rope_first_element = None
        self._load_dist_ball = None
        # The clamped ball's object and auxiliary node.
        self._clamped_ball: int | None = None
        self._ball_aux: int | None = None
        if p is not None:
            self._build_payload(mbs, p, com0, gvec)

        ss = self._settings = exu.SimulationSettings()
        ti = ss.timeIntegration
        ti.verboseMode = 0
        ti.generalizedAlpha.spectralRadius = spectral_radius
        ti.newton.relativeTolerance = newton_tolerance
        ti.generalizedAlpha.computeInitialAccelerations = True
        ti.endTime = self.h
        ti.numberOfSteps = self.substeps
        # Repeated SolveSteps on one persistent solver are only correct with adaptiveStep on (exudyn notes);
        # it never reduces the step unless Newton fails, which is then a better outcome than an abort.
        ti.adaptiveStep = True
        ss.solution.file.write = False
        ss.solution.sensors.active = False
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        ss.show.computationTime = False
        ss.show.statistics = False
        ss.show.globalTimers = False
        ss.parallel.numberOfThreads = 1
        mbs.Assemble()

    def _build_payload(
        self, mbs: exu.MainSystem, p: PayloadParams, com0: np.ndarray, gvec: list[float]
    ) -> None:
        v = self.vehicle
        attach0 = com0 + np.array(v.rope_attachment_offset)
        ea, ei, mu, length, g = (
            p.axial_stiffness,
            p.bending_stiffness,
            p.mass_per_length,
            p.length,
            v.gravity,
        )
        template = eii.ObjectANCFCable(
            massPerLength=mu,
            axialStiffness=ea,
            bendingStiffness=ei,
            axialDamping=p.damping * ea,
            bendingDamping=p.damping * ei,
        )
        rope = beams.GenerateBeamElementsAlongLine(
            mbs,
            attach0,
            attach0 + np.array([0.0, 0.0, length]),
            p.elements,
            template,
            gravity=gvec,
        )
        self._rope_nodes = list(rope["nodes"])
        self._rope_first_element = rope["elements"][0]

        # Clean start: pre-stretch each node to the static hanging strain eps(s) = (m_ball + mu (L - s)) g / EA and
        # the displacement u(s) = ∫ eps, so the undamped-ish rope does not ring at its ≈ 300 Hz axial mode.
        def strain(s: float) -> float:
            return (p.ball_mass + mu * (length - s)) * g / ea

        def stretch(s: float) -> float:
            return (p.ball_mass * s + mu * (length * s - 0.5 * s * s)) * g / ea

        for i, node in enumerate(self._rope_nodes):
            s = length * i / p.elements
            mbs.SetNodeParameter(
                node, "initialCoordinates", [0.0, 0.0, stretch(s), 0.0, 0.0, strain(s)]
            )

        m_attach = mbs.AddMarker(
            eii.MarkerBodyPosition(
                bodyNumber=self._uav_body, localPosition=list(v.rope_attachment_offset)
            )
        )
        m_first = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=self._rope_nodes[0]))
        mbs.AddObject(
            eii.SphericalJoint(
                markerNumbers=[m_attach, m_first], constrainedAxes=[1, 1, 1]
            )
        )
        end = self._rope_nodes[-1]
        if p.clamped:
            self._clamped_ball, self._ball_aux = _add_clamped_ball(mbs, p, end, g)
            return
        ball = mbs.CreateRigidBody(
            inertia=InertiaSphere(p.ball_mass, p.ball_radius),
            referencePosition=attach0
            + np.array([0.0, 0.0, length + stretch(length) + p.ball_radius]),
            gravity=gvec,
            nodeType=exu.NodeType.RotationEulerParameters,
            returnDict=True,
        )
        self._ball_body, self._ball_node = ball["bodyNumber"], ball["nodeNumber"]
        m_last = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=end))
        m_ball_top = mbs.AddMarker(
            eii.MarkerBodyPosition(
                bodyNumber=self._ball_body, localPosition=[0.0, 0.0, -p.ball_radius]
            )
        )
        mbs.AddObject(
            eii.SphericalJoint(
                markerNumbers=[m_last, m_ball_top], constrainedAxes=[1, 1, 1]
            )
        )
        m_ball = mbs.AddMarker(
            eii.MarkerBodyPosition(
                bodyNumber=self._ball_body, localPosition=list(_ZERO3)
            )
        )
        self._load_dist_ball = mbs.AddLoad(
            eii.LoadForceVector(markerNumber=m_ball, loadVector=list(_ZERO3))
        )

    # ----------------------------------------------------------------------------------------------------------------
    # public API
    @property
    def time(self) -> float:
        """s; counted in whole communication steps so that it never drifts from k·h."""
        return self._k * self.h

    def state(self) -> PlantState:
        """The state at `time` (start of the next step), as the controller should see it."""
        return self._state

    @property
    def rope_nodes(self) -> int:
        """How many nodes the rope has (elements + 1, the first at the vehicle); 0 without payload."""
        return len(self._rope_nodes)

    def rope_node_positions(self) -> NDArray[np.float64]:
        """NED positions (m) of the rope's nodes now, from the vehicle end to the ball, shape (rope_nodes, 3).

        Inside `run`'s controller callback this is the start-of-step configuration, the one its state is read
        from. For the animation's rope (sim.run.rope_series), not for the controller. Read as reference + current
        coordinates from one copy of the system's coordinate vector: what GetNodeOutput(node, Position) returns,
        at ≈ 1/5 of the cost of asking each node (≈ 11 µs against 57 µs a step for 11 nodes)."""
        if self._rope_index is None:
            mbs = self._mbs
            self._rope_reference = np.array(
                [
                    mbs.GetNodeParameter(n, "referenceCoordinates")[:3]
                    for n in self._rope_nodes
                ]
            ).reshape(-1, 3)
            starts = [mbs.GetNodeODE2Index(n) for n in self._rope_nodes]
            self._rope_index = np.array(
                [[i, i + 1, i + 2] for i in starts], dtype=np.intp
            ).reshape(-1, 3)
        q: NDArray[np.float64] = np.asarray(self._mbs.systemData.GetODE2Coordinates())
        return self._rope_reference + q[self._rope_index]

    def set_disturbance(
        self, uav_force: Vector = _ZERO3, ball_force: Vector = _ZERO3
    ) -> None:
        """Hold external NED forces (N) on the UAV COM and on the ball centre from the next step on (gusts, pushes).

        They stay until changed; a ball force without payload is an error rather than silently dropped.
        """
        fu = self._checked_vector("uav_force", uav_force)
        fb = self._checked_vector("ball_force", ball_force)
        self._mbs.SetLoadParameter(self._load_dist_uav, "loadVector", fu)
        if self._clamped_ball is not None:
            assert self.payload is not None
            # its force vector also carries its weight (NED)
            weight = (0.0, 0.0, self.payload.ball_mass * self.vehicle.gravity)
            f = [float(x) + w for x, w in zip(fb, weight, strict=True)]
            self._mbs.SetObjectParameter(
                self._clamped_ball,
                "forceVector",
                _ball_force(self.payload.ball_radius, f),
            )
        elif self._load_dist_ball is None:
            if any(fb):
                raise ValueError("ball_force needs a payload; this plant has none")
        else:
            self._mbs.SetLoadParameter(self._load_dist_ball, "loadVector", fb)

    @property
    def efficiency(self) -> tuple[float, ...]:
        """Each motor's delivered / commanded thrust now (the airframe's, or as `set_efficiency` changed it)."""
        e = self._efficiency
        return (1.0,) * self.n_motors if e is None else tuple(e)

    def set_efficiency(self, efficiency: Sequence[float]) -> None:
        """Change each motor's delivered / commanded thrust from the next step on (a motor failing in flight)."""
        eff = [float(e) for e in efficiency]
        if len(eff) != self.n_motors or not all(0.0 <= e <= 1.0 for e in eff):
            raise ValueError(
                f"efficiency must be {self.n_motors} numbers in [0, 1], got {efficiency!r}"
            )
        self._efficiency = None if all(e == 1.0 for e in eff) else eff

    def step(self, thrusts: Vector) -> PlantState:
        """Hold the n motor thrusts (N, airframe file order, along -z_body) for one step and advance by `step` s."""
        if self._ran:
            raise RuntimeError(
                "MultirotorPlant.run() has consumed this plant; build a new one to step it"
            )
        if self._failure is not None:
            # After a failed solve exudyn's solver state is undefined; stepping on would report fiction.
            raise RuntimeError(
                f"MultirotorPlant cannot step on after diverging ({self._failure}); build a new plant"
            )
        t = self._checked_thrusts(thrusts)
        try:
            return self._advance(t)
        except PlantDivergence as exc:
            self._failure = exc
            raise

    def _advance(self, t: list[float]) -> PlantState:
        if self._solver is None:
            self._initialize_solver(t)
        else:
            self._apply_loads(t)
        self._finish_step()
        return self._state

    def _finish_step(self, solver_steps: int | None = None) -> None:
        """Solve the communication step k → k + 1 under the loads set now (cut steps allowed), rescuing a failure.

        solver_steps: how many solver steps are left of it (`substeps`, fewer after a dead time's mid-step switch).
        """
        self._solve_span((self._k + 1) * self.h, solver_steps or self.substeps)
        self._k += 1
        self._state = self._read_state()

    def _solve_span(self, t_end: float, solver_steps: int) -> None:
        """Solve to ``t_end``, ``solver_steps`` solver steps on, under the loads set now: a cut step is counted in
        `reduced_steps`, a failure rescued."""
        solver = self._solver
        assert solver is not None
        failure = self._solve_to(t_end)
        if failure is None:
            # exudyn restarts its step index at 1 on every SolveSteps call: more steps than asked = a cut step.
            if solver.it.currentStepIndex - 1 > solver_steps:
                self.reduced_steps += 1
        else:
            self._rescue(t_end, f"{failure} even with a cut step")

    def _solve_to(self, t_end: float) -> str | None:
        """Run the per-step solver to ``t_end``; None, or what failed."""
        solver = self._solver
        assert solver is not None
        solver.it.endTime = t_end
        try:
            # exudyn 1.13.6's stubs declare SolveSteps and InitializeSolver without self
            ok = solver.SolveSteps(self._mbs, self._settings)  # type: ignore[call-arg]
        except Exception as exc:  # exudyn raises ModelError/InternalError/RuntimeError on a failed solve
            return f"exudyn raised {exc!r}"
        return None if ok else "Newton did not converge"

    def _rescue(self, t_end: float, failure: str) -> None:
        """A step to ``t_end`` failed (``failure``): restart from the start of the failed step, then at looser
        tolerances (module docstring, "Rescue of a failed step"); raise PlantDivergence when nothing solves it."""
        tried = [failure]
        for factor in (1.0, *RELAXED_TOLERANCE_FACTORS):
            tolerance = self.newton_tolerance * factor
            t_fail = self._restart_solver(_CONFIG.StartOfStep, tolerance)
            action = "restart" if factor == 1.0 else "relaxed_tolerance"
            detail = f"{tried[-1]} at t = {t_fail:.6g} s; retried from there at Newton tolerance {tolerance:g}"
            log.warning("plant: %s step to t = %.6g s: %s", action, t_end, detail)
            self.retries.append(PlantRetry(t_fail, action, detail))
            failure_now = self._solve_to(t_end)
            if failure_now is None:
                if (
                    factor != 1.0
                ):  # the next step is solved at the plant's own tolerance again
                    self._restart_solver(_CONFIG.Current, self.newton_tolerance)
                return
            tried.append(failure_now)
        raise self._divergence(
            PlantDivergence.SOLVER,
            self.time,
            f"the step to t = {t_end:.6g} s failed ({tried[0]}); restarted from its start and at "
            f"{', '.join(f'{f:g}' for f in RELAXED_TOLERANCE_FACTORS)}× the Newton tolerance "
            f"{self.newton_tolerance:g}, it still failed ({tried[-1]})",
        )

    def _restart_solver(self, configuration: Any, tolerance: float) -> float:
        """A fresh per-step solver started from the system's ``configuration`` (its state and time), at
        ``tolerance``, cut steps allowed; returns that time. The held loads stay as they are."""
        mbs = self._mbs
        sd = mbs.systemData
        t = float(sd.GetTime(configuration))
        for get, put in (
            (sd.GetODE2Coordinates, sd.SetODE2Coordinates),
            (sd.GetODE2Coordinates_t, sd.SetODE2Coordinates_t),
            (sd.GetAECoordinates, sd.SetAECoordinates),
            (sd.GetDataCoordinates, sd.SetDataCoordinates),
        ):
            put(get(configuration=configuration), configuration=_CONFIG.Initial)
        ss = exu.SimulationSettings()
        ss.SetDictionary(self._settings.GetDictionary())
        ti = ss.timeIntegration
        ti.startTime = t
        ti.endTime = (
            t + self.h
        )  # the solver's step is (end − start) / numberOfSteps: h / substeps, as before
        ti.newton.relativeTolerance = tolerance
        ti.adaptiveStep = True
        solver = exu.MainSolverImplicitSecondOrder()
        try:
            solver.InitializeSolver(mbs, ss)  # type: ignore[call-arg]  # stubs: no self
        except Exception as exc:
            raise self._divergence(
                PlantDivergence.SOLVER,
                self.time,
                f"the solver could not be restarted at t = {t:.6g} s: {exc!r}",
            ) from exc
        self._solver, self._settings = solver, ss
        return t

    def run(
        self,
        n_steps: int,
        controller: Callable[[PlantState], Vector],
        *,
        input_delay: int = 0,
    ) -> None:
        """Fly `n_steps` communication steps with `controller` in the loop, exudyn owning the loop.

        Same semantics as calling `step(controller(plant.state()))` n times (the controller sees the start-of-step
        state), 2–4× cheaper in the plant, but only from a fresh plant and only once: exudyn's SolveDynamic
        restarts from the initial configuration.

        input_delay: an actuator dead time in solver substeps (h / substeps each): the thrusts returned for step k
          act from substep k·substeps + input_delay on, i.e. from t_k + input_delay·h/substeps, and until the first
          of them arrives the first thrust acts (the vehicle held at rest by it before t = 0, as the solver's initial
          accelerations assume). A latency that is not a whole number of steps switches the thrust mid-step.
        """
        if self._ran or self._k != 0:
            raise RuntimeError(
                "MultirotorPlant.run() needs a fresh plant (no step() or run() before)"
            )
        if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 0:
            raise ValueError(f"n_steps must be an integer >= 0, got {n_steps!r}")
        if (
            isinstance(input_delay, bool)
            or not isinstance(input_delay, int)
            or input_delay < 0
        ):
            raise ValueError(
                f"input_delay must be an integer >= 0 (solver substeps), got {input_delay!r}"
            )
        if n_steps == 0:
            return
        self._ran = True
        mbs, n_sub = self._mbs, self.substeps
        # The controller's own t = 0 output sets the initial accelerations (any constructor initial_thrust is
        # superseded: SolveDynamic starts a fresh solver from the loads present now).
        t0 = self._checked_thrusts(controller(self._state))
        self._apply_loads(t0)
        pending: list[BaseException] = []
        first = [True]
        # With a dead time the thrusts wait here from their step's first substep to the one they act from.
        in_flight: deque[list[float]] = deque()
        acting = [t0]
        phase = input_delay % n_sub
        last = [0]  # the substep computed last: after a failure, the one that failed

        def prestep(mbs_: exu.MainSystem, t: float) -> bool:
            # t is the END time of the (sub)step about to be computed; the state is the start-of-step state.
            i = last[0] = round(t * n_sub / self.h) - 1  # 0-based substep index
            j = i % n_sub
            if j and (not input_delay or j != phase):
                return True
            try:
                if j == 0:
                    if first[0]:
                        first[0] = False
                        thr = t0
                    else:
                        self._k = i // n_sub
                        self._state = self._read_state()
                        thr = self._checked_thrusts(controller(self._state))
                    if not input_delay:
                        self._apply_loads(thr)
                        return True
                    in_flight.append(thr)
                if j == phase and i >= input_delay:
                    # the thrusts of step (i − input_delay) / substeps: the oldest still waiting
                    acting[0] = in_flight.popleft()
                    self._apply_loads(acting[0])
                elif j == 0:
                    # no new thrust yet, but the drag follows this step's state as it does without a delay
                    self._apply_loads(acting[0])
            except BaseException as exc:  # re-raised once SolveDynamic has returned
                pending.append(exc)
                return False
            return True

        ss = exu.SimulationSettings()
        ss.SetDictionary(self._settings.GetDictionary())
        ss.timeIntegration.endTime = n_steps * self.h
        ss.timeIntegration.numberOfSteps = n_steps * n_sub
        ss.timeIntegration.adaptiveStep = False  # exactly one callback per substep
        mbs.SetPreStepUserFunction(prestep)
        failure = None
        try:
            if not mbs.SolveDynamic(ss):
                failure = "SolveDynamic returned False (Newton failed)"
        except Exception as exc:
            if pending:
                raise pending[0] from None
            failure = f"exudyn raised {exc!r}"
        finally:
            mbs.SetPreStepUserFunction(0)  # type: ignore[arg-type]  # 0 removes it; the stub admits a function only
        if pending:
            raise pending[0]
        if failure is None:
            self._k = n_steps
            self._state = self._read_state()
            return
        # Newton failed in communication step k, whose thrusts are applied: rescue it on the per-step solver,
        # then fly the rest there (module docstring, "Rescue of a failed step"), the dead time's thrusts switched
        # in at the same substeps as in `prestep`.
        # the substep from which step k's due thrust acts
        switch = self._k * n_sub + phase
        if phase and last[0] < switch and switch >= input_delay:
            # failed before that switch: rescued up to it, then switched, then on to the step's end
            self._rescue(switch * self.h / n_sub, failure)
            acting[0] = in_flight.popleft()
            self._apply_loads(acting[0])
            self._finish_step(n_sub - phase)
        else:
            self._rescue((self._k + 1) * self.h, failure)
            self._k += 1
            self._state = self._read_state()
        while self._k < n_steps:
            thr = self._checked_thrusts(controller(self._state))
            if not input_delay:
                self._apply_loads(thr)
                self._finish_step()
                continue
            in_flight.append(thr)
            switch = self._k * n_sub + phase
            if not phase and switch >= input_delay:
                acting[0] = in_flight.popleft()
            self._apply_loads(acting[0])
            if phase and switch >= input_delay:
                self._solve_span(switch * self.h / n_sub, phase)
                acting[0] = in_flight.popleft()
                self._apply_loads(acting[0])
                self._finish_step(n_sub - phase)
            else:
                self._finish_step()

    # ----------------------------------------------------------------------------------------------------------------
    # internals
    def _initialize_solver(self, thrusts: list[float]) -> None:
        self._apply_loads(thrusts)
        solver = exu.MainSolverImplicitSecondOrder()
        try:
            solver.InitializeSolver(self._mbs, self._settings)  # type: ignore[call-arg]  # stubs: no self
        except Exception as exc:
            raise self._divergence(
                PlantDivergence.SOLVER,
                self.time,
                f"solver initialisation failed: {exc!r}",
            ) from exc
        self._solver = solver

    def _apply_loads(self, thrusts: list[float]) -> None:
        """Set the held wrench; drag from the last read (start-of-step) COM velocity.

        Plain floats: at 3 and 8 components numpy's per-call overhead exceeds the arithmetic (docs/performance.md).
        """
        fx = fy = 0.0
        if self._kd > 0.0:
            (vx, vy, vz), r = self._v_com, self._rot
            if self._air_velocity is not None:  # air-relative: v − w
                wx, wy, wz = (float(c) for c in self._air_velocity(self.time))
                vx, vy, vz = vx - wx, vy - wy, vz - wz
            # v_b = Rᵀ v (R is row-major body → NED)
            bx = r[0] * vx + r[3] * vy + r[6] * vz
            by = r[1] * vx + r[4] * vy + r[7] * vz
            bz = r[2] * vx + r[5] * vy + r[8] * vz
            c = -self._kd * math.sqrt(bx * bx + by * by + bz * bz)
            fx, fy = c * bx, c * by
        mx, my, mz = self._moment_rows
        if self._efficiency is not None:  # what the motors deliver: k_i T_i
            thrusts = [k * t for k, t in zip(self._efficiency, thrusts, strict=True)]
        dot = self._dot
        set_load = self._mbs.SetLoadParameter
        set_load(self._load_force, "loadVector", [fx, fy, -math.fsum(thrusts)])
        set_load(
            self._load_torque,
            "loadVector",
            [dot(mx, thrusts), dot(my, thrusts), dot(mz, thrusts)],
        )

    def _read_state(self, check: bool = True) -> PlantState:
        """Read the state at `time`; with `check`, refuse one that is no longer finite or has overstretched the rope.

        The initial state is not checked: a master must get to log it before a bound it violates stops the run.

        The kinematics run on plain floats; what is handed out is one numpy vector (PlantState.packed) and views.
        """
        mbs, node = self._mbs, self._uav_node
        out = cast(
            _NodeOutput, mbs.GetNodeOutput
        )  # exudyn's stub says list; it returns arrays
        com = out(node, _OV.Position)
        v_com = out(node, _OV.Velocity)
        r = out(node, _OV.RotationMatrix).tolist()
        omega = out(node, _OV.AngularVelocityLocal)
        quat = self._quat = _quaternion(r, self._quat)
        cx, cy, cz = com.tolist()
        vx, vy, vz = self._v_com = v_com.tolist()
        wx, wy, wz = omega.tolist()
        self._rot = r
        ox, oy, oz = self._marker_offset
        # p = c + R o,  v = v_c + R (ω × o)
        px = cx + r[0] * ox + r[1] * oy + r[2] * oz
        py = cy + r[3] * ox + r[4] * oy + r[5] * oz
        pz = cz + r[6] * ox + r[7] * oy + r[8] * oz
        ux, uy, uz = wy * oz - wz * oy, wz * ox - wx * oz, wx * oy - wy * ox
        qx = vx + r[0] * ux + r[1] * uy + r[2] * uz
        qy = vy + r[3] * ux + r[4] * uy + r[5] * uz
        qz = vz + r[6] * ux + r[7] * uy + r[8] * uz
        # One sum is finite iff every term is (NaN and ±inf propagate; overflow to inf is divergence too).
        # (tolist and float adds: ndarray.sum costs ≈ 1.5 µs a call here)
        e0, e1, e2, e3 = quat
        total = px + py + pz + qx + qy + qz + wx + wy + wz + e0 + e1 + e2 + e3
        tension = stretch = None
        t = self.time
        if self.payload is not None:
            axial = mbs.GetObjectOutputBody(
                self._rope_first_element, _OV.ForceLocal, _ORIGIN
            )
            tension = float(
                cast(float, axial)
            )  # a scalar for a cable, whatever the stub says
            (ax, ay, az), (bx, by, bz) = (
                out(self._rope_nodes[0], _OV.Position).tolist(),
                out(self._rope_nodes[-1], _OV.Position).tolist(),
            )
            dx, dy, dz = bx - ax, by - ay, bz - az
            stretch = math.sqrt(dx * dx + dy * dy + dz * dz) / self.payload.length
            if self._ball_aux is None:
                b0, b1, b2 = out(self._ball_node, _OV.Position).tolist()
            else:  # c = r + R û, û = (p − q)/2
                a = out(self._ball_aux, _OV.Coordinates).tolist()
                h = 0.5 * self.payload.ball_radius
                b0 = bx + h * (a[0] - a[3])
                b1 = by + h * (a[1] - a[4])
                b2 = bz + h * (a[2] - a[5])
            total += tension + b0 + b1 + b2
            if (
                check
                and math.isfinite(total)
                and not stretch - 1.0 <= self.max_rope_strain
            ):
                raise self._divergence(
                    PlantDivergence.ROPE_STRETCH,
                    t,
                    f"rope end-to-end strain {stretch - 1.0:.4g} exceeds {self.max_rope_strain:g}",
                )
        if check and not math.isfinite(total):
            raise self._divergence(
                PlantDivergence.NON_FINITE, t, "the state is no longer finite"
            )
        # one vector for the whole state (its fields are views of it): see PlantState.packed
        values = [t, px, py, pz, qx, qy, qz, e0, e1, e2, e3, wx, wy, wz, cx, cy, cz]
        if self.payload is not None:
            values += (b0, b1, b2, tension, stretch)
        packed = np.array(values)
        return PlantState.from_packed(packed, tension, stretch)

    def _divergence(self, cause: str, t: float, what: str) -> PlantDivergence:
        hint = "a smaller step or more substeps"
        if self.payload is not None:
            hint += ", or a softer/more damped rope (PayloadParams.youngs_modulus, .damping)"
        return PlantDivergence(
            f"plant diverged at t = {t:.6g} s: {what}; try {hint}", time=t, cause=cause
        )

    def _checked_thrusts(self, thrusts: Vector) -> list[float]:
        t_now = self.time
        n = self.n_motors
        what = f"MultirotorPlant at t = {t_now:.6g} s: thrusts must be {n} numbers (N, motors 1..{n})"
        try:
            t = [float(x) for x in thrusts]
        except (TypeError, ValueError):
            raise ValueError(f"{what}, got {thrusts!r}") from None
        if len(t) != n:
            raise ValueError(f"{what}, got {len(t)} of them: {thrusts!r}")
        top = self.max_motor_thrust
        if all(0.0 <= x <= top for x in t):  # NaN fails both comparisons
            return t
        listed = ", ".join(
            f"motor {i + 1} = {x!r} N" for i, x in enumerate(t) if not 0.0 <= x <= top
        )
        raise PlantInputError(
            f"plant refused the thrusts at t = {t_now:.6g} s, before stepping: {listed}; each must be finite and "
            f"in [0, {top:g}] N (the controller has diverged or mis-scaled its output)",
            time=t_now,
            cause=PlantDivergence.INVALID_THRUST,
        )

    @staticmethod
    def _checked_vector(name: str, value: Vector) -> np.ndarray:
        try:
            f = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"{name} must be 3 finite numbers (N, NED), got {value!r}"
            ) from None
        if f.shape != (3,) or not np.isfinite(f).all():
            raise ValueError(f"{name} must be 3 finite numbers (N, NED), got {value!r}")
        return f
