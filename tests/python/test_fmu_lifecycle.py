"""Legal call sequences through fmpy's FMU2Slave: a full run, reset and a second run, logging control."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_harness import (
    MOTOR_THRUST,
    STEP_SIZE,
    THRUST_MAX,
    THRUST_MIN,
    FmuInfo,
    Instance,
    Status,
    assert_bit_identical,
    assert_logged_error,
    expect_fmi_error,
    run_steps,
)

REQUIRED_CATEGORIES = ("logStatusError", "logStatusWarning", "logEvents", "logAll")


def _non_ok(inst: Instance) -> list[tuple[str, int]]:
    """Calls that returned worse than fmi2Warning, and warnings that came without a logStatusWarning record."""
    failed = [(f, s) for f, s in inst.fmu.calls if s > Status.WARNING]
    warned = [(f, s) for f, s in inst.fmu.calls if s == Status.WARNING]
    logged = [
        r
        for r in inst.log
        if r.status == Status.WARNING and r.category == "logStatusWarning"
    ]
    return failed + (warned if warned and not logged else [])


def test_full_run_reset_and_second_run(instance: Instance, fmu_info: FmuInfo) -> None:
    fmu = instance.fmu
    assert fmu.getTypesPlatform() == "default"
    assert fmu.getVersion() == "2.0"

    instance.initialize()
    # Outputs are readable right after initialization (initial="calculated" outputs are InitialUnknowns).
    first = instance.outputs()
    assert np.isfinite(first).all(), (
        "non-finite outputs after fmi2ExitInitializationMode"
    )
    run1 = run_steps(instance, 200, seed=1)
    assert np.isfinite(run1).all(), "non-finite outputs during the first run"
    thrust = run1[:, fmu_info.columns(MOTOR_THRUST)]
    assert (thrust >= THRUST_MIN - 1e-12).all() and (
        thrust <= THRUST_MAX + 1e-12
    ).all(), (
        f"motor.thrust outside the saturation band [{THRUST_MIN}, {THRUST_MAX}] N: "
        f"min {thrust.min()}, max {thrust.max()}"
    )
    fmu.terminate()
    assert np.isfinite(instance.outputs()).all(), (
        "outputs must stay readable after fmi2Terminate"
    )

    fmu.reset()
    instance.initialize()
    assert (instance.outputs() == first).all(), (
        "outputs after the re-initialization differ"
    )
    run2 = run_steps(instance, 200, seed=1)
    assert_bit_identical(run2, run1, fmu_info, "second run after fmi2Reset")
    fmu.terminate()
    assert not _non_ok(instance), (
        f"calls that did not return fmi2OK: {_non_ok(instance)}"
    )
    assert not instance.errors(), instance.log_text()
    instance.free()


def test_reset_from_step_mode_without_terminate(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    instance.initialize()
    run1 = run_steps(instance, 50, seed=2)
    instance.reset()
    instance.initialize()
    assert_bit_identical(
        run_steps(instance, 50, seed=2),
        run1,
        fmu_info,
        "run after a reset in step mode",
    )


def test_reset_restores_parameter_start_values(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    name = "funnel.u_max"
    start = float(fmu_info.var(name).start)
    instance.set_parameter(name, start + 5.0)
    instance.initialize()
    assert instance.get_real(name) == start + 5.0
    instance.reset()
    instance.fmu.setupExperiment(startTime=0.0)
    instance.fmu.enterInitializationMode()
    assert instance.get_real(name) == start, (
        "fmi2Reset must restore the start value of a parameter"
    )


def test_free_instance_right_after_instantiate(
    make_instance: Callable[..., Instance],
) -> None:
    inst = make_instance()
    inst.free()
    assert not inst.errors(), inst.log_text()


def test_inputs_and_parameters_readable_in_initialization_mode(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    instance.fmu.setupExperiment(startTime=0.0)
    instance.fmu.enterInitializationMode()
    names = [
        str(v.name)
        for v in fmu_info.by(type_="Real")
        if v.causality in ("input", "parameter")
    ]
    values = instance.get_reals(names)
    for name, value in zip(names, values, strict=True):
        start = fmu_info.var(name).start
        assert value == float(start), (
            f"{name} reads {value} in initialization mode, start is {start}"
        )
    case = instance.fmu.getInteger([fmu_info.vr("funnel.case")])
    assert len(case) == 1


def test_start_time_other_than_zero(instance: Instance) -> None:
    instance.initialize(start_time=3.0)
    rows = run_steps(instance, 20)
    assert np.isfinite(rows).all()


def test_declared_log_categories_and_set_debug_logging(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    missing = [c for c in REQUIRED_CATEGORIES if c not in fmu_info.log_categories]
    assert not missing, (
        f"log categories not declared: {missing} (declared: {fmu_info.log_categories})"
    )
    for category in fmu_info.log_categories:
        instance.fmu.setDebugLogging(True, [category])
    instance.fmu.setDebugLogging(True, [])  # no categories = all of them
    instance.fmu.setDebugLogging(False, [])
    expect_fmi_error(instance.fmu.setDebugLogging, True, ["noSuchCategory"])
    assert_logged_error(instance, "noSuchCategory")


@pytest.mark.parametrize("how", ["instantiate", "setDebugLogging"])
def test_logging_off_silences_everything_below_error(
    make_instance: Callable[..., Instance], how: str
) -> None:
    inst = make_instance(logging_on=how != "instantiate")
    if how == "setDebugLogging":
        inst.fmu.setDebugLogging(False, [])
    before = len(
        inst.log
    )  # with logging on at instantiation, fmi2Instantiate may have logged
    inst.initialize()
    run_steps(inst, 20)
    inst.fmu.terminate()
    inst.reset()
    chatty = [str(r) for r in inst.log[before:] if r.status < Status.ERROR]
    assert not chatty, f"logging is off, yet the FMU logged: {chatty}"


def test_logging_on_reports_the_lifecycle(
    make_instance: Callable[..., Instance],
) -> None:
    inst = make_instance(logging_on=True)
    inst.fmu.setDebugLogging(True, ["logAll"])
    inst.initialize()
    run_steps(inst, 5)
    inst.fmu.terminate()
    assert inst.log, "with logAll on, a full run logged nothing at all"


def test_unsupported_optional_functions_return_error_with_a_message(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    instance.initialize()
    out = fmu_info.vr("motor.thrust[1]")
    inp = fmu_info.vr("pos.x")
    fmu = instance.fmu
    cases: list[tuple[str, Callable[[], object]]] = [
        (
            "fmi2GetDirectionalDerivative",
            lambda: fmu.getDirectionalDerivative([out], [inp], [1.0]),
        ),
        (
            "fmi2SetRealInputDerivatives",
            lambda: fmu.setRealInputDerivatives([inp], [1], [0.0]),
        ),
        (
            "fmi2GetRealOutputDerivatives",
            lambda: fmu.getRealOutputDerivatives([out], [1]),
        ),
        ("fmi2CancelStep", fmu.cancelStep),
    ]
    for name, call in cases:
        before = len(instance.log)
        expect_fmi_error(call)
        assert any(r.status >= Status.ERROR for r in instance.log[before:]), (
            f"{name} returned Error without a log"
        )


# fmi2StatusKind (FMI 2.0.5 §4.2.3)
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = 0, 1, 2, 3


def test_status_inquiry(instance: Instance) -> None:
    instance.initialize()
    run_steps(instance, 10)
    fmu = instance.fmu
    assert abs(fmu.getRealStatus(LAST_SUCCESSFUL_TIME) - 10 * STEP_SIZE) < 1e-12
    assert fmu.getBooleanStatus(TERMINATED) is False
    # A synchronous FMU has no pending or asynchronous step status: FMI asks for fmi2Discard, with a reason.
    for name, call in [
        ("fmi2GetStatus", lambda: fmu.getStatus(DO_STEP_STATUS)),
        ("fmi2GetStringStatus", lambda: fmu.getStringStatus(PENDING_STATUS)),
        ("fmi2GetIntegerStatus", lambda: fmu.getIntegerStatus(DO_STEP_STATUS)),
    ]:
        before = len(instance.log)
        try:
            call()
        except FMICallException as e:
            assert e.status in (Status.DISCARD, Status.ERROR), (
                f"{name}: {Status(e.status).name}"
            )
            assert instance.log[before:], f"{name} refused without a log message"
        else:
            raise AssertionError(
                f"{name} answered a status this synchronous FMU cannot have"
            )
    # Discard is not an error: the instance steps on.
    run_steps(instance, 2)


def _categories_logged(inst: Instance, on: bool, categories: list[str]) -> set[str]:
    """setDebugLogging(on, categories), then a run that logs events, a funnel warning and an error."""
    inst.fmu.setDebugLogging(on, categories)
    before = len(inst.log)
    inst.initialize()
    run_steps(
        inst, 80
    )  # the start point in mission mode violates the funnel at ≈ 0.29 s: a warning
    expect_fmi_error(inst.fmu.doStep, 99.0, STEP_SIZE)
    return {r.category for r in inst.log[before:]}


@pytest.mark.parametrize(
    ("on", "categories", "allowed", "required"),
    [
        (True, ["logStatusError"], {"logStatusError"}, {"logStatusError"}),
        (True, ["logEvents"], {"logEvents", "logStatusError"}, {"logEvents"}),
        (
            True,
            [],
            {"logEvents", "logStatusWarning", "logStatusError"},
            {"logEvents", "logStatusWarning"},
        ),
        (
            False,
            ["logEvents"],
            {"logStatusWarning", "logStatusError"},
            {"logStatusWarning"},
        ),
    ],
)
def test_set_debug_logging_selects_exactly_the_given_categories(
    make_instance: Callable[..., Instance],
    on: bool,
    categories: list[str],
    allowed: set[str],
    required: set[str],
) -> None:
    """FMI 2.0.5 §2.1.5: with loggingOn and categories, *only* those are output; with loggingOn false and
    categories, only those are not. (An error record may always come through: it is not debug output.)"""
    logged = _categories_logged(make_instance(logging_on=True), on, categories)
    assert logged <= allowed | {"logStatusError"}, (
        f"setDebugLogging({on}, {categories}): the FMU still logged {sorted(logged - allowed)}"
    )
    assert required <= logged, (
        f"setDebugLogging({on}, {categories}): nothing under {sorted(required - logged)}"
    )


def test_outputs_after_initialization_are_the_first_tick(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    """The documented semantics: outputs after fmi2DoStep(t, h) are the controller tick at t from the inputs
    set before the call, and after fmi2ExitInitializationMode the same tick without advancing the state."""
    instance.initialize()
    after_init = instance.outputs()
    first_step = run_steps(instance, 1)  # the same start measurement
    assert_bit_identical(
        first_step, after_init[np.newaxis, :], fmu_info, "after init vs the first step"
    )
