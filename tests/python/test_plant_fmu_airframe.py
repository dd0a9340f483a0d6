"""The plant FMU of another airframe (``python -m sim.plant_fmu.build --airframe quad``): its own motor count in the
interface, the airframe's vehicle inside (it hovers on its own hover thrust)."""

from __future__ import annotations

from pathlib import Path

import fmpy
import pytest
from fmpy.validation import validate_fmu

from sim.airframe import load_airframe
from sim.plant_fmu.build import build


def test_the_quad_plant_fmu_has_four_thrust_inputs_and_hovers(tmp_path: Path) -> None:
    fmu = build(tmp_path / "X8Plant-quad.fmu", "quad")
    assert validate_fmu(str(fmu)) == []
    md = fmpy.read_model_description(str(fmu))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == [f"motor.thrust[{i}]" for i in range(1, 5)]
    assert "quad airframe (4 motors" in (md.description or "")
    quad = load_airframe("quad")
    start = {
        v.name: float(v.start) for v in md.modelVariables if v.causality == "input"
    }
    assert list(start.values()) == pytest.approx([quad.mass * 9.80665 / 4] * 4)
    out = fmpy.simulate_fmu(
        str(fmu), stop_time=0.5, step_size=0.005, output_interval=0.005
    )
    # the start thrusts carry the quad's weight, not the X8's: it stays where its file says it starts
    assert out["pos.z"][0] == pytest.approx(quad.initial_marker_position[2])
    assert abs(out["pos.z"][-1] - out["pos.z"][0]) < 1e-6


def test_an_unknown_airframe_is_refused_before_packaging(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown airframe 'hexa'; known: "):
        build(tmp_path / "x.fmu", "hexa")
    assert not (tmp_path / "x.fmu").exists()
