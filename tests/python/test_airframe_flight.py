"""Each airframe in closed loop (its controller FMU + the exudyn plant built from its file): it hovers, and it flies
the first 2 s of the mission; a failed motor in the plant changes the flight while the controller is told nothing.

A few seconds of simulated time per case (the X8 alone flies at ≈ 20× real time).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sim.run.config import RunConfig
from sim.run.master import RunResult, default_fmu, run_mission

REPO = Path(__file__).resolve().parents[2]
AIRFRAMES = ("x8", "quad")


def _fmu(airframe: str) -> Path:
    path = REPO / default_fmu(airframe)
    if not path.is_file():
        pytest.fail(
            f"{path} is missing: build it with `make fmu"
            + ("" if airframe == "x8" else f" AIRFRAME={airframe}")
            + "`",
            pytrace=False,
        )
    return path


def _fly(tmp_path: Path, config: RunConfig) -> RunResult:
    return run_mission(
        config, fmu_path=_fmu(config.airframe), out_dir=tmp_path, progress=False
    )


def _col(result: RunResult, name: str) -> np.ndarray:
    return np.asarray(result.log.as_dict()[name])


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_it_hovers(tmp_path: Path, airframe: str) -> None:
    """External reference held at the NED origin (a few cm from the start): it settles there and stays."""
    config = RunConfig(
        condition="nominal",
        controller="funnel",
        airframe=airframe,
        duration=2.0,
        fmu_parameters={"reference": "external"},
    )
    r = _fly(tmp_path, config)
    assert not r.diverged
    t = _col(r, "time")
    late = t >= 1.5
    pos = np.column_stack([_col(r, f"plant.pos.{a}") for a in "xyz"])[late]
    vel = np.column_stack([_col(r, f"plant.vel.{a}") for a in "xyz"])[late]
    assert np.linalg.norm(pos, axis=1).max() < 0.03, pos[-1]
    assert np.linalg.norm(vel, axis=1).max() < 0.1, vel[-1]
    n = r.record.config.get("airframe")
    assert n == airframe
    thrust = [c for c in r.log.as_dict() if c.startswith("motor.thrust[")]
    assert len(thrust) == {"x8": 8, "quad": 4}[airframe]


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_it_flies_two_seconds_of_the_mission(tmp_path: Path, airframe: str) -> None:
    config = RunConfig(
        condition="nominal", controller="funnel", airframe=airframe, duration=2.0
    )
    r = _fly(tmp_path, config)
    assert not r.diverged
    err = _col(r, "error.norm")
    user = _col(r, "error.user_norm")
    z = _col(r, "plant.pos.z")
    # the mission climbs first: it left the start by more than a metre, tracking within a few decimetres
    assert z[-1] < z[0] - 1.0, (z[0], z[-1])
    assert err.max() < 0.5 and user[-1] < 0.3, (err.max(), user[-1])


def test_a_failed_motor_changes_the_flight_and_the_controller_is_not_told(
    tmp_path: Path,
) -> None:
    base = RunConfig(
        condition="nominal", controller="funnel", airframe="x8", duration=1.0
    )
    failed = RunConfig(
        condition="nominal",
        controller="funnel",
        airframe="x8",
        duration=1.0,
        airframe_overrides={"motors[0].efficiency": 0.0},
    )
    a = _fly(tmp_path / "a", base)
    b = _fly(tmp_path / "b", failed)
    # nothing reaches the FMU but the measured state: same parameters, same gains, same first command
    assert a.record.fmu is not None and b.record.fmu is not None
    assert a.record.fmu.parameters == b.record.fmu.parameters
    assert a.record.fmu.gains == b.record.fmu.gains
    assert a.record.initial_thrust == b.record.initial_thrust
    # the plant flew without motor 1: the state departs from the healthy flight
    pa = np.column_stack([_col(a, f"plant.pos.{c}") for c in "xyz"])
    pb = np.column_stack([_col(b, f"plant.pos.{c}") for c in "xyz"])
    np.testing.assert_array_equal(pa[0], pb[0])
    assert np.abs(pa - pb).max() > 1e-3
    assert b.record.plant["vehicle"]["efficiency"][0] == 0.0  # type: ignore[index]  # plant metadata is JSON
