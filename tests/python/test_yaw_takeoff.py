"""Take-off without a saturating yaw kick (issue 12): the first 0.3 s of all six runs with the real FMU and plant.

With the default smooth yaw reference every motor's *request* stays in the band; with tangent_step (the reference
simulator's rule) the 0.11-rad yaw step at t = 0.015 s drives the requests out of it, which shows the check can fail.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sim.plant.airframe import load_airframe
from sim.report.results import load_runs, thrust_band
from sim.report.summary import summarize
from sim.run.config import (
    ALL_RUNS,
    Condition,
    ControllerName,
    RunConfig,
    YawReferenceName,
)
from sim.run.master import run_mission

THRUST_MIN, THRUST_MAX = thrust_band(load_airframe("x8"))
"""The X8's per-motor thrust band, N."""

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"
TAKE_OFF = 0.3  # s: the tangent_step kick is at 0.015–0.05 s


@pytest.fixture(scope="module")
def fmu() -> Path:
    if not FMU.is_file():
        pytest.fail(f"{FMU} is missing: run `make fmu` first", pytrace=False)
    return FMU


def _requests(
    fmu: Path,
    out: Path,
    condition: Condition,
    controller: ControllerName,
    yaw: YawReferenceName,
) -> np.ndarray:
    cfg = RunConfig(
        condition=condition,
        controller=controller,
        yaw_reference=yaw,
        duration=TAKE_OFF,
    )
    result = run_mission(cfg, fmu_path=fmu, out_dir=out, progress=False)
    assert not result.diverged
    return np.column_stack(
        [result.log.column(f"motor.requested[{i}]") for i in range(1, 9)]
    )


def test_smooth_take_off_keeps_every_request_in_the_band_in_all_six_runs(
    fmu: Path, tmp_path: Path
) -> None:
    for condition, controller in ALL_RUNS:
        req = _requests(fmu, tmp_path, condition, controller, "smooth")
        assert req.shape == (round(TAKE_OFF / 0.005), 8)
        lo, hi = float(req.min()), float(req.max())
        assert THRUST_MIN <= lo and hi <= THRUST_MAX, (
            f"{condition}/{controller}: requests {lo:.3f}–{hi:.3f} N leave [{THRUST_MIN}, {THRUST_MAX}] N"
        )
    # The report says which yaw reference the runs used.
    summary = summarize(load_runs(tmp_path))
    assert {r.yaw_reference for r in summary.runs.values()} == {"smooth"}
    assert (
        "Yaw reference (FMU parameter yaw_reference): smooth in every run"
        in summary.markdown()
    )


def test_tangent_step_take_off_kicks_the_requests_out_of_the_band(
    fmu: Path, tmp_path: Path
) -> None:
    req = _requests(fmu, tmp_path, "nominal", "funnel", "tangent_step")
    bad = np.flatnonzero(((req < THRUST_MIN) | (req > THRUST_MAX)).any(axis=1))
    assert bad.size > 0, "expected the yaw step to saturate the requests"
    assert bad[0] == 3, f"first out-of-band tick {bad[0]}, expected 3 (t = 0.015 s)"
