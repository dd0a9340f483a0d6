"""fmi2DoStep's time checks: the communication point must match the internal time, h must be positive."""

from __future__ import annotations

import math

import numpy as np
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
