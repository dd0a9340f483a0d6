"""Latency compensation (issue 22; beyond the paper) on the exudyn plant: the campaign's measurement delay
(``delay_steps``, :class:`sim.campaign.hooks.Sensor`) loses the nominal funnel run within seconds, and the FMU's
``latency`` parameter set to the delay, through ``RunConfig.fmu_parameters`` alone, flies it.

A few seconds of the mission each (about 2 s in all): the error bound is reached at 3.58 s with one tick of delay
and at 2.57 s with two.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from sim.campaign.hooks import ScenarioModels
from sim.campaign.scenario import Scenario
from sim.campaign.worker import metrics_row
from sim.plant.airframe import load_airframe
from sim.report.results import thrust_band
from sim.run.master import SimulationDiverged, run_mission

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"
STEP = 0.005


@pytest.fixture(scope="module")
def fmu() -> Path:
    if not FMU.is_file():
        pytest.fail(f"{FMU} is missing: run `make fmu` first", pytrace=False)
    return FMU


def _fly(
    fmu: Path, out: Path, delay_steps: int, latency: float, duration: float
) -> dict[str, float]:
    """The nominal funnel run through ``delay_steps`` of measurement delay; its metrics (SimulationDiverged if the
    master stops it)."""
    sc = Scenario(duration=duration, ball_mass=0.0, delay_steps=delay_steps)
    config = sc.mission_config("funnel")
    if latency:
        config = replace(config, fmu_parameters={"latency": latency})
    models = ScenarioModels(sc)
    result = run_mission(
        config,
        fmu_path=fmu,
        out_dir=out,
        progress=False,
        plant_factory=models.build_plant,
        measure=models.measure,
        actuate=models.actuate,
    )
    row = metrics_row(result.log.as_dict(), thrust_band(load_airframe(sc.airframe)))
    assert row["t_end"] == pytest.approx(duration - STEP)
    return row


@pytest.mark.parametrize(("delay_steps", "duration"), [(1, 4.0), (2, 3.0)])
def test_a_measurement_delay_loses_the_run_and_the_declared_latency_flies_it(
    fmu: Path, tmp_path: Path, delay_steps: int, duration: float
) -> None:
    calm = _fly(fmu, tmp_path / "calm", 0, 0.0, duration)
    try:
        raw = _fly(fmu, tmp_path / "raw", delay_steps, 0.0, duration)
    except SimulationDiverged as lost:
        assert lost.cause == "error_bound" and lost.time < duration
    else:
        # Uncompensated, the limit cycle grows; whether it crosses the master's 50-m bound within the duration
        # is chaotic (one tick: at 3.575 s with the gains' inertia rounded to 7 digits, not within 8 s with the
        # reference's full digits, max ‖e‖ 2.2 m at 4 s): either way it is no flight.
        assert raw["rms_e"] > 10 * calm["rms_e"], (
            f"{delay_steps} ticks uncompensated: RMS ‖e‖ {raw['rms_e']:.4f} m, {calm['rms_e']:.4f} m without delay"
        )
    flown = _fly(
        fmu, tmp_path / "compensated", delay_steps, delay_steps * STEP, duration
    )
    assert flown["c5_violations"] == 0 and flown["min_H"] > 0.0
    assert flown["rms_e"] <= 1.5 * calm["rms_e"], (
        f"{delay_steps} ticks, latency = the delay: RMS ‖e‖ {flown['rms_e']:.4f} m against "
        f"{calm['rms_e']:.4f} m without delay"
    )
