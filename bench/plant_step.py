"""One 5 ms step of the exudyn plant alone (no FMU), nominal and off-nominal with ropes of several lengths.

The plant is held at hover by a small PD law (``bench.hover``, run outside the timed part), so the Newton
iterations are those of a quiet flight rather than of a fall; the solver starts with the hover thrust.
Each repeat builds a fresh plant, takes ``warmup`` untimed steps (solver initialisation, first Jacobians), then
times ``steps`` steps one by one; the figure is the median over all timed steps of all repeats.

Both ways the master can drive the plant are timed: ``run`` (exudyn owns the loop and calls back before each
step; a step is the time between two callbacks) and ``step`` (one ``plant.step`` call per step).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bench.hover import HoverController
from bench.stats import Summary
from sim.plant.exudyn_plant import MultirotorPlant, PlantState
from sim.plant.vehicle import PayloadParams, VehicleParams

ROPE_ELEMENTS: tuple[int, ...] = (4, 10, 20, 40)
STEP = 0.005


def case_names(elements: Sequence[int] = ROPE_ELEMENTS) -> list[str]:
    return ["nominal", *(f"offnominal_{n}" for n in elements)]


def _plant(rope_elements: int | None) -> tuple[MultirotorPlant, HoverController]:
    vehicle = VehicleParams()
    payload = None if rope_elements is None else PayloadParams(elements=rope_elements)
    carried = 0.0 if payload is None else payload.total_mass
    hover = [(vehicle.mass + carried) * vehicle.gravity / vehicle.n_motors]
    plant = MultirotorPlant(
        vehicle=vehicle,
        payload=payload,
        step=STEP,
        initial_thrust=hover * vehicle.n_motors,
    )
    controller = HoverController(vehicle, carried, float(plant.state().position[2]))
    return plant, controller


def _times_step_loop(rope_elements: int | None, n: int) -> list[float]:
    """µs of each ``plant.step`` call; the hover law runs outside the timed call."""
    plant, hover = _plant(rope_elements)
    pc = time.perf_counter
    out: list[float] = []
    state = plant.state()
    for _ in range(n):
        thrusts = hover(state)
        t0 = pc()
        state = plant.step(thrusts)
        out.append((pc() - t0) * 1e6)
    return out


def _times_run_loop(rope_elements: int | None, n: int) -> list[float]:
    """µs between successive pre-step callbacks, minus the time spent in the callback itself."""
    plant, hover = _plant(rope_elements)
    enter: list[float] = []
    leave: list[float] = []
    pc = time.perf_counter

    def hold(state: PlantState) -> NDArray[np.float64]:
        enter.append(pc())
        thrusts = hover(state)
        leave.append(pc())
        return thrusts

    # n + 1 callbacks bracket n steps.
    plant.run(n + 1, hold)
    return [(b - a) * 1e6 for a, b in zip(leave, enter[1:], strict=False)][:n]


def time_plant(
    rope_elements: int | None,
    steps: int = 300,
    warmup: int = 20,
    repeats: int = 3,
    loop: str = "run",
) -> tuple[Summary, float]:
    """(µs per step over all timed steps, mean µs per step) for one plant configuration and loop."""
    if loop not in ("run", "step"):
        raise ValueError(f"loop must be 'run' or 'step', got {loop!r}")
    timer = _times_run_loop if loop == "run" else _times_step_loop
    per_step: list[float] = []
    for _ in range(repeats):
        per_step += timer(rope_elements, warmup + steps)[warmup:]
    return Summary.of(per_step), math.fsum(per_step) / len(per_step)


@dataclass(frozen=True)
class PlantResult:
    step_us: dict[str, Summary]
    mean_us: dict[str, float]


def plant_step_us(
    elements: Sequence[int] = ROPE_ELEMENTS,
    steps: int = 300,
    warmup: int = 20,
    repeats: int = 3,
    loop: str = "run",
) -> PlantResult:
    step_us: dict[str, Summary] = {}
    mean_us: dict[str, float] = {}
    configs: list[tuple[str, int | None]] = [("nominal", None)]
    configs += [(f"offnominal_{n}", n) for n in elements]
    for name, n in configs:
        step_us[name], mean_us[name] = time_plant(n, steps, warmup, repeats, loop)
    return PlantResult(step_us, mean_us)
