"""The plant FMU of another airframe (``python -m sim.system.plant_fmu.build --airframe quad``): its own motor count in
the interface, the airframe's vehicle inside (it hovers on its own hover thrust)."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy.validation import validate_fmu

from sim.plant.airframe import PROGRAM_ENV, load_airframe
from sim.system.plant_fmu.build import build


@pytest.fixture(scope="module")
def quad_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build(tmp_path_factory.mktemp("quad") / "MultirotorPlant-quad.fmu", "quad")


def test_the_quad_plant_fmu_has_four_thrust_inputs_and_hovers(quad_fmu: Path) -> None:
    fmu = quad_fmu
    assert validate_fmu(str(fmu)) == []
    md = fmpy.read_model_description(str(fmu))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == [f"motor.thrust[{i}]" for i in range(1, 5)]
    assert "quad airframe (4 motors" in (md.description or "")
    quad = load_airframe("quad")
    start = {
        v.name: float(str(v.start)) for v in md.modelVariables if v.causality == "input"
    }
    assert list(start.values()) == pytest.approx([quad.mass * 9.80665 / 4] * 4)
    out = fmpy.simulate_fmu(
        str(fmu), stop_time=0.5, step_size=0.005, output_interval=0.005
    )
    # the start thrusts carry the quad's weight, not the X8's: it stays where its file says it starts
    assert out["pos.z"][0] == pytest.approx(quad.initial_marker_position[2])
    assert abs(out["pos.z"][-1] - out["pos.z"][0]) < 1e-6


def test_the_plant_fmu_carries_its_airframe_verdicts_and_needs_no_checker(
    quad_fmu: Path, tmp_path: Path
) -> None:
    """An FMU has no `funnel-mrac` to run: its airframe files come with the checker's verdicts on them."""
    fmu = quad_fmu
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
    verdicts = [n for n in names if n.startswith("resources/config/airframes/checked/")]
    assert len(verdicts) == 2  # the X8 (the plant's default vehicle) and the quad
    assert not any(n.endswith("funnel-mrac") for n in names)
    # a fresh process whose checker cannot run: the FMU must not need it
    env = {**os.environ, PROGRAM_ENV: str(tmp_path / "no-checker")}
    script = (
        "import sys, fmpy; "
        "out = fmpy.simulate_fmu(sys.argv[1], stop_time=0.01, step_size=0.005, output_interval=0.005); "
        "print(len(out))"
    )
    run = subprocess.run(
        [sys.executable, "-c", script, str(fmu)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip() == "3"


def test_an_unknown_airframe_is_refused_before_packaging(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown airframe 'hexa'; known: "):
        build(tmp_path / "x.fmu", "hexa")
    assert not (tmp_path / "x.fmu").exists()
