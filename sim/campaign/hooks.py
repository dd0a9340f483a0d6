"""A scenario's sensor, actuator and plant models, as the hooks :func:`sim.run.master.run_mission` accepts.

* Sensor (``measure``): the FMU sees the plant state of ``delay_steps`` steps ago (the initial state until then)
  plus seeded white noise: N(0, σ²) on each position, velocity and rate component, and a random rotation
  exp(δ), δ ~ N(0, σ² I₃) in body axes, composed onto the attitude quaternion.
* Actuator (``actuate``): from ``motor_fault_time`` on, motor i delivers k × its commanded thrust: the plant's
  efficiency of that motor (the airframe file's ``motors[i].efficiency``) is set to k, from the start through the
  airframe override, later by ``MultirotorPlant.set_efficiency``. That is physically what a weaker motor/propeller does
  (same command, less thrust); the controller is not told, and the log keeps what it commanded.
* Actuator delay (``actuator_delay_steps`` steps + ``actuator_latency`` s): not a hook but the plant's, through
  ``RunConfig.actuator_delay``: :meth:`sim.plant.exudyn_plant.MultirotorPlant.run` switches the thrusts of t_k in at
  t_k + delay, on its solver-substep grid (``plant_substeps``), u_0 until then. The FMU is told a latency only by
  ``declared_latency`` (its ``latency`` parameter), which may differ from the true one on purpose.
* Airframe: the scenario's airframe with its plant-only overrides (mass and inertia scale), as
  :func:`sim.run.master.plant_vehicle` builds it; the controller FMU keeps its nominal airframe.
* Plant: payload, rope and floor from the scenario, the initial position offset moves the whole vehicle (and the
  hanging rope and ball with it), the wind enters the drag law (:mod:`.wind`). The initial *velocity* offset is an
  impulse over the first communication step on the vehicle and on the ball (the rope's mass split between them):
  exudyn's rope cannot start with a consistent velocity field otherwise. Generalized-α (ρ∞ = 0.9) carries the
  step's algorithmic acceleration into the next one, so a force F held for one step h moved the vehicle by
  1.5 F h / m, measured (X8 alone and with the ball, to 0.3 %); the force is m Δv / (1.5 h), and the velocity
  from t = 2h on is Δv (tested).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim.campaign.scenario import Scenario
from sim.campaign.wind import air_velocity_function
from sim.plant.exudyn_plant import MultirotorPlant
from sim.plant.vehicle import PayloadParams
from sim.run.config import RunConfig
from sim.run.master import plant_vehicle

IMPULSE_GAIN = 1.5
"""Velocity change per F h / m of a force held over one step, measured on this plant (module docstring)."""


def _quat_mul(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


class Sensor:
    """Delay then noise on the 13 inputs (p, v, q, ω)."""

    def __init__(self, sc: Scenario) -> None:
        self.sc = sc
        self.rng = np.random.default_rng([sc.seed, 1])
        self.history: list[NDArray[np.float64]] = []

    @property
    def active(self) -> bool:
        s = self.sc
        return bool(
            s.delay_steps
            or s.noise_position
            or s.noise_velocity
            or s.noise_attitude
            or s.noise_rate
        )

    def __call__(self, t: float, meas: NDArray[np.float64]) -> NDArray[np.float64]:
        s = self.sc
        self.history.append(meas.copy())
        k = len(self.history) - 1
        y = self.history[max(0, k - s.delay_steps)].copy()
        if len(self.history) > s.delay_steps + 1:
            self.history.pop(0)
        r = self.rng
        y[0:3] += r.normal(0.0, s.noise_position, 3) if s.noise_position else 0.0
        y[3:6] += r.normal(0.0, s.noise_velocity, 3) if s.noise_velocity else 0.0
        if s.noise_attitude:
            d = r.normal(0.0, s.noise_attitude, 3)
            angle = float(np.linalg.norm(d))
            axis = d / angle if angle > 0 else d
            dq = np.array([np.cos(angle / 2), *(np.sin(angle / 2) * axis)])
            q = _quat_mul(y[6:10], dq)
            y[6:10] = q / np.linalg.norm(q)
        y[10:13] += r.normal(0.0, s.noise_rate, 3) if s.noise_rate else 0.0
        return y


class ScenarioModels:
    """Builds the plant for a scenario and supplies the matching sensor and actuator hooks (one run each)."""

    def __init__(self, sc: Scenario) -> None:
        self.sc = sc
        self.sensor = Sensor(sc)
        self.plant: MultirotorPlant | None = None
        self._impulse: tuple[list[float], list[float]] | None = None
        self._faulted = False

    @property
    def measure(self) -> Sensor | None:
        return self.sensor if self.sensor.active else None

    def build_plant(self, config: RunConfig) -> MultirotorPlant:
        sc = self.sc
        base = plant_vehicle(config)
        start = (
            *np.asarray(base.initial_marker_position),
            sc.offset_n,
            sc.offset_e,
            sc.offset_d,
        )
        marker = (float(start[0]), float(start[1]), float(start[2]))
        vehicle = replace(base, initial_marker_position=marker)
        payload = None
        if config.has_payload:
            overrides: dict[str, Any] = dict(config.payload_overrides)
            payload = replace(PayloadParams(elements=config.rope_elements), **overrides)
        air = air_velocity_function(
            sc.wind,
            sc.gust_intensity,
            sc.gust_altitude,
            config.n_steps,
            config.step,
            sc.seed,
        )
        self.plant = MultirotorPlant(
            vehicle=vehicle,
            payload=payload,
            step=config.step,
            initial_thrust=None,
            substeps=config.substeps,
            max_rope_strain=config.max_rope_strain,
            air_velocity=air,
        )
        dv = np.array([sc.offset_vn, sc.offset_ve, sc.offset_vd])
        if dv.any():
            rope = payload.rope_mass / 2 if payload is not None else 0.0
            ball = payload.ball_mass + rope if payload is not None else 0.0
            h = config.step * IMPULSE_GAIN
            self._impulse = (
                ((vehicle.mass + rope) * dv / h).tolist(),
                (ball * dv / h).tolist(),
            )
        return self.plant

    def actuate(self, t: float, thrusts: NDArray[np.float64]) -> NDArray[np.float64]:
        sc = self.sc
        if self._impulse is not None and self.plant is not None:
            if t == 0.0:
                self.plant.set_disturbance(*self._impulse)
            else:
                self.plant.set_disturbance()
                self._impulse = None
        if (
            sc.motor_fault_index
            and sc.motor_fault_time > 0.0  # from t = 0: already in the airframe
            and self.plant is not None
            and t >= sc.motor_fault_time - 1e-12
            and not self._faulted
        ):
            eff = list(self.plant.efficiency)
            eff[sc.motor_fault_index - 1] = sc.motor_fault_efficiency
            self.plant.set_efficiency(eff)
            self._faulted = True
        return thrusts
