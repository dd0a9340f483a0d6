"""Illegal calls: each returns fmi2Error with a log message, and fmi2Reset makes the instance usable again."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from fmu_harness import (
    STEP_SIZE,
    FmuInfo,
    Instance,
    assert_logged_error,
    assert_usable_after_reset,
    expect_fmi_error,
    run_steps,
    set_start_point,
)


def test_do_step_before_initialization(instance: Instance) -> None:
    expect_fmi_error(instance.fmu.doStep, 0.0, STEP_SIZE)
    assert_logged_error(instance, "fmi2DoStep")
    assert_usable_after_reset(instance)


def test_do_step_in_initialization_mode(instance: Instance) -> None:
    instance.fmu.setupExperiment(startTime=0.0)
    instance.fmu.enterInitializationMode()
    set_start_point(instance)
    expect_fmi_error(instance.fmu.doStep, 0.0, STEP_SIZE)
    assert_logged_error(instance, "fmi2DoStep")
    assert_usable_after_reset(instance)


def test_do_step_after_terminate(instance: Instance) -> None:
    instance.initialize()
    run_steps(instance, 3)
    instance.fmu.terminate()
    expect_fmi_error(instance.fmu.doStep, instance.time, STEP_SIZE)
    assert_logged_error(instance, "fmi2DoStep")
    assert_usable_after_reset(instance)


@pytest.mark.parametrize(
    "name", ["funnel.eta_max", "vehicle.mass", "controller", "gains_file"]
)
def test_setting_a_fixed_parameter_after_initialization(
    instance: Instance, fmu_info: FmuInfo, name: str
) -> None:
    instance.initialize()
    run_steps(instance, 2)
    var = fmu_info.var(name)
    value: float | str = {
        "Real": 0.5,
        "Enumeration": "classical",
        "String": "/tmp/other.json",
    }[str(var.type)]
    expect_fmi_error(instance.set_parameter, name, value)
    assert_logged_error(instance, name)
    if var.type == "Real":
        assert instance.get_real(name) == float(var.start), (
            f"the rejected write changed {name}"
        )
    assert_usable_after_reset(instance)


def test_exit_initialization_mode_twice(instance: Instance) -> None:
    instance.initialize()
    expect_fmi_error(instance.fmu.exitInitializationMode)
    assert_logged_error(instance, "fmi2ExitInitializationMode")
    assert_usable_after_reset(instance)


def test_enter_initialization_mode_twice(instance: Instance) -> None:
    instance.fmu.setupExperiment(startTime=0.0)
    instance.fmu.enterInitializationMode()
    expect_fmi_error(instance.fmu.enterInitializationMode)
    assert_logged_error(instance, "fmi2EnterInitializationMode")
    assert_usable_after_reset(instance)


def test_setup_experiment_after_initialization(instance: Instance) -> None:
    instance.initialize()
    expect_fmi_error(instance.fmu.setupExperiment, startTime=0.0)
    assert_logged_error(instance, "fmi2SetupExperiment")
    assert_usable_after_reset(instance)


@pytest.mark.parametrize("kind", ["getReal", "setReal", "getInteger", "getString"])
def test_unknown_value_reference(
    instance: Instance, fmu_info: FmuInfo, kind: str
) -> None:
    instance.initialize()
    bad = fmu_info.unused_value_reference()
    calls: dict[str, Callable[[], object]] = {
        "getReal": lambda: instance.fmu.getReal([bad]),
        "setReal": lambda: instance.fmu.setReal([bad], [1.0]),
        "getInteger": lambda: instance.fmu.getInteger([bad]),
        "getString": lambda: instance.fmu.getString([bad]),
    }
    expect_fmi_error(calls[kind])
    assert_logged_error(instance, str(bad))
    assert_usable_after_reset(instance)


def test_setting_an_output(instance: Instance, fmu_info: FmuInfo) -> None:
    instance.initialize()
    expect_fmi_error(instance.fmu.setReal, [fmu_info.vr("motor.thrust[1]")], [1.0])
    assert_logged_error(instance, "motor.thrust[1]")
    assert_usable_after_reset(instance)


def test_wrong_guid_fails_to_instantiate_with_a_message(
    make_instance: Callable[..., Instance],
) -> None:
    inst = make_instance(
        guid="{00000000-0000-0000-0000-000000000000}", instantiate=False
    )
    with pytest.raises(Exception, match="Failed to instantiate"):
        inst.instantiate()
    assert inst.fmu.component is None, (
        "fmi2Instantiate must return NULL for a wrong GUID"
    )
    assert_logged_error(inst, "guid", category=None)
    # A correct GUID in the same process still works.
    good = make_instance()
    good.initialize()
    run_steps(good, 3)


def test_instantiate_as_model_exchange_fails(
    fmu_info: FmuInfo, make_instance: Callable[..., Instance]
) -> None:
    inst = make_instance(instantiate=False)
    inst.fmu.callbacks = inst._callbacks
    component = inst.fmu.fmi2Instantiate(
        inst.name.encode(),
        0,  # fmi2ModelExchange: the FMU is Co-Simulation only
        fmu_info.guid.encode(),
        (fmu_info.unzip_dir / "resources").as_uri().encode(),
        inst._callbacks,
        False,
        True,
    )
    assert component is None, (
        "fmi2Instantiate(fmi2ModelExchange) must return NULL for a CS-only FMU"
    )
    assert inst.errors(), "a refused fmi2Instantiate must say why in the log"


def test_outputs_stay_readable_after_an_error(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    instance.initialize()
    before = run_steps(instance, 2)[-1]
    expect_fmi_error(
        instance.fmu.doStep, instance.time + 1.0, STEP_SIZE
    )  # a wrong communication point
    after = instance.outputs()  # fmi2GetReal is legal in the Error state
    assert (after == before).all(), "a rejected doStep changed the outputs"
    assert_usable_after_reset(instance)
