"""A second, independent master: libcosim (via libcosimpy 0.0.6, with its own FMI Library) runs the FMU for 2 s.

libcosim counts time in integer nanoseconds, so its communication points are a few ulps away from k·0.005 s
(reference notes §11): this also checks the FMU's time tolerance from an importer we do not control.
"""

from __future__ import annotations

import math
from pathlib import Path

from fmu_harness import (
    HOVER_OMEGA,
    HOVER_POSITION,
    HOVER_QUATERNION,
    HOVER_THRUST,
    HOVER_VELOCITY,
    MEASUREMENT,
    MOTOR_THRUST,
    THRUST_MAX,
    THRUST_MIN,
    FmuInfo,
)
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

STEP_NS = 5_000_000
DURATION_NS = 2_000_000_000


def test_libcosim_runs_the_fmu_for_two_seconds(
    fmu_path: Path, fmu_info: FmuInfo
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
    hover = (*HOVER_POSITION, *HOVER_VELOCITY, *HOVER_QUATERNION, *HOVER_OMEGA)
    for name, value in zip(MEASUREMENT, hover, strict=True):
        assert execution.real_initial_value(index, fmu_info.vr(name), value), (
            f"initial value of {name} refused"
        )
    thrust_1 = fmu_info.vr(MOTOR_THRUST[0])
    assert series.start_time_series(index, thrust_1, CosimVariableType.REAL)

    assert execution.simulate_until(target_time=DURATION_NS), (
        "libcosim's simulation failed (see its log on stderr)"
    )
    status = execution.status()
    assert status.current_time == DURATION_NS, (
        f"libcosim stopped at {status.current_time} ns"
    )

    thrusts = last.last_real_values(index, fmu_info.vrs(MOTOR_THRUST))
    assert all(math.isfinite(t) for t in thrusts), thrusts
    assert all(THRUST_MIN - 1e-12 <= t <= THRUST_MAX + 1e-12 for t in thrusts), thrusts
    total = sum(thrusts)
    assert 0.5 * HOVER_THRUST < total < 2.0 * HOVER_THRUST, (
        f"total thrust {total} N after 2 s near hover"
    )
    (u_thrust,) = last.last_real_values(index, [fmu_info.vr("u.thrust")])
    assert math.isfinite(u_thrust)

    _times, steps, samples = series.time_series_real_samples(
        index, thrust_1, from_step=1, sample_count=400
    )
    assert len(samples) == 400 and steps[-1] == 400, (
        f"{len(samples)} samples, last step {steps[-1]}"
    )
    assert all(THRUST_MIN - 1e-12 <= s <= THRUST_MAX + 1e-12 for s in samples)
