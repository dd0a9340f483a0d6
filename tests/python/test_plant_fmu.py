"""MultirotorPlant.fmu (``make plant-fmu``): it validates, flies 1 s under fmpy, refuses bad parameters, reports
divergence."""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

PLANT_FMU = Path("build/MultirotorPlant.fmu")
HOVER = 2.025 * 9.80665 / 8.0  # N per motor, the X8 alone


@pytest.fixture(scope="module")
def plant_fmu() -> Path:
    if not PLANT_FMU.is_file():
        pytest.fail(f"{PLANT_FMU} is missing: run `make plant-fmu`", pytrace=False)
    return PLANT_FMU


def _simulate(
    fmu: Path, stop: float, start_values: dict[str, object], log: list[str]
) -> np.ndarray:
    def logger(
        _env: object, _name: bytes, status: int, _cat: bytes, msg: bytes
    ) -> None:
        log.append(f"{status}: {msg.decode(errors='replace')}")

    return fmpy.simulate_fmu(
        str(fmu),
        stop_time=stop,
        step_size=0.005,
        output_interval=0.005,
        start_values=start_values,
        logger=logger,
        debug_logging=True,
    )


def test_plant_fmu_validates(plant_fmu: Path) -> None:
    assert validate_fmu(str(plant_fmu)) == []
    md = fmpy.read_model_description(str(plant_fmu))
    by_name = {v.name: v for v in md.modelVariables}
    for name in (
        *(f"motor.thrust[{i}]" for i in range(1, 9)),
        "pos.z",
        "quat.w",
        "omega.x",
        "ball.z",
        "rope.tension",
    ):
        assert name in by_name, name
    assert by_name["motor.thrust[1]"].causality == "input"
    assert by_name["pos.z"].unit == "m" and by_name["rope.tension"].unit == "N"
    assert by_name["payload.ball_mass"].causality == "parameter"


def test_plant_fmu_hovers_one_second_without_and_falls_with_payload(
    plant_fmu: Path,
) -> None:
    log: list[str] = []
    alone = _simulate(plant_fmu, 1.0, {}, log)
    assert alone["time"][-1] == pytest.approx(1.0)
    # The thrust start values carry the X8's weight exactly: it stays where it started.
    assert abs(alone["pos.z"][-1] - alone["pos.z"][0]) < 1e-6
    assert alone["quat.w"][-1] == pytest.approx(1.0, abs=1e-9)

    loaded = _simulate(plant_fmu, 1.0, {"payload": True}, log)
    assert loaded["time"][-1] == pytest.approx(1.0)
    drop = loaded["pos.z"][-1] - loaded["pos.z"][0]
    # 0.55 kg more than the thrust carries: a ≈ 0.55 g / 2.575 → ≈ 1 m down (NED +z) in 1 s
    assert 0.5 < drop < 1.5, drop
    assert loaded["ball.z"][-1] > loaded["pos.z"][-1]
    assert 3.0 < loaded["rope.tension"][0] < 8.0  # the hanging ball (0.53 kg) plus rope
    assert not any(line.startswith(("3", "4")) for line in log), log


def test_plant_fmu_refuses_a_bad_parameter_naming_it(plant_fmu: Path) -> None:
    log: list[str] = []
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode"):
        _simulate(plant_fmu, 0.1, {"payload": True, "payload.ball_mass": -1.0}, log)
    assert any("payload.ball_mass" in line and "> 0" in line for line in log), log


def test_plant_fmu_reports_a_diverging_step_with_time_and_cause(
    plant_fmu: Path,
) -> None:
    log: list[str] = []
    # A rope softened 1e4× stretches far beyond max_rope_strain within the first step.
    result = _simulate(
        plant_fmu,
        0.5,
        {"payload": True, "payload.youngs_modulus": 2e5, "max_rope_strain": 1e-5},
        log,
    )
    assert result["time"][-1] < 0.5  # fmi2Discard: fmpy stopped the run there
    errors = [line for line in log if line.startswith("3:")]
    assert errors and "diverged at t = 0.005 s" in errors[0], log
    assert "rope_overstretch" in errors[0]


_SHADOW_CHECK = """
import multiprocessing, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

def campaign_importable():
    import sim.campaign  # noqa: F401
    return sys.modules["sim"].__file__

if __name__ == "__main__":
    fmu = sys.argv[1]
    md = read_model_description(fmu)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
    slave.instantiate()
    slave.freeInstance()
    # a fresh interpreter with this one's sys.path, as a Dask worker gets it
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        print(pool.apply(campaign_importable))
"""


def test_loading_the_plant_fmu_does_not_shadow_the_sim_package(
    plant_fmu: Path, tmp_path: Path
) -> None:
    """pythonfmu leaves the FMU's resources/ first on sys.path: its copy of the plant modules must not be a
    package named ``sim``, or processes started afterwards import it instead of this project's."""
    import subprocess
    import sys

    script = tmp_path / "check.py"
    script.write_text(_SHADOW_CHECK)
    run = subprocess.run(
        [sys.executable, str(script), str(plant_fmu.resolve())],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path.cwd(),
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip() == str(Path("sim/__init__.py").resolve())
