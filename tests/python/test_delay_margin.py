"""sim.analysis.delay_margin's linear attitude loop: it is the FMU's controller at small amplitude, and its margins are
where its closed loop loses stability."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from sim.analysis.delay_margin import GAINS, axis_loops
from sim.plant.airframe import load_airframe
from sim.run.fmu_slave import FmuSlave
from sim.run.master import measurement_inputs

FMU = Path(__file__).resolve().parents[2] / "build" / "FunnelMRAC.fmu"
H = 0.005


def test_the_linear_roll_loop_is_the_fmus_controller_at_small_amplitude() -> None:
    """The baseline FMU hovering at the origin (external reference there), driven with a small roll and lateral
    motion of the vehicle, commands the roll moment the model's controller rows compute from the same motion."""
    if not FMU.is_file():
        pytest.fail(f"{FMU} is missing: run `make fmu`", pytrace=False)
    airframe = load_airframe("x8")
    roll = axis_loops(json.loads(GAINS.read_text()), airframe)[0]
    oz = airframe.marker_offset[2]
    rng = np.random.default_rng(22)
    n = 120
    # (φ, ω, c_y, v_y) of the vehicle, at rest at k = 0 (where the reference model starts)
    plant = np.vstack([np.zeros(4), rng.normal(0.0, 1e-4, (n - 1, 4))])
    slave = FmuSlave(FMU, instance_name="linear")
    try:
        inputs = slave.real_block(measurement_inputs(slave.names("input", ("Real",))))
        moment = slave.real_block(["u.moment.x"])
        slave.instantiate()
        slave.setup_experiment(0.0, n * H)
        slave.set_parameters({"controller": "baseline", "reference": "external"})
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        fmu, model = [], []
        controller = np.zeros(roll.controller_next.shape[0])
        for k, (phi, omega, c, v) in enumerate(plant):
            meas = np.zeros(13)
            meas[1], meas[4] = (
                c - oz * phi,
                v - oz * omega,
            )  # the marker's y position and velocity
            meas[6:10] = (math.cos(phi / 2), math.sin(phi / 2), 0.0, 0.0)
            meas[10] = omega
            slave.set_real(inputs, meas)
            slave.do_step(k * H, H)
            fmu.append(float(slave.get_real(moment)[0]))
            x = np.concatenate([(phi, omega, c, v), controller])
            model.append(float(roll.moment @ x))
            controller = roll.controller_next @ x
    finally:
        slave.close()
    fmu_m, model_m = np.array(fmu), np.array(model)
    assert np.abs(model_m).max() > 1e-3  # the motion moved the moment
    np.testing.assert_allclose(fmu_m, model_m, atol=1e-4 * np.abs(model_m).max())


@pytest.mark.parametrize("marker_offset", [None, 0.0])
def test_the_delay_margin_is_where_the_loop_loses_stability(
    marker_offset: float | None,
) -> None:
    loops = axis_loops(
        json.loads(GAINS.read_text()), load_airframe("x8"), marker_offset=marker_offset
    )
    for loop in loops:
        margin = loop.delay_margin()
        assert loop.stable(margin - 1e-4) and not loop.stable(margin + 1e-4)
        fc, pm = loop.crossover()
        assert abs(loop.loop_gain(np.array([fc]))[0]) == pytest.approx(1.0, rel=1e-3)
        # the phase margin over the crossover frequency is the first-order estimate of the same margin
        assert math.radians(pm) / (2 * math.pi * fc) == pytest.approx(margin, rel=0.15)
        frequency, zeta = loop.fast_mode(margin + 1e-4)
        assert zeta < 0 < frequency
