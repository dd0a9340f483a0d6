"""The product's clamped ball (rope end node + auxiliary unit tangent, exudyn-only equations) against the exact rigid
ball clamped by a Python constraint (tests/python/clamp_reference.py).

Both have the same equations of motion (sim/plant/exudyn_plant.py, "Payload": the rigid ball's spin about the rope axis
stays
zero, which the product leaves out); what differs is Newton's stopping point (relative tolerance 1e-7 against 1e-8)
and round-off. The bound 1e-7 m is the issue's 1e-6 m with a margin of 10 (measured: ≤ 2e-8 m); the linear
"ball on r + R·s" formulation considered first misses it by 90× (9e-6 m in the swing below).
"""

from __future__ import annotations

import math

import exudyn as exu
import numpy as np
from clamp_reference import rigid_ball_clamped_plant

from sim.plant.exudyn_plant import MultirotorPlant, PlantState
from sim.plant.vehicle import PayloadParams, VehicleParams

G = 9.80665
VEHICLE = VehicleParams()
OV = exu.OutputVariableType
POSITION_BOUND = 1e-7
"""m (module docstring)."""
TENSION_BOUND = 1e-4
"""N, 2e-5 of the rope's load (measured: ≤ 1.2e-6 N)."""


def _fly(plant: MultirotorPlant, thrusts: np.ndarray, n: int) -> list[PlantState]:
    """A 1 N lateral push on the ball for 4 steps, then n − 4 more steps at `thrusts`."""
    plant.set_disturbance(ball_force=(0.0, 1.0, 0.0))
    states = [plant.state()]
    for k in range(n):
        if k == 4:
            plant.set_disturbance()
        states.append(plant.step(thrusts))
    return states


def _worst(new: list[PlantState], ref: list[PlantState]) -> tuple[float, float, float]:
    """max |Δ UAV position|, |Δ ball position|, |Δ rope tension| over the two runs."""
    uav = ball = tension = 0.0
    for a, b in zip(new, ref, strict=True):
        assert a.ball_position is not None and b.ball_position is not None
        assert a.rope_tension is not None and b.rope_tension is not None
        uav = max(uav, float(np.abs(a.position - b.position).max()))
        ball = max(ball, float(np.abs(a.ball_position - b.ball_position).max()))
        tension = max(tension, abs(a.rope_tension - b.rope_tension))
    return uav, ball, tension


def test_clamped_ball_swings_like_the_rigid_ball() -> None:
    payload = PayloadParams()
    hover = np.full(8, VEHICLE.mass * G / 8.0)
    new = _fly(MultirotorPlant(payload=payload, hold_uav=True), hover, 300)
    ref = _fly(rigid_ball_clamped_plant(payload, hold_uav=True), hover, 300)
    y0 = ref[0].ball_position[1]  # type: ignore[index]  # with a payload
    swing = max(abs(s.ball_position[1] - y0) for s in ref)  # type: ignore[index]  # with a payload
    assert (
        0.002 < swing < 0.02
    )  # it really swings (a 1.5-s run of the 1.32-Hz pendulum)
    _, ball, tension = _worst(new, ref)
    assert ball < POSITION_BOUND
    assert tension < TENSION_BOUND


def test_free_flight_with_the_clamped_ball_follows_the_rigid_ball() -> None:
    # Uneven thrust rolls and yaws the free vehicle and swings the ball; the push adds the ball's disturbance load.
    payload = PayloadParams()
    thrusts = np.full(8, (VEHICLE.mass + payload.total_mass) * G / 8.0)
    thrusts[[0, 1, 4, 5]] += 0.15
    thrusts[[1, 3]] += 0.1
    new_plant, ref_plant = (
        MultirotorPlant(payload=payload),
        rigid_ball_clamped_plant(payload),
    )
    new, ref = _fly(new_plant, thrusts, 200), _fly(ref_plant, thrusts, 200)
    assert np.abs(ref[-1].omega).max() > 0.05  # it really rotates
    uav, ball, tension = _worst(new, ref)
    assert uav < POSITION_BOUND
    assert ball < POSITION_BOUND
    assert tension < TENSION_BOUND
    # What lets the product drop the ball's spin: the rigid ball does not spin about its (rope) axis (zero in
    # exact arithmetic; 2e-6 of the swing rate here, from Newton's tolerance).
    mbs = ref_plant._mbs
    axis = np.asarray(
        mbs.GetNodeOutput(ref_plant._ball_node, OV.RotationMatrix)
    ).reshape(3, 3)[:, 2]
    spin = float(mbs.GetNodeOutput(ref_plant._ball_node, OV.AngularVelocity) @ axis)
    swing_rate = float(
        np.linalg.norm(mbs.GetNodeOutput(ref_plant._ball_node, OV.AngularVelocity))
    )
    assert swing_rate > 0.1 and abs(spin) < 1e-5 * swing_rate


def test_the_product_ball_sits_on_the_unit_end_tangent() -> None:
    payload = PayloadParams(elements=4)
    plant = MultirotorPlant(payload=payload)
    thrusts = np.full(8, (VEHICLE.mass + payload.total_mass) * G / 8.0)
    thrusts[[0, 1, 4, 5]] += 0.15
    plant.run(120, lambda s: thrusts)
    mbs = plant._mbs
    q = mbs.GetNodeOutput(plant._rope_nodes[-1], OV.Coordinates)
    r, s = (
        mbs.GetNodeOutput(plant._rope_nodes[-1], OV.Position),
        q[3:] + np.array([0.0, 0.0, 1.0]),
    )
    arm = plant.state().ball_position - r  # type: ignore[operator]  # with a payload
    assert abs(float(np.linalg.norm(arm)) - payload.ball_radius) < 1e-12
    assert float(np.linalg.norm(np.cross(arm, s))) < 1e-12 * float(np.linalg.norm(s))
    assert float(arm @ s) > 0.0  # below the rope end, not above it
    assert (
        abs(float(np.linalg.norm(s)) - 1.0) > 1e-6
    )  # the slope is not unit: the normalisation is real


def _end_tangent_to_ball_axis(plant: MultirotorPlant) -> float:
    """rad between the rope's end tangent and the rigid ball's body z axis, after a tilting flight."""
    assert plant.payload is not None
    thrusts = np.full(8, (VEHICLE.mass + plant.payload.total_mass) * G / 8.0)
    thrusts[[0, 1, 4, 5]] += 0.15
    plant.run(120, lambda s: thrusts)
    mbs = plant._mbs
    slope = np.asarray(mbs.GetNodeOutput(plant._rope_nodes[-1], OV.Coordinates)[3:])
    slope = slope + np.array([0.0, 0.0, 1.0])
    axis = np.asarray(mbs.GetNodeOutput(plant._ball_node, OV.RotationMatrix)).reshape(
        3, 3
    )[:, 2]
    return math.atan2(float(np.linalg.norm(np.cross(slope, axis))), float(slope @ axis))


def test_the_reference_keeps_the_rope_end_along_its_ball_axis_and_the_pinned_ball_does_not() -> (
    None
):
    payload = PayloadParams(elements=4)
    assert _end_tangent_to_ball_axis(rigid_ball_clamped_plant(payload)) < 1e-6
    pinned = MultirotorPlant(payload=PayloadParams(elements=4, clamped=False))
    assert _end_tangent_to_ball_axis(pinned) > 1e-4
