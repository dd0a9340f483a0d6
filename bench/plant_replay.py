"""The limit of a mission: the same off-nominal plant alone, replaying the thrusts the funnel mission recorded.

A mission's wall time is the plant's plus everything around it (FMU, fmpy, logging, the CSV write, setup). Flying
the plant alone with the same step, rope, substeps and plant loop, fed the motor thrusts the mission's controller
output tick by tick (read back from the mission's CSV), gives the floor that master-side work can at best reach:
``mission_over_bare_plant`` = mission wall ÷ replay wall. Each replay follows its mission directly, in the same
process, so the two share the machine's conditions; the figure is the median of the per-pair ratios.

Only the plant's public API is used (``sim.run.master.build_plant``, ``MultirotorPlant.run``/``step``), so this works
with any
plant implementation behind it. The replay's wall time includes building the plant, as the mission's includes it.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
from numpy.typing import NDArray

from bench.stats import Summary
from sim.plant.exudyn_plant import PlantState
from sim.run.config import RunConfig
from sim.run.master import build_plant

REPLAYED_RUN = "offnominal/funnel"
THRUST_COLUMNS: tuple[str, ...] = tuple(f"motor.thrust[{i}]" for i in range(1, 9))


def recorded_thrusts(csv_path: Path) -> NDArray[np.float64]:
    """The (ticks, 8) motor thrusts a mission's controller output, from the CSV ``run_mission`` wrote."""
    with csv_path.open(newline="") as f:
        header = next(csv.reader(f))
    missing = [c for c in THRUST_COLUMNS if c not in header]
    if missing:
        raise KeyError(
            f"{csv_path}: no column {missing[0]!r}; the replay needs the 8 motor thrusts"
        )
    cols = [header.index(c) for c in THRUST_COLUMNS]
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1, usecols=cols, ndmin=2)
    if not np.isfinite(data).all():
        raise ValueError(f"{csv_path}: non-finite recorded thrusts")
    return data


@dataclass(frozen=True)
class Timing:
    wall_s: float
    cpu_s: float
    """Process CPU time: less moved by other processes on the core than wall time (informative)."""


def replay(
    config: RunConfig,
    thrusts: NDArray[np.float64],
    plant_loop: str,
    on_state: Callable[[PlantState], None] | None = None,
) -> Timing:
    """Time to build the plant of ``config`` and fly it through ``thrusts`` with ``plant_loop``.

    on_state: sees the state at the start of each step (as the mission's controller did); for tests, not timing.
    """
    # ndarray rows, as the master passes them (the plant converts sequences itself; the cast only types them).
    rows = [cast(Sequence[float], row) for row in thrusts]
    see = on_state or (lambda _: None)
    t0, c0 = time.perf_counter(), time.process_time()
    plant = build_plant(config)
    if plant_loop == "run":
        k = [0]

        def hold(state: PlantState) -> Sequence[float]:
            see(state)
            thrust = rows[k[0]]
            k[0] += 1
            return thrust

        plant.run(len(rows), hold)
    elif plant_loop == "step":
        state = plant.state()
        for thrust in rows:
            see(state)
            state = plant.step(thrust)
    else:
        raise ValueError(f"plant_loop must be 'run' or 'step', got {plant_loop!r}")
    return Timing(time.perf_counter() - t0, time.process_time() - c0)


@dataclass
class ReplayFigures:
    run_id: str
    plant_loop: str
    simulated_s: float = 0.0
    mission: list[Timing] = field(default_factory=list)
    bare: list[Timing] = field(default_factory=list)

    def add(self, mission: Timing, bare: Timing, simulated: float) -> None:
        self.mission.append(mission)
        self.bare.append(bare)
        self.simulated_s = simulated

    @property
    def ratios(self) -> list[float]:
        """Mission wall ÷ replay wall, per pair."""
        return [
            m.wall_s / b.wall_s for m, b in zip(self.mission, self.bare, strict=True)
        ]

    @property
    def cpu_ratios(self) -> list[float]:
        return [m.cpu_s / b.cpu_s for m, b in zip(self.mission, self.bare, strict=True)]

    def as_dict(self) -> dict[str, object]:
        if not self.bare:
            return {"run_id": self.run_id, "repetitions": 0}
        walls = [b.wall_s for b in self.bare]
        return {
            "run_id": self.run_id,
            "plant_loop": self.plant_loop,
            "simulated_s": self.simulated_s,
            "wall_s": Summary.of(walls).as_dict(),
            "rtf": Summary.of(self.simulated_s / w for w in walls).as_dict(),
            "cpu_s": Summary.of(b.cpu_s for b in self.bare).as_dict(),
            "mission_wall_s": Summary.of(m.wall_s for m in self.mission).as_dict(),
            "mission_over_bare_plant": Summary.of(self.ratios).as_dict(),
            # The same ratio on process CPU time: informative, for a machine too loaded for wall times.
            "mission_over_bare_plant_cpu": Summary.of(self.cpu_ratios).as_dict(),
            "repetitions": len(self.bare),
        }
