"""fmi2DoStep's time checks: the communication point must match the internal time, h must be positive."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_harness import (
    STEP_SIZE,
    FmuInfo,
    Instance,
    Status,
    assert_logged_error,
    assert_usable_after_reset,
    expect_fmi_error,
    run_steps,
    set_origin,
    set_start_point,
)


@pytest.mark.parametrize("offset", [-STEP_SIZE, STEP_SIZE, 1.0, -1e-3])
def test_communication_point_that_does_not_match_is_an_error(
    instance: Instance, offset: float
) -> None:
    instance.initialize()
    run_steps(instance, 4)
    set_start_point(instance)
    expect_fmi_error(instance.fmu.doStep, instance.time + offset, STEP_SIZE)
    assert_logged_error(instance, "fmi2DoStep")
    assert_usable_after_reset(instance)


@pytest.mark.parametrize("h", [0.0, -STEP_SIZE, math.nan, math.inf])
def test_step_size_must_be_positive_and_finite(instance: Instance, h: float) -> None:
    instance.initialize()
    run_steps(instance, 2)
    expect_fmi_error(instance.fmu.doStep, instance.time, h)
    assert_logged_error(instance, "fmi2DoStep")
    assert_usable_after_reset(instance)


def test_round_off_in_the_communication_point_is_tolerated(instance: Instance) -> None:
    """Masters that count in integer nanoseconds (libcosim) or accumulate t += h are a few ulps off."""
    instance.initialize()
    t = 0.0
    for _ in range(200):  # accumulated t += h drifts from k·h
        set_start_point(instance)
        instance.fmu.doStep(t, STEP_SIZE)
        t += STEP_SIZE
    set_start_point(instance)
    instance.fmu.doStep(t * (1 + 1e-14), STEP_SIZE * (1 - 1e-12))
    assert np.isfinite(instance.outputs()).all()


def test_variable_communication_step_size(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    assert fmu_info.md.coSimulation is not None
    assert fmu_info.md.coSimulation.canHandleVariableCommunicationStepSize
    instance.initialize()
    t = 0.0
    for h in [STEP_SIZE, 0.0025, 0.01, STEP_SIZE, 0.001, 0.02]:
        set_start_point(instance)
        instance.fmu.doStep(t, h)
        t += h
        assert np.isfinite(instance.outputs()).all(), (
            f"non-finite outputs after a step of {h} s"
        )
    set_start_point(instance)
    expect_fmi_error(
        instance.fmu.doStep, t - 0.02, STEP_SIZE
    )  # the FMU tracked the variable steps
    assert_usable_after_reset(instance)


def _fly_to_one_metre(
    inst: Instance, h: float, duration: float = 4.0
) -> tuple[np.ndarray, str | None]:
    """External command 1 m north, vehicle held at the origin: all Real outputs after ``duration``, or the
    refusal's log."""

    def in_init(i: Instance) -> None:
        set_origin(i)
        i.set_reals({"cmd.pos.x": 1.0})

    inst.initialize(parameters={"reference": "external"}, in_init=in_init)
    t = 0.0
    for _ in range(round(duration / h)):
        set_origin(inst)
        try:
            inst.fmu.doStep(t, h)
        except FMICallException as e:
            assert e.status == Status.ERROR, (
                f"doStep(h = {h}) returned {Status(e.status).name}"
            )
            return np.empty(0), "\n".join(r.message for r in inst.errors())
        t += h
    return inst.outputs(), None


@pytest.mark.parametrize("h", [0.02, 0.1, 0.5])
def test_a_long_communication_step_is_integrated_stably_or_refused(
    make_instance: Callable[..., Instance], fmu_info: FmuInfo, h: float
) -> None:
    """canHandleVariableCommunicationStepSize: a step of n controller periods (inputs held) must give the same
    result as n steps of 5 ms, or be refused with fmi2Error saying why — never one forward-Euler step of
    length h, which diverges (the reference model has a pole at −7.3 rad/s)."""
    expected, _ = _fly_to_one_metre(make_instance(), STEP_SIZE)
    got, refused = _fly_to_one_metre(make_instance(), h)
    if refused is not None:
        assert "step" in refused.lower(), (
            f"doStep(h = {h}) refused without naming the step size: {refused}"
        )
        return
    far = np.flatnonzero(~np.isclose(got, expected, rtol=1e-9, atol=1e-12))
    assert far.size == 0, "after 4 s with h = {} s: {}".format(
        h,
        ", ".join(
            f"{fmu_info.real_output_names[i]} {got[i]} vs {expected[i]}"
            for i in far[:6]
        ),
    )
