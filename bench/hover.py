"""A small hover controller that keeps the plant flying level while the plant alone is timed.

Open-loop hover thrust is not enough: the rope hangs from a point that is not under the centre of mass, so the
vehicle pitches up and the solver fails after ≈ 0.8 s. This PD law (altitude, attitude, rates) with a
pseudo-inverse allocation holds it level; it is deliberately simple and is never part of a timed figure.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sim.plant.exudyn_plant import PlantState
from sim.plant.vehicle import VehicleParams

# Attitude loop at ≈ 15 rad/s with ζ ≈ 0.7 on the X8 inertia (≈ 0.022 kg m²); altitude at ≈ 4 rad/s.
ATTITUDE_KP = 5.0
ATTITUDE_KD = 0.46
ALTITUDE_KP = 16.0
ALTITUDE_KD = 5.6


class HoverController:
    """Thrusts (N, 8 motors) that hold the initial altitude, level attitude and yaw 0."""

    def __init__(
        self, vehicle: VehicleParams, carried_mass: float, z_hold: float
    ) -> None:
        xy = np.asarray(vehicle.motor_positions, dtype=float)
        spin = np.asarray(vehicle.spin, dtype=float)
        # Same wrench map as the plant: F_z = -ΣT, M = [-y; x; -spin·c] T.
        allocation = np.vstack(
            [np.ones(len(spin)), -xy[:, 1], xy[:, 0], -spin * vehicle.reaction_arm]
        )
        self._pinv = np.linalg.pinv(allocation)
        self._mass = vehicle.mass + carried_mass
        self._g = vehicle.gravity
        self._z_hold = z_hold

    def __call__(self, state: PlantState) -> NDArray[np.float64]:
        w, x, y, z = state.quaternion
        sign = 1.0 if w >= 0.0 else -1.0
        attitude_error = 2.0 * sign * np.array([x, y, z])
        moment = -ATTITUDE_KP * attitude_error - ATTITUDE_KD * np.asarray(state.omega)
        dz = float(state.position[2]) - self._z_hold
        vz = float(state.velocity[2])
        thrust = self._mass * (self._g + ALTITUDE_KP * dz + ALTITUDE_KD * vz)
        wrench = np.array([thrust, *moment])
        thrusts: NDArray[np.float64] = np.clip(self._pinv @ wrench, 0.0, None)
        return thrusts
