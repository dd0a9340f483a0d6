"""Wind = mean air velocity + Dryden gusts (MIL-F-8785C / MIL-HDBK-1797 low-altitude form), seeded.

Why Dryden: it is the standard's rational-spectrum turbulence model, so it is a few lines of linear filters, where
von Kármán needs irrational-spectrum approximations; no maintained Python package provides it (the usual
implementations live in Simulink/JSBSim), so the filters are written here on scipy's discretisation.

Low altitude (h < 1000 ft), h in ft, clamped to ≥ 10 ft as the handbook prescribes:
L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2, σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4, and

    H_u(s) = σ_u √(2 L_u / (π V)) / (1 + (L_u/V) s)
    H_v(s) = σ_v √(L_v / (π V)) (1 + √3 (L_v/V) s) / (1 + (L_v/V) s)²     (H_w likewise with L_w, σ_w)

driven by white noise of two-sided PSD π (then the output variance is σ², checked by a test); sampled at the
communication step with zero-order hold, input variance π/h. The turbulence is frozen in the air mass and swept past
the vehicle at V; for a multirotor that hovers V is the mean wind speed, floored at 1 m/s so that a calm-air gust
still varies in time. u lies along the mean wind (north in calm air), v horizontal across it, w along NED down.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy import signal

FT = 0.3048
MIN_SWEEP_SPEED = 1.0
"""m/s; the V of the frozen-turbulence hypothesis for a vehicle in (near) calm air."""


def dryden_gusts(
    n: int, dt: float, sigma_uv: float, altitude: float, speed: float, seed: int
) -> NDArray[np.float64]:
    """(n, 3) gust velocities (u, v, w) in m/s at t = k·dt, k = 0..n−1."""
    out = np.zeros((n, 3))
    if sigma_uv <= 0.0 or n == 0:
        return out
    h_ft = max(altitude / FT, 10.0)
    denom = 0.177 + 0.000823 * h_ft
    lu = lv = h_ft / denom**1.2 * FT
    lw = h_ft * FT
    sigma_w = sigma_uv * denom**0.4
    v = max(speed, MIN_SWEEP_SPEED)
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((n, 3)) * math.sqrt(math.pi / dt)
    filters = (
        _first_order(sigma_uv, lu, v),
        _second_order(sigma_uv, lv, v),
        _second_order(sigma_w, lw, v),
    )
    for axis, (num, den) in enumerate(filters):
        b, a, _ = signal.cont2discrete((num, den), dt, method="zoh")
        out[:, axis] = signal.lfilter(np.ravel(b), a, noise[:, axis])
    return out


def _first_order(
    sigma: float, length: float, v: float
) -> tuple[list[float], list[float]]:
    tau = length / v
    return [sigma * math.sqrt(2.0 * length / (math.pi * v))], [tau, 1.0]


def _second_order(
    sigma: float, length: float, v: float
) -> tuple[list[float], list[float]]:
    tau = length / v
    k = sigma * math.sqrt(length / (math.pi * v))
    return [k * math.sqrt(3.0) * tau, k], [tau * tau, 2.0 * tau, 1.0]


def air_velocity_function(
    mean: tuple[float, float, float],
    sigma_uv: float,
    altitude: float,
    n: int,
    dt: float,
    seed: int,
) -> Callable[[float], NDArray[np.float64]] | None:
    """t → NED air velocity (m/s), held per step; None in still air (the plant then skips the term)."""
    w0 = np.asarray(mean, dtype=float)
    if sigma_uv <= 0.0 and not w0.any():
        return None
    horizontal = math.hypot(w0[0], w0[1])
    gust = dryden_gusts(n + 1, dt, sigma_uv, altitude, float(np.linalg.norm(w0)), seed)
    # gust frame (along the mean wind, across it, down) → NED
    c, s = (w0[0] / horizontal, w0[1] / horizontal) if horizontal > 0 else (1.0, 0.0)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    ned: NDArray[np.float64] = np.asarray(w0 + gust @ rot.T, dtype=float)

    def air(t: float) -> NDArray[np.float64]:
        k = min(max(round(t / dt), 0), n)
        row: NDArray[np.float64] = ned[k]
        return row

    return air
