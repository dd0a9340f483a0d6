"""pythonfmu slave: the exudyn plant (sim.plant.exudyn_plant.MultirotorPlant) behind the FMI 2.0 Co-Simulation
interface.

The vehicle is the airframe named in resources/plant_airframe.txt (written by the packager, ``--airframe``; absent:
the X8): the motor count is structural in FMI 2.0, so one plant FMU is built per airframe, its thrust inputs
``motor.thrust[1..n]`` matching that airframe's controller FMU.

One fmi2DoStep(t, h) = one ``MultirotorPlant.step(thrusts)`` with the thrusts the master set before the call, held over
[t, t + h]; the outputs are then the plant state at t + h. Before the first step (initialization mode and right
after it) the outputs are the state at t = 0, so a master can hand the controller its first measurement.

The plant is built in fmi2ExitInitializationMode from the parameters; its solver is initialised at the first
fmi2DoStep with that step's thrusts (``initial_thrust=None``), exactly as sim/run/master.py does it.

Refusals end the call with fmi2Fatal, because pythonfmu 0.7.0 maps every Python exception to it (logging the
exception text): a parameter outside its range (in fmi2ExitInitializationMode, naming the variable), a parameter set
after initialization, a step size other than the ``step`` parameter, a communication point that skips or repeats
time. A diverging solve returns fmi2Discard with an error-level log naming the time and the cause (fmi2Error is not
reachable through pythonfmu's wrapper). This file runs inside the FMU (resources/), so it imports only the plant,
never the master.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, ScalarVariable

from sim.plant.airframe import DEFAULT_AIRFRAME, load_airframe
from sim.plant.exudyn_plant import MultirotorPlant as _Plant
from sim.plant.exudyn_plant import PlantDivergence, PlantState
from sim.plant.vehicle import PayloadParams, VehicleParams

AIRFRAME_RESOURCE = "plant_airframe.txt"
"""resources/ file naming the plant's airframe (a name in resources/config/airframes/)."""


def thrust_inputs(n_motors: int) -> tuple[str, ...]:
    return tuple(f"motor.thrust[{i}]" for i in range(1, n_motors + 1))


THRUST_NAMES = thrust_inputs(8)
"""The X8's."""


@dataclass(frozen=True)
class Signal:
    """One output: name, unit ("" = dimensionless), description, and how to read it from a PlantState."""

    name: str
    unit: str
    description: str
    read: Callable[[PlantState], float]


def _vec(attr: str, i: int) -> Callable[[PlantState], float]:
    def read(s: PlantState) -> float:
        v = getattr(s, attr)
        return 0.0 if v is None else float(v[i])

    return read


def _scalar(attr: str) -> Callable[[PlantState], float]:
    def read(s: PlantState) -> float:
        v = getattr(s, attr)
        return 0.0 if v is None else float(v)

    return read


_XYZ = ("x", "y", "z")
OUTPUTS: tuple[Signal, ...] = (
    *(
        Signal(
            f"pos.{a}", "m", f"tracking-marker position, NED {a}", _vec("position", i)
        )
        for i, a in enumerate(_XYZ)
    ),
    *(
        Signal(
            f"vel.{a}", "m/s", f"tracking-marker velocity, NED {a}", _vec("velocity", i)
        )
        for i, a in enumerate(_XYZ)
    ),
    *(
        Signal(
            f"quat.{a}",
            "",
            f"attitude quaternion body FRD → NED, component {a}",
            _vec("quaternion", i),
        )
        for i, a in enumerate(("w", "x", "y", "z"))
    ),
    *(
        Signal(f"omega.{a}", "rad/s", f"body rate, FRD {a}", _vec("omega", i))
        for i, a in enumerate(_XYZ)
    ),
    *(
        Signal(f"com.{a}", "m", f"UAV centre of mass, NED {a}", _vec("com_position", i))
        for i, a in enumerate(_XYZ)
    ),
    *(
        Signal(
            f"ball.{a}",
            "m",
            f"ball centre, NED {a} (0 without payload)",
            _vec("ball_position", i),
        )
        for i, a in enumerate(_XYZ)
    ),
    Signal(
        "rope.tension",
        "N",
        "axial force of the first rope element at the UAV end; < 0 = compression (0 without payload)",
        _scalar("rope_tension"),
    ),
    Signal(
        "rope.stretch",
        "",
        "rope end-to-end distance over its unstretched length (0 without payload)",
        _scalar("rope_stretch"),
    ),
)
MEASUREMENT_NAMES: tuple[str, ...] = tuple(s.name for s in OUTPUTS[:13])
"""The outputs the controller FMU takes as its measurement inputs (same names)."""


@dataclass(frozen=True)
class Parameter:
    """One parameter: FMI name, type, unit, start value, description."""

    name: str
    kind: Callable[..., ScalarVariable]
    """Real, Integer or Boolean: pythonfmu's subclasses take ``start``, its base class does not."""
    unit: str
    start: float | int | bool
    description: str


_PAYLOAD_DEFAULT = PayloadParams()
_PAYLOAD_DOCS = {
    "elements": ("", "ANCF cable elements of the rope (>= 1; the reference uses 10)"),
    "length": ("m", "unstretched rope length, attachment A to the top of the ball"),
    "diameter": ("m", "rope diameter, solid circular section (sets its mass, EA, EI)"),
    "youngs_modulus": ("Pa", "rope Young's modulus (the rope stiffness)"),
    "density": ("kg/m3", "rope density"),
    "damping": ("s", "stiffness-proportional rope damping coefficient (>= 0)"),
    "ball_mass": ("kg", "ball mass"),
    "ball_radius": ("m", "ball radius"),
    "clamped": (
        "",
        "clamp the rope end tangent to the ball's axis (false: pinned only)",
    ),
}


def _payload_kind(value: object) -> Callable[..., ScalarVariable]:
    if isinstance(value, bool):
        return Boolean
    return Integer if isinstance(value, int) else Real


PARAMETERS: tuple[Parameter, ...] = (
    Parameter(
        "payload",
        Boolean,
        "",
        False,
        "off-nominal: hang the rope and ball from the UAV",
    ),
    *(
        Parameter(
            f"payload.{f.name}",
            _payload_kind(getattr(_PAYLOAD_DEFAULT, f.name)),
            _PAYLOAD_DOCS[f.name][0],
            getattr(_PAYLOAD_DEFAULT, f.name),
            _PAYLOAD_DOCS[f.name][1] + " (used only with payload = true)",
        )
        for f in fields(PayloadParams)
    ),
    Parameter(
        "step", Real, "s", 0.005, "communication step; every fmi2DoStep must use it"
    ),
    Parameter(
        "substeps", Integer, "", 1, "solver steps per communication step, thrust held"
    ),
    Parameter(
        "max_rope_strain",
        Real,
        "",
        0.05,
        "rope end-to-end strain beyond which the solve is declared diverged",
    ),
    Parameter(
        "max_motor_thrust",
        Real,
        "N",
        100.0,
        "a thrust input outside [0, this] is refused (fmi2Error) before stepping",
    ),
    Parameter(
        "newton_tolerance",
        Real,
        "",
        0.0,
        "exudyn's relative Newton tolerance; 0 = automatic "
        "(1e-8, 1e-7 with the clamped ball, 1e-6 for a stiff rope element)",
    ),
    Parameter(
        "spectral_radius", Real, "", 0.9, "generalized-α ρ∞ of the solver, in [0, 1]"
    ),
)


def units(n_motors: int = 8) -> dict[str, str]:
    """Variable → unit, for the packager (pythonfmu writes no units; ``build`` adds them to the modelDescription)."""
    return {
        **{n: "N" for n in thrust_inputs(n_motors)},
        **{s.name: s.unit for s in OUTPUTS},
        **{p.name: p.unit for p in PARAMETERS},
    }


UNITS = units(8)


class MultirotorPlant(Fmi2Slave):
    author = "funnel-mrac project"

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)
        resources = Path(str(self.resources or ""))
        named = resources / AIRFRAME_RESOURCE
        airframe = named.read_text().strip() if named.is_file() else DEFAULT_AIRFRAME
        # this FMU's own file, by path: the plant modules may have been imported from another FMU's resources/
        # (a process imports them once), which may since have been removed
        packaged = resources / "config" / "airframes" / f"{airframe}.json"
        source = packaged if packaged.is_file() else airframe
        self._vehicle = VehicleParams.from_airframe(load_airframe(source))
        n = self._vehicle.n_motors
        # the thrust inputs start at the hover share: an engine that never sets them hovers
        hover = self._vehicle.weight / n
        self.description = (
            f"exudyn multibody plant of the {airframe} airframe ({n} motors; optionally with a rope-slung ball) "
            "for the FunnelMRAC controller FMU: thrust inputs, measurement outputs with the same names as its "
            "inputs"
        )
        self._plant: _Plant | None = None
        self._initialized = (
            False  # after fmi2ExitInitializationMode: parameters are frozen
        )
        self._failure: str | None = None
        self._thrust = np.full(n, hover)
        self._params: dict[str, float | int | bool] = {
            p.name: p.start for p in PARAMETERS
        }
        self._state: PlantState | None = None
        self._out = np.zeros(len(OUTPUTS))
        for i, name in enumerate(thrust_inputs(n)):
            self.register_variable(
                Real(
                    name,
                    start=hover,
                    causality=Fmi2Causality.input,
                    variability=Fmi2Variability.continuous,
                    description=f"motor {i + 1} thrust along −z body, held over the step",
                    getter=self._thrust_getter(i),
                    setter=self._thrust_setter(i),
                )
            )
        for i, sig in enumerate(OUTPUTS):
            self.register_variable(
                Real(
                    sig.name,
                    causality=Fmi2Causality.output,
                    variability=Fmi2Variability.continuous,
                    description=sig.description,
                    getter=self._output_getter(i),
                )
            )
        self.register_variable(
            Integer(
                "solver.reduced_steps",
                causality=Fmi2Causality.output,
                variability=Fmi2Variability.discrete,
                description="communication steps in which the solver had to cut its step (Newton retry)",
                getter=lambda: 0 if self._plant is None else self._plant.reduced_steps,
            )
        )
        for p in PARAMETERS:
            self.register_variable(
                p.kind(
                    p.name,
                    start=p.start,
                    causality=Fmi2Causality.parameter,
                    variability=Fmi2Variability.fixed,
                    description=p.description,
                    getter=self._param_getter(p.name),
                    setter=self._param_setter(p.name),
                )
            )

    # pythonfmu calls these per value reference; closures keep the variable table the one place names live.
    def _thrust_getter(self, i: int) -> Callable[[], float]:
        return lambda: float(self._thrust[i])

    def _thrust_setter(self, i: int) -> Callable[[float], None]:
        def setter(value: float) -> None:
            self._thrust[i] = value

        return setter

    def _output_getter(self, i: int) -> Callable[[], float]:
        def getter() -> float:
            if (
                self._plant is None
            ):  # before the first step: the t = 0 state of the parameters set so far
                self._build()
            return float(self._out[i])

        return getter

    def _param_getter(self, name: str) -> Callable[[], float | int | bool]:
        return lambda: self._params[name]

    def _param_setter(self, name: str) -> Callable[[float | int | bool], None]:
        def setter(value: float | int | bool) -> None:
            if self._initialized:
                raise ValueError(
                    f"MultirotorPlant: parameter {name} cannot change after fmi2ExitInitializationMode "
                    "(the plant is built); set it before, or fmi2Reset"
                )
            self._params[name] = value
            self._plant = None  # rebuilt from the new parameters when next needed

        return setter

    # ---------------------------------------------------------------------------------------------------------------
    def exit_initialization_mode(self) -> None:
        if self._plant is None:
            self._build()
        self._initialized = True

    def _build(self) -> None:
        p = self._params
        step = float(p["step"])
        if not (math.isfinite(step) and step > 0.0):
            raise ValueError(
                f"MultirotorPlant: parameter step must be a finite number > 0 s, got {step!r}"
            )
        payload = None
        if p["payload"]:
            try:
                payload = PayloadParams(
                    # ignored by mypy below: checked by __post_init__
                    **{f.name: p[f"payload.{f.name}"] for f in fields(PayloadParams)}  # type: ignore[arg-type]
                )
            except ValueError as exc:
                raise ValueError(
                    "MultirotorPlant: invalid parameter "
                    + str(exc).replace("PayloadParams.", "payload.")
                ) from None
        tol = float(p["newton_tolerance"])
        try:
            plant = _Plant(
                vehicle=self._vehicle,
                payload=payload,
                step=step,
                initial_thrust=None,
                substeps=int(p["substeps"]),
                spectral_radius=float(p["spectral_radius"]),
                max_rope_strain=float(p["max_rope_strain"]),
                max_motor_thrust=float(p["max_motor_thrust"]),
                newton_tolerance=None if tol == 0.0 else tol,
            )
        except ValueError as exc:
            raise ValueError(f"MultirotorPlant: invalid parameter {exc}") from None
        self._plant = plant
        self._publish(plant.state())

    def _publish(self, state: PlantState) -> None:
        self._state = state
        for i, sig in enumerate(OUTPUTS):
            self._out[i] = sig.read(state)

    def do_step(self, current_time: float, step_size: float) -> bool:
        plant = self._plant
        if plant is None:
            raise RuntimeError(
                "MultirotorPlant: fmi2DoStep before fmi2ExitInitializationMode"
            )
        h = plant.h
        if abs(step_size - h) > 1e-9 * h:
            raise ValueError(
                f"MultirotorPlant at t = {current_time:.6g} s: step size {step_size!r} s differs from the step "
                f"parameter {h!r} s; set step to the master's communication step"
            )
        if abs(current_time - plant.time) > 1e-9 * max(1.0, plant.time):
            raise ValueError(
                f"MultirotorPlant: communication point {current_time!r} s is not the end of the previous step "
                f"({plant.time!r} s); the plant cannot go back or skip time"
            )
        if self._failure is not None:
            self.log(self._failure, Fmi2Status.error)
            return False
        try:
            state = plant.step(self._thrust.tolist())
        except PlantDivergence as exc:
            # pythonfmu turns any Python exception into fmi2Fatal; a diverged plant is fmi2Discard (the master
            # reads fmi2LastSuccessfulTime = t and may still get the last outputs) with the cause logged as an error.
            self._failure = f"MultirotorPlant diverged at t = {exc.time:.6g} s, cause {exc.cause}: {exc}"
            self.log(self._failure, Fmi2Status.error)
            return False
        self._publish(state)
        return True
