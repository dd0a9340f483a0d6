"""Whole runs: fmpy.simulate_fmu on the DefaultExperiment, the three controllers, the external reference."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmu_harness import (
    CMD_ACCELERATION,
    CMD_POSITION,
    CMD_VELOCITY,
    CMD_YAW,
    HOVER_THRUST,
    MOTOR_COMMAND,
    MOTOR_REQUESTED,
    MOTOR_THRUST,
    ORIGIN,
    REF_POSITION,
    START_POSITION,
    STEP_SIZE,
    STOP_TIME,
    THRUST_MAX,
    THRUST_MIN,
    USER_POSITION,
    USER_VELOCITY,
    USER_YAW,
    FmuInfo,
    Instance,
    run_steps,
    set_origin,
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


def _external(
    inst: Instance, cmd_position: tuple[float, float, float], yaw: float
) -> None:
    values = dict(zip(CMD_POSITION, cmd_position, strict=True))
    values |= {n: 0.0 for n in CMD_VELOCITY + CMD_ACCELERATION}
    values[CMD_YAW] = yaw
    inst.set_reals(values)


def test_external_zero_command_at_the_origin_is_a_hover(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    """Measurement, command and x_ref(0) all at the origin: e ≡ 0, so the thrust is m̂·g, shared equally."""

    def in_init(inst: Instance) -> None:
        set_origin(inst)
        _external(inst, ORIGIN, 0.0)

    instance.initialize(parameters={"reference": "external"}, in_init=in_init)
    rows = run_steps(instance, 400, hold=set_origin)  # 2 s
    assert np.isfinite(rows).all()
    col = fmu_info.columns
    user = rows[:, col(USER_POSITION + USER_VELOCITY + (USER_YAW,))]
    assert (user == 0.0).all(), f"user.* must equal cmd.* = 0; got {user[-1]}"
    assert np.abs(rows[:, col(("error.norm",))]).max() < 1e-12, "x_ref left the origin"
    u = rows[:, col(("u.thrust",))[0]]
    assert np.allclose(u, HOVER_THRUST, rtol=1e-6), (
        f"u.thrust {u.min()}…{u.max()} N in a perfect hover, m̂·g = {HOVER_THRUST:.4f} N"
    )
    thrust = rows[:, col(MOTOR_THRUST)]
    assert np.allclose(thrust, HOVER_THRUST / 8, rtol=1e-3), (
        f"per-motor thrusts {thrust[-1]} N in a perfect hover, m̂·g/8 = {HOVER_THRUST / 8:.4f} N each"
    )
    moments = rows[:, col(("u.moment.x", "u.moment.y", "u.moment.z"))]
    assert np.abs(moments).max() < 1e-9, (
        f"body moments {moments[-1]} N·m in a level hover"
    )


def test_external_constant_command_from_the_start_point(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    """The vehicle held at the start point, commanded to stay there: x_ref converges onto the command."""

    def in_init(inst: Instance) -> None:
        _external(inst, START_POSITION, 0.0)

    instance.initialize(parameters={"reference": "external"}, in_init=in_init)
    rows = run_steps(instance, 800)  # 4 s at the start point; cmd stays as set
    assert np.isfinite(rows).all()
    col = fmu_info.columns
    user = rows[:, col(USER_POSITION + USER_VELOCITY + (USER_YAW,))]
    want = np.array([*START_POSITION, 0.0, 0.0, 0.0, 0.0])
    assert (user == want).all(), f"user.* must equal cmd.*; got {user[-1]}"
    u = rows[:, col(("u.thrust",))[0]]
    assert abs(u[-1] - HOVER_THRUST) < 0.1 * HOVER_THRUST, (
        f"u.thrust {u[-1]} N after 4 s at the commanded point, m̂·g = {HOVER_THRUST:.2f}"
    )
    requested = rows[:, col(MOTOR_REQUESTED)].sum(axis=1)
    assert np.allclose(requested, u, rtol=1e-9, atol=1e-9), (
        "Σ motor.requested must equal u.thrust (the mixer keeps the total)"
    )
    gap = np.linalg.norm(rows[:, col(REF_POSITION)] - np.array(START_POSITION), axis=1)
    assert gap[-1] < 0.5 * np.linalg.norm(START_POSITION), (
        f"x_ref did not converge toward the command: gap {gap[0]} → {gap[-1]} m"
    )


def test_external_command_is_followed_as_given(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    def in_init(inst: Instance) -> None:
        _external(inst, (0.2, -0.1, -0.5), 0.3)

    # tangent_step passes cmd.yaw through as it is (the default smooth reference filters it, below).
    instance.initialize(
        parameters={"reference": "external", "yaw_reference": "tangent_step"},
        in_init=in_init,
    )
    rows = run_steps(instance, 100)
    assert np.isfinite(rows).all()
    col = fmu_info.columns
    assert (rows[:, col(USER_POSITION)] == np.array([0.2, -0.1, -0.5])).all()
    assert (rows[:, col((USER_YAW,))] == 0.3).all()
    # A new command mid-run is taken at the next step.
    _external(instance, (0.0, 0.0, -1.0), -0.2)
    rows = run_steps(instance, 1)
    assert (rows[0, col(USER_POSITION)] == np.array([0.0, 0.0, -1.0])).all()
    assert rows[0, col((USER_YAW,))[0]] == -0.2


def test_smooth_yaw_reference_turns_to_a_stepped_cmd_yaw_without_a_step(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    instance.initialize(
        parameters={"reference": "external"},
        in_init=lambda inst: _external(inst, (0.0, 0.0, -1.0), 0.3),
    )
    yaw = run_steps(instance, 400)[:, fmu_info.columns((USER_YAW,))[0]]
    steps = np.abs(np.diff(yaw))
    # A 0.3-rad step through the triple pole at 10 rad/s peaks at 0.27·10·0.3 = 0.81 rad/s: 0.0041 rad per tick.
    assert steps.max() < 0.0045, f"largest change {steps.max()} rad per tick"
    assert yaw[0] < 1e-6, f"starts at {yaw[0]} rad, not at the measured yaw 0"
    assert abs(yaw[-1] - 0.3) < 1e-3, f"settled at {yaw[-1]} rad, cmd.yaw = 0.3"


def test_mission_mode_ignores_the_cmd_inputs(
    make_instance: Callable[..., Instance],
) -> None:
    plain = make_instance()
    plain.initialize()
    noisy = make_instance()
    noisy.initialize(in_init=lambda inst: _external(inst, (5.0, 5.0, -5.0), 1.0))
    a, b = run_steps(plain, 50, seed=1), run_steps(noisy, 50, seed=1)
    assert np.array_equal(a, b), (
        "with reference = mission the cmd.* inputs must have no effect"
    )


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
        timeout=120,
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
