"""The product's clamped ball (a generalized mass on the rope end node, c = r + R·s) against the exact rigid ball
clamped by a Python constraint (tests/python/clamp_reference.py).

The bound, from sim/plant.py ("Payload"): the two differ by where the ball sits, c_new − c_exact = R (|s| − 1) ŝ,
with |s| − 1 the end slope's stretch, which the linear coupling loads with R·m g (≈ 3.3e-4 instead of the rope's
strain 1.7e-5), and by the lever arm it changes, a relative O(R (|s| − 1) / (L + R)) change of the swing, whose
phase error grows with the swing's amplitude A, frequency ω and duration t. So
|Δc| ≤ R δ + A ω t R δ / (L + R), δ = max (|s| − 1) of the new model over the run.
"""

from __future__ import annotations

import math

import exudyn as exu
import numpy as np
from clamp_reference import rigid_ball_clamped_plant

from sim.plant import PlantState, X8Plant
from sim.vehicle import PayloadParams, VehicleParams

G = 9.80665
VEHICLE = VehicleParams()
OV = exu.OutputVariableType


def _end_stretch(plant: X8Plant) -> float:
    q = plant._mbs.GetNodeOutput(plant._rope_nodes[-1], OV.Coordinates)
    return float(np.linalg.norm(q[3:] + np.array([0.0, 0.0, 1.0]))) - 1.0


def _swing(plant: X8Plant, n: int) -> tuple[list[PlantState], float]:
    """A 1 N lateral push on the ball for 4 steps, then a free swing, UAV held; the states and max end stretch."""
    hover = np.full(8, VEHICLE.mass * G / 8.0)
    plant.set_disturbance(ball_force=(0.0, 1.0, 0.0))
    states, stretch = [plant.state()], 0.0
    for k in range(n):
        if k == 4:
            plant.set_disturbance()
        states.append(plant.step(hover))
        stretch = max(stretch, _end_stretch(plant))
    return states, stretch


def test_clamped_ball_swings_like_the_rigid_ball_within_the_derived_bound() -> None:
    payload, n = PayloadParams(), 300
    new, delta = _swing(X8Plant(payload=payload, hold_uav=True), n)
    ref, _ = _swing(rigid_ball_clamped_plant(payload, hold_uav=True), n)
    assert ref[0].ball_position is not None
    y0 = ref[0].ball_position[1]
    amplitude = max(abs(s.ball_position[1] - y0) for s in ref)  # type: ignore[index]
    assert (
        0.002 < amplitude < 0.02
    )  # a real swing, small enough for the linear argument
    r, length = payload.ball_radius, payload.length
    omega = 2.0 * math.pi * 1.32  # the compound pendulum (§11)
    bound = r * delta + amplitude * omega * (n * 0.005) * r * delta / (length + r)
    diff = max(
        float(np.abs(a.ball_position - b.ball_position).max())  # type: ignore[operator]
        for a, b in zip(new, ref, strict=True)
    )
    assert diff <= bound, f"ball differs by {diff:.3g} m, bound {bound:.3g} m"
    assert (
        diff > 0.5 * r * delta
    )  # the offset really is the end-slope stretch (not a test that cannot fail)
    weight = payload.total_mass * G
    tension = max(
        abs(a.rope_tension - b.rope_tension)  # type: ignore[operator]
        for a, b in zip(new, ref, strict=True)
    )
    assert tension < 1e-3 * weight


def test_free_flight_with_the_clamped_ball_follows_the_rigid_ball() -> None:
    # Uneven thrust rolls and yaws the vehicle and swings the ball; the UAV is free.
    payload = PayloadParams()
    thrusts = np.full(8, (VEHICLE.mass + payload.total_mass) * G / 8.0)
    thrusts[[0, 1, 4, 5]] += 0.15
    thrusts[[1, 3]] += 0.1
    runs = []
    for plant in (X8Plant(payload=payload), rigid_ball_clamped_plant(payload)):
        states = [plant.step(thrusts) for _ in range(120)]
        runs.append((states, _end_stretch(plant)))
    (new, delta), (ref, _) = runs
    assert np.abs(ref[-1].omega).max() > 0.05  # it really rotates
    r = payload.ball_radius
    ball = max(
        float(np.abs(a.ball_position - b.ball_position).max())
        for a, b in zip(new, ref, strict=True)
    )  # type: ignore[operator]
    uav = max(
        float(np.abs(a.com_position - b.com_position).max())
        for a, b in zip(new, ref, strict=True)
    )

    assert ball <= 2.0 * r * delta
    # External forces are the same, so the system's centre of mass moves the same: the UAV recoils by the mass ratio.
    assert uav <= payload.ball_mass / VEHICLE.mass * 2.0 * r * delta


def _end_tangent_to_ball_axis(plant: X8Plant) -> float:
    """rad between the rope's end tangent and the rigid ball's body z axis, after a tilting flight."""
    thrusts = np.full(8, (VEHICLE.mass + plant.payload.total_mass) * G / 8.0)  # type: ignore[union-attr]
    thrusts[[0, 1, 4, 5]] += 0.15
    plant.run(120, lambda s: thrusts)
    mbs = plant._mbs
    slope = mbs.GetNodeOutput(plant._rope_nodes[-1], OV.Coordinates)[3:]
    slope = slope + np.array([0.0, 0.0, 1.0])
    axis = mbs.GetNodeOutput(plant._ball_node, OV.RotationMatrix).reshape(3, 3)[:, 2]
    return math.atan2(float(np.linalg.norm(np.cross(slope, axis))), float(slope @ axis))


def test_the_reference_keeps_the_rope_end_along_its_ball_axis_and_the_pinned_ball_does_not() -> (
    None
):
    payload = PayloadParams(elements=4)
    assert _end_tangent_to_ball_axis(rigid_ball_clamped_plant(payload)) < 1e-6
    pinned = X8Plant(payload=PayloadParams(elements=4, clamped=False))
    assert _end_tangent_to_ball_axis(pinned) > 1e-4
