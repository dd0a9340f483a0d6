"""A second, independent master: libcosim (via libcosimpy 0.0.6, with its own FMI Library) runs the FMU for 2 s.

libcosim counts time in integer nanoseconds, so its communication points can be a few ulps away from k·0.005 s
(reference notes §11): this also checks the FMU's time tolerance from an importer we do not control.

libcosim 0.0.6 ignores FMI 2.0 Enumeration variables ("Enumeration variable type not supported"), so the
``controller`` and ``reference`` parameters cannot be set from it: it flies the defaults (funnel, mission).
The run is therefore compared with the same run through fmpy, which is what makes the check strict.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from fmu_harness import (
    HOVER_OMEGA,
    HOVER_QUATERNION,
    HOVER_VELOCITY,
    MEASUREMENT,
    MOTOR_THRUST,
    START_POSITION,
    THRUST_MAX,
    THRUST_MIN,
    FmuInfo,
    initialize,
    run_steps,
)
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from sim.run.fmu_slave import FmuSlave

STEP_NS = 5_000_000
STEPS = 400
DURATION_NS = STEPS * STEP_NS


def test_libcosim_runs_the_fmu_for_two_seconds_like_fmpy(
    fmu_path: Path, fmu_info: FmuInfo, make_instance: Callable[..., FmuSlave]
) -> None:
    execution = CosimExecution.from_step_size(step_size=STEP_NS)
    index = execution.add_local_slave(
        CosimLocalSlave(fmu_path=str(fmu_path), instance_name="ctl")
    )
    assert index >= 0, "libcosim could not load build/FunnelMRAC.fmu as a local slave"

    # libcosim read the same interface from the modelDescription.
    seen = {v.name.decode(): int(v.reference) for v in execution.slave_variables(index)}
    for name in (*MEASUREMENT, *MOTOR_THRUST, "u.thrust"):
        assert seen.get(name) == fmu_info.vr(name), (
            f"libcosim sees {name} as vr {seen.get(name)}"
        )

    last = CosimObserver.create_last_value()
    assert execution.add_observer(observer=last)
    series = CosimObserver.create_time_series()
    assert execution.add_observer(observer=series)
    start = (*START_POSITION, *HOVER_VELOCITY, *HOVER_QUATERNION, *HOVER_OMEGA)
    for name, value in zip(MEASUREMENT, start, strict=True):
        assert execution.real_initial_value(index, fmu_info.vr(name), value), (
            f"initial value of {name} refused"
        )
    thrust_1 = fmu_info.vr(MOTOR_THRUST[0])
    assert series.start_time_series(index, thrust_1, CosimVariableType.REAL)

    assert execution.simulate_until(target_time=DURATION_NS), (
        "libcosim's simulation failed (its log is on stderr)"
    )
    status = execution.status()
    assert status.current_time == DURATION_NS, (
        f"libcosim stopped at {status.current_time} ns"
    )

    thrusts = np.array(last.last_real_values(index, fmu_info.vrs(MOTOR_THRUST)))
    assert np.isfinite(thrusts).all(), thrusts
    assert (thrusts >= THRUST_MIN - 1e-12).all() and (
        thrusts <= THRUST_MAX + 1e-12
    ).all(), thrusts
    _times, steps, samples = series.time_series_real_samples(
        index, thrust_1, from_step=1, sample_count=STEPS
    )
    assert len(samples) == STEPS and steps[-1] == STEPS, (
        f"{len(samples)} samples, last step {steps[-1]}"
    )

    # The same 2 s through fmpy: the start measurement held, the defaults (funnel, mission).
    reference = make_instance()
    initialize(reference)
    rows = run_steps(reference, STEPS)
    fmpy_thrust_1 = rows[:, fmu_info.column(MOTOR_THRUST[0])]
    np.testing.assert_allclose(
        np.array(samples),
        fmpy_thrust_1,
        rtol=1e-9,
        atol=1e-9,
        err_msg="motor.thrust[1]: libcosim vs fmpy",
    )
    np.testing.assert_allclose(
        thrusts,
        rows[-1, fmu_info.columns(MOTOR_THRUST)],
        rtol=1e-9,
        atol=1e-9,
        err_msg="final thrusts",
    )
