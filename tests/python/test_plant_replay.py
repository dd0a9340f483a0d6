"""The bare-plant replay of `make bench` flies the mission's own flight, so its wall time is a fair floor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bench.missions import config_of, default_plant_loop
from bench.plant_replay import recorded_thrusts, replay
from bench.targets import evaluate
from sim.plant.exudyn_plant import PlantState
from sim.run.master import run_mission

FMU = Path(__file__).resolve().parents[2] / "build" / "FunnelMRAC.fmu"
POSITION = ("plant.pos.x", "plant.pos.y", "plant.pos.z")


@pytest.mark.parametrize("loop", ["run", "step"])
def test_replaying_the_recorded_thrusts_flies_the_missions_flight(
    tmp_path: Path, loop: str
) -> None:
    config = config_of("offnominal/funnel", duration=0.25)
    result = run_mission(config, fmu_path=FMU, out_dir=tmp_path, progress=False)
    assert not result.diverged
    csv_path = tmp_path / config.condition / f"{config.controller}.csv"
    thrusts = recorded_thrusts(csv_path)
    assert thrusts.shape == (config.n_steps, 8)
    header = csv_path.read_text().splitlines()[0].split(",")
    flown = np.loadtxt(
        csv_path,
        delimiter=",",
        skiprows=1,
        usecols=[header.index(c) for c in POSITION],
    )
    seen: list[np.ndarray] = []

    def keep(state: PlantState) -> None:
        seen.append(state.position.copy())

    timing = replay(config, thrusts, loop, on_state=keep)
    assert timing.wall_s > 0.0 and timing.cpu_s > 0.0
    # The CSV holds the thrusts to 10 significant digits: the replay may differ by that, not by a flight.
    deviation = np.abs(np.array(seen) - flown).max()
    assert deviation < 1e-6, (
        f"{loop} loop: replay left the mission's path by {deviation:.3g} m"
    )


def test_a_csv_without_the_thrusts_is_refused_by_name(tmp_path: Path) -> None:
    bad = tmp_path / "run.csv"
    bad.write_text("time,plant.pos.x\n0,0\n")
    with pytest.raises(KeyError, match=r"motor\.thrust\[1\]"):
        recorded_thrusts(bad)


def test_mission_over_bare_plant_target() -> None:
    def verdict(ratio: float) -> str:
        checks = {
            c.name: c.verdict for c in evaluate({"mission_over_bare_plant": ratio})
        }
        return checks["mission ÷ bare plant (offnominal/funnel)"]

    assert verdict(1.2) == "PASS"
    assert verdict(1.3) == "MISS"
    assert default_plant_loop() in ("run", "step")
