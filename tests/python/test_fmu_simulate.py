"""Whole runs through fmpy: simulate_fmu on the DefaultExperiment and the three controllers, the fmpy CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmu_harness import (
    MOTOR_COMMAND,
    MOTOR_THRUST,
    SLOWDOWN,
    STEP_SIZE,
    STOP_TIME,
    THRUST_MAX,
    THRUST_MIN,
    FmuInfo,
)


def _simulate(fmu_path: Path, **start_values: float) -> np.ndarray:
    return simulate_fmu(
        str(fmu_path), output_interval=STEP_SIZE, start_values=start_values
    )


def _assert_whole_run(result: np.ndarray, what: str) -> None:
    time = result["time"]
    assert time[0] == 0.0 and abs(time[-1] - STOP_TIME) < 1e-9, (
        f"{what}: ran {time[0]}…{time[-1]} s"
    )
    assert len(time) == round(STOP_TIME / STEP_SIZE) + 1, (
        f"{what}: {len(time)} samples, expected one per 5 ms"
    )
    bad = [name for name in result.dtype.names if not np.isfinite(result[name]).all()]
    assert not bad, f"{what}: non-finite outputs {bad}"
    thrust = np.column_stack([result[n] for n in MOTOR_THRUST])
    assert thrust.min() >= THRUST_MIN - 1e-12 and thrust.max() <= THRUST_MAX + 1e-12, (
        f"{what}: motor.thrust leaves [{THRUST_MIN}, {THRUST_MAX}] N: {thrust.min()}…{thrust.max()}"
    )
    command = np.column_stack([result[n] for n in MOTOR_COMMAND])
    assert command.min() >= 0.0 and command.max() <= 1.0, (
        f"{what}: motor.command leaves [0, 1]"
    )
    # H = η_max − η² − eᵀMe = diameter − weighted error, output by output.
    gap = result["funnel.H"] - (
        result["funnel.diameter"] - result["funnel.weighted_error"]
    )
    assert np.abs(gap).max() < 1e-12, (
        f"{what}: funnel.H ≠ funnel.diameter − funnel.weighted_error"
    )


def test_simulate_fmu_runs_the_default_experiment(
    fmu_path: Path, fmu_info: FmuInfo
) -> None:
    result = _simulate(fmu_path)
    _assert_whole_run(result, "funnel")
    # The mission is the lemniscate: the user trajectory really moves (≈ 1 m), and ends in the hover at 1 m up.
    travel = np.hypot(result["user.pos.x"], result["user.pos.y"]).max()
    assert travel > 0.5, (
        f"the mission's user trajectory never left the origin (max horizontal {travel} m)"
    )
    assert abs(result["user.pos.z"][-1] - (-1.0)) < 1e-6, (
        f"user.pos.z at 21.5 s is {result['user.pos.z'][-1]}"
    )
    # η stays in [√δ1, √(η_max − δ3)], so the diameter η_max − η² stays in [δ3, η_max − δ1] (the defaults).
    eta_max, delta1, delta3 = (
        float(fmu_info.var(f"funnel.{n}").start)
        for n in ("eta_max", "delta1", "delta3")
    )
    eta = result["funnel.eta"]
    assert (
        eta.min() >= np.sqrt(delta1) - 1e-12
        and eta.max() <= np.sqrt(eta_max - delta3) + 1e-12
    ), f"funnel.eta left its bounds: {eta.min()}…{eta.max()}"
    assert np.abs(result["funnel.diameter"] - (eta_max - eta**2)).max() < 1e-12
    cases = set(np.unique(result["funnel.case"]).tolist())
    assert cases <= {0, 1, 2, 3, 4, 5} and cases - {0}, (
        f"funnel.case took {cases}: 1..5 = (16a)..(16e)"
    )


@pytest.mark.parametrize("controller", ["classical", "baseline"])
def test_the_other_controllers_run_the_default_experiment(
    fmu_path: Path, fmu_info: FmuInfo, controller: str
) -> None:
    result = _simulate(
        fmu_path, controller=fmu_info.enumeration_items("controller")[controller]
    )
    _assert_whole_run(result, controller)
    assert (result["funnel.H"] == 1.0).all() and (
        result["funnel.weighted_error"] == 0.0
    ).all(), f"{controller} has no funnel: H ≡ 1 and eᵀMe ≡ 0"
    assert (result["funnel.case"] == 0).all(), (
        f"{controller} has no funnel, yet funnel.case is non-zero"
    )
    if controller == "baseline":
        for block in ("adapt.norm.Kx", "adapt.norm.Kr", "adapt.norm.Theta"):
            assert (result[block] == 0.0).all(), (
                f"baseline has adaptation off, yet {block} moved"
            )
    else:
        # The inputs stay at their start values (x = 0), so K̂x (driven by x) cannot move; Θ̂ and K̂r do.
        assert result["adapt.norm.Theta"].max() > 0.0, "classical MRAC never adapted Θ̂"
        assert result["adapt.norm.Kr"].max() > 0.0, "classical MRAC never adapted K̂r"


def test_simulate_fmu_accepts_start_values_for_inputs(fmu_path: Path) -> None:
    """`fmpy simulate --start-values pos.x …` sets inputs before fmi2EnterInitializationMode.

    FMI 2.0's state table lists inputs as settable only from Initialization Mode on, but fmpy (like FMI 3.0
    and the Reference FMUs) sets them in Instantiated; an FMU used from fmpy must accept that.
    """
    result = simulate_fmu(
        str(fmu_path),
        output_interval=STEP_SIZE,
        stop_time=0.05,
        start_values={"pos.x": 0.1, "quat.w": 1.0},
    )
    assert np.isfinite(result["error.norm"]).all()
    # x_ref starts at 0, so the error after the first step is about the 0.1 m offset of pos.x.
    assert result["error.norm"][1] > 0.09, (
        "the start value of pos.x did not reach the controller"
    )


def test_fmpy_simulate_cli_runs_the_default_experiment(
    fmu_path: Path, tmp_path: Path
) -> None:
    """The command a user runs first: `fmpy simulate FunnelMRAC.fmu --output-interval 0.005`."""
    out = tmp_path / "run.csv"
    fmpy_cli = Path(sys.executable).parent / "fmpy"
    cli = subprocess.run(
        [
            str(fmpy_cli),
            "simulate",
            str(fmu_path),
            "--output-interval",
            str(STEP_SIZE),
            "--output-file",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120 * SLOWDOWN,
        check=False,
    )
    assert cli.returncode == 0, (
        f"`fmpy simulate` exited {cli.returncode}:\n{cli.stdout}{cli.stderr}"
    )
    table = np.genfromtxt(out, delimiter=",", names=True)
    assert (
        len(table) == round(STOP_TIME / STEP_SIZE) + 1
        and abs(table["time"][-1] - STOP_TIME) < 1e-9
    )
    assert all(np.isfinite(table[name]).all() for name in table.dtype.names)
