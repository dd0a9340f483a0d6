"""Bad inputs and bad parameters: a clear fmi2Error naming the variable (or file), and nothing lost."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_harness import (
    REPO_ROOT,
    STEP_SIZE,
    FmuInfo,
    Instance,
    ParameterValue,
    Status,
    assert_logged_error,
    assert_usable_after_reset,
    run_steps,
    set_start_point,
)


def _first_error(calls: list[tuple[str, Callable[[], object]]]) -> str:
    """Run the calls in order until one fails; it must fail with exactly fmi2Error. Returns its label."""
    for label, call in calls:
        try:
            call()
        except FMICallException as e:
            assert e.status == Status.ERROR, (
                f"{label} returned {Status(e.status).name}, expected ERROR"
            )
            return label
    raise AssertionError(
        f"every call succeeded ({[label for label, _ in calls]}); expected fmi2Error"
    )


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("pos.y", math.nan),
        ("vel.z", math.inf),
        ("quat.w", -math.inf),
        ("omega.x", math.nan),
        ("pos.x", -math.inf),
    ],
)
def test_non_finite_input_is_rejected_naming_the_variable(
    instance: Instance, fmu_info: FmuInfo, name: str, value: float
) -> None:
    instance.initialize()
    good = run_steps(instance, 5)[-1]
    set_start_point(instance)
    failed = _first_error(
        [
            ("fmi2SetReal", lambda: instance.fmu.setReal([fmu_info.vr(name)], [value])),
            ("fmi2DoStep", lambda: instance.fmu.doStep(instance.time, STEP_SIZE)),
        ]
    )
    assert_logged_error(instance, name)
    if failed == "fmi2DoStep":
        # The step was refused as a whole: the last outputs are still those of the last good step.
        assert (instance.outputs() == good).all(), (
            "a refused doStep changed the outputs"
        )
    assert_usable_after_reset(instance)


def test_non_finite_cmd_input_in_external_mode(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    instance.initialize(parameters={"reference": "external"})
    run_steps(instance, 2)
    _first_error(
        [
            (
                "fmi2SetReal",
                lambda: instance.fmu.setReal([fmu_info.vr("cmd.pos.x")], [math.nan]),
            ),
            ("fmi2DoStep", lambda: instance.fmu.doStep(instance.time, STEP_SIZE)),
        ]
    )
    assert_logged_error(instance, "cmd.pos.x")
    assert_usable_after_reset(instance)


def _start(info: FmuInfo, name: str) -> float:
    return float(info.var(name).start)


# Each case: the parameter values and the parameter the message must name.
INVALID_PARAMETERS: dict[
    str, tuple[Callable[[FmuInfo], dict[str, ParameterValue]], str]
] = {
    "delta3 equal to delta2": (
        lambda i: {"funnel.delta3": _start(i, "funnel.delta2")},
        "funnel.delta3",
    ),
    "delta3 below delta2": (
        lambda i: {"funnel.delta3": 0.5 * _start(i, "funnel.delta2")},
        "funnel.delta3",
    ),
    "delta2 not positive": (lambda i: {"funnel.delta2": 0.0}, "funnel.delta2"),
    "eta_max not above delta1 + delta3": (
        lambda i: {
            "funnel.eta_max": _start(i, "funnel.delta1") + _start(i, "funnel.delta3")
        },
        "funnel.eta_max",
    ),
    "delta3 not above e_min": (
        lambda i: {"funnel.e_min": _start(i, "funnel.delta3") + 0.01},
        "funnel.e_min",
    ),
    "nu negative": (lambda i: {"funnel.nu": -0.01}, "funnel.nu"),
    "diameter0 outside its bounds": (
        lambda i: {"funnel.diameter0": _start(i, "funnel.eta_max")},
        "funnel.diameter0",
    ),
    "mass not positive": (lambda i: {"vehicle.mass": -2.0}, "vehicle.mass"),
    "eta_max NaN": (lambda i: {"funnel.eta_max": math.nan}, "funnel.eta_max"),
    "u_max infinite": (lambda i: {"funnel.u_max": math.inf}, "funnel.u_max"),
}


@pytest.mark.parametrize("case", sorted(INVALID_PARAMETERS))
def test_invalid_parameter_fails_initialization_naming_it(
    instance: Instance, fmu_info: FmuInfo, case: str
) -> None:
    make_values, named = INVALID_PARAMETERS[case]
    values = make_values(fmu_info)
    instance.fmu.setupExperiment(startTime=0.0)
    calls: list[tuple[str, Callable[[], object]]] = [
        (f"set {n}", lambda n=n, v=v: instance.set_parameter(n, v))
        for n, v in values.items()
    ]
    calls += [
        ("fmi2EnterInitializationMode", instance.fmu.enterInitializationMode),
        ("hover inputs", lambda: set_start_point(instance)),
        ("fmi2ExitInitializationMode", instance.fmu.exitInitializationMode),
    ]
    failed = _first_error(calls)
    assert failed in ("fmi2ExitInitializationMode", *(f"set {n}" for n in values)), (
        f"{case}: {failed} failed; an invalid parameter must be reported by its setter or by exitInitializationMode"
    )
    assert_logged_error(instance, named)
    assert_usable_after_reset(instance)


def test_valid_parameter_override_changes_the_controller(
    make_instance: Callable[..., Instance],
) -> None:
    nominal = make_instance()
    nominal.initialize()
    heavy = make_instance()
    heavy.initialize(parameters={"vehicle.mass": 3.0})
    assert heavy.get_real("vehicle.mass") == 3.0
    a, b = run_steps(nominal, 20), run_steps(heavy, 20)
    col = nominal.info.column("u.thrust")
    assert b[-1, col] > a[-1, col] + 5.0, (
        f"vehicle.mass = 3 kg should ask for ≈ 9.8 N more total thrust than 2.025 kg: {b[-1, col]} vs {a[-1, col]}"
    )


def _gains_file_error(instance: Instance, name: str, path: str) -> None:
    instance.fmu.setupExperiment(startTime=0.0)
    _first_error(
        [
            (f"set {name}", lambda: instance.set_parameter(name, path)),
            ("fmi2EnterInitializationMode", instance.fmu.enterInitializationMode),
            ("hover inputs", lambda: set_start_point(instance)),
            ("fmi2ExitInitializationMode", instance.fmu.exitInitializationMode),
        ]
    )


@pytest.mark.parametrize("name", ["gains_file", "mission_file"])
def test_missing_file_is_a_clear_error(
    instance: Instance, tmp_path: Path, name: str
) -> None:
    path = str(tmp_path / "does-not-exist.json")
    _gains_file_error(instance, name, path)
    assert_logged_error(instance, "does-not-exist.json")
    assert_usable_after_reset(instance)


@pytest.mark.parametrize("name", ["gains_file", "mission_file"])
def test_broken_json_is_a_clear_error(
    instance: Instance, tmp_path: Path, name: str
) -> None:
    broken = tmp_path / "broken.json"
    broken.write_text('{"funnel": {"eta_max": 0.45,', encoding="utf-8")
    _gains_file_error(instance, name, str(broken))
    assert_logged_error(instance, "broken.json")
    assert_usable_after_reset(instance)


def test_gains_file_of_the_wrong_shape_is_a_clear_error(
    instance: Instance, tmp_path: Path
) -> None:
    wrong = tmp_path / "mission-as-gains.json"
    wrong.write_text(
        (REPO_ROOT / "config" / "missions" / "lemniscate.json").read_text(
            encoding="utf-8"
        )
    )
    _gains_file_error(instance, "gains_file", str(wrong))
    assert_logged_error(instance, "mission-as-gains.json")
    assert_usable_after_reset(instance)


def test_explicit_default_files_match_the_built_in_defaults(
    make_instance: Callable[..., Instance],
) -> None:
    builtin = make_instance()
    builtin.initialize()
    explicit = make_instance()
    explicit.initialize(
        parameters={
            "gains_file": str(REPO_ROOT / "config" / "gains" / "funnel.json"),
            "mission_file": str(REPO_ROOT / "config" / "missions" / "lemniscate.json"),
        }
    )
    a, b = run_steps(builtin, 100, seed=3), run_steps(explicit, 100, seed=3)
    assert np.array_equal(a, b), (
        "the shipped defaults and the same files given by path must fly identically"
    )
