"""Test-only reference for the clamped payload: a rigid ball pinned to the rope end, its axis clamped to the end
tangent by a coordinate constraint with Python constraint and Jacobian functions (the product plant's formulation
before the ball became a generalized mass on the end node, see sim/plant/exudyn_plant.py, "Payload").

Exact rigid-ball physics, but Python inside exudyn's Newton loop (≈ 8 calls a step, and exudyn's allocation warning),
which is why it lives here and not in the product.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from sim.plant.exudyn_plant import MultirotorPlant
from sim.plant.vehicle import PayloadParams


def _ball_axes(q: Sequence[float]) -> tuple[list[float], list[float]]:
    """e_x, e_y: the first two columns of the ball's rotation matrix, from its Euler parameters q[3:7]."""
    e0, e1, e2, e3 = q[3:7]
    ex = [
        e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3,
        2.0 * (e1 * e2 + e0 * e3),
        2.0 * (e1 * e3 - e0 * e2),
    ]
    ey = [
        2.0 * (e1 * e2 - e0 * e3),
        e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3,
        2.0 * (e2 * e3 + e0 * e1),
    ]
    return ex, ey


def _clamp_constraint(
    mbs: exu.MainSystem,
    t: float,
    itemNumber: int,
    q: Sequence[float],
    q_t: Sequence[float],
    velocityLevel: bool,
) -> list[float]:
    """Rope end tangent ∥ ball z axis: g = [e_x·s, e_y·s] = 0.

    q = ball (position, Euler parameters e0..e3) then end node (position, slope s), absolute values (see
    `_ball_axes`).
    """
    ex, ey = _ball_axes(q)
    s = q[10:13]
    return [
        ex[0] * s[0] + ex[1] * s[1] + ex[2] * s[2],
        ey[0] * s[0] + ey[1] * s[1] + ey[2] * s[2],
    ]


def _clamp_jacobian(
    mbs: exu.MainSystem,
    t: float,
    itemNumber: int,
    q: Sequence[float],
    q_t: Sequence[float],
    velocityLevel: bool,
) -> list[list[float]]:
    """Analytic 2 × 13 derivative of `_clamp_constraint` (exudyn needs it also for the reaction forces)."""
    e0, e1, e2, e3 = q[3:7]
    s0, s1, s2 = q[10:13]
    a = 2.0 * (e0 * s0 + e3 * s1 - e2 * s2)
    b = 2.0 * (e1 * s0 + e2 * s1 + e3 * s2)
    c = 2.0 * (-e2 * s0 + e1 * s1 - e0 * s2)
    d = 2.0 * (-e3 * s0 + e0 * s1 + e1 * s2)
    ex, ey = _ball_axes(q)
    return [
        [0.0, 0.0, 0.0, a, b, c, d, 0.0, 0.0, 0.0, *ex],
        [0.0, 0.0, 0.0, d, -c, b, -a, 0.0, 0.0, 0.0, *ey],
    ]


def rigid_ball_clamped_plant(payload: PayloadParams, **kwargs: Any) -> MultirotorPlant:
    """MultirotorPlant with `payload` as a rigid ball: pinned (the product's `clamped=False`) plus the Python clamp."""
    plant = MultirotorPlant(payload=replace(payload, clamped=False), **kwargs)
    mbs = plant._mbs
    mq_ball = mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=plant._ball_node))
    mq_end = mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=plant._rope_nodes[-1]))
    mbs.AddObject(
        eii.ObjectConnectorCoordinateVector(
            markerNumbers=[mq_ball, mq_end],
            scalingMarker0=np.zeros((2, 7)),
            scalingMarker1=np.zeros((2, 6)),
            # exudyn 1.13.6's stubs type user functions as its own callback classes; it calls plain functions
            constraintUserFunction=_clamp_constraint,  # type: ignore[arg-type]
            jacobianUserFunction=_clamp_jacobian,  # type: ignore[arg-type]
        )
    )
    mbs.Assemble()
    return plant
