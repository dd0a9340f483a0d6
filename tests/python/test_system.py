"""build/FunnelMRAC-X8.ssp (``make ssp``): it validates, loads in libcosim and fmpy and flies 0.5 s in both."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from sim import cli
from sim.runs import RunConfig
from sim.system import (
    EngineRun,
    first_departure,
    flight_divergence,
    fly,
    fly_master,
    max_position_difference,
)
from sim.system_ssp import DEFAULT_SSP, validate_ssp

SSP = DEFAULT_SSP


@pytest.fixture(scope="module")
def ssp() -> Path:
    if not SSP.is_file():
        pytest.fail(f"{SSP} is missing: run `make ssp`", pytrace=False)
    return SSP


def test_ssp_validates_and_holds_both_fmus_and_every_paper_run(ssp: Path) -> None:
    ssds = validate_ssp(ssp)
    assert sorted(ssds) == sorted(
        [
            "SystemStructure.ssd",
            "nominal-funnel.ssd",
            "nominal-classical.ssd",
            "offnominal-funnel.ssd",
            "offnominal-classical.ssd",
        ]
    )
    names = zipfile.ZipFile(ssp).namelist()
    assert "resources/FunnelMRAC.fmu" in names and "resources/X8Plant.fmu" in names
    text = zipfile.ZipFile(ssp).read("offnominal-classical.ssd").decode()
    assert text.count("<ssd:Connection ") == 8 + 13
    assert 'name="payload"' in text and "gains/classical.json" in text


def test_fmpy_gauss_seidel_matches_the_master_for_half_a_second(
    ssp: Path, tmp_path: Path
) -> None:
    config = RunConfig(condition="nominal", controller="funnel", duration=0.5)
    master = fly_master(config, tmp_path / "master")
    run = fly("fmpy-gs", ssp, config, tmp_path)
    assert run.completed and len(run.times) == config.n_steps + 1
    assert max_position_difference(run, master) < 1e-6


def test_libcosim_flies_the_classical_offnominal_run_like_fmpy(
    ssp: Path, tmp_path: Path
) -> None:
    """libcosim takes the controller from the String gains_file, fmpy from the Integer controller parameter: the
    same trajectory shows that both applied the run's parameters (funnel would fly differently)."""
    config = RunConfig(condition="offnominal", controller="classical", duration=0.5)
    cosim = fly("libcosim", ssp, config, tmp_path)
    jacobi = fly("fmpy", ssp, config, tmp_path)
    assert cosim.completed and jacobi.completed
    assert len(cosim.times) == config.n_steps + 1
    assert max_position_difference(cosim, jacobi) < 1e-9
    funnel = RunConfig(condition="offnominal", controller="funnel", duration=0.5)
    other = fly("fmpy", ssp, funnel, tmp_path)
    assert max_position_difference(other, jacobi) > 1e-6


def test_the_jacobi_engines_are_one_step_late_against_the_master(
    ssp: Path, tmp_path: Path
) -> None:
    """libcosim and fmpy exchange after every FMU has stepped: the plant flies [t_k, t_k + h] with u_(k-1)."""
    config = RunConfig(condition="nominal", controller="funnel", duration=0.5)
    master = fly_master(config, tmp_path / "master")
    cosim = fly("libcosim", ssp, config, tmp_path)
    assert first_departure(cosim, master, 1e-9) <= 0.02


def test_an_engine_flight_past_the_masters_bounds_is_flagged() -> None:
    config = RunConfig(condition="nominal", controller="funnel", duration=0.02)
    times = np.arange(5) * config.step
    ok = {"error.norm": np.zeros(5), "floor.z": np.zeros(5)}
    run = EngineRun(
        "x", "nominal", "funnel", times, np.zeros((5, 3)), True, 0.0, None, ok
    )
    assert flight_divergence(run, config) is None
    run.extra["error.norm"] = np.array([0.0, 0.0, 60.0, 0.0, 0.0])
    run.extra["floor.z"] = np.array([0.0, 0.0, 0.0, 0.3, 0.3])
    assert flight_divergence(run, config) == "error.norm > 50 at t = 0.010 s"


def test_the_system_subcommand_writes_the_table(ssp: Path, tmp_path: Path) -> None:
    status = cli.main(
        [
            "system",
            "--engine",
            "libcosim",
            "--condition",
            "nominal",
            "--controller",
            "funnel",
            "--duration",
            "0.05",
            "--out",
            str(tmp_path),
        ]
    )
    assert status == 0
    rows = json.loads((tmp_path / "system" / "table.json").read_text())
    assert [r["engine"] for r in rows] == ["master", "libcosim"]
    assert all(r["completed"] for r in rows)
    assert (
        "| libcosim | nominal/funnel | yes | yes |"
        in (tmp_path / "system" / "table.md").read_text()
    )


def test_stock_fmpy_simulate_ssp_cannot_start_this_loop(ssp: Path) -> None:
    """Why sim.system drives fmpy.ssp's primitives itself: simulate_ssp starts every connector at 0.0, so the
    controller's first fmi2DoStep sees the quaternion (0, 0, 0, 0) and returns fmi2Error. If a later fmpy fixes
    this, this test fails and sim.system can fall back to simulate_ssp."""
    from fmpy.fmi1 import FMICallException
    from fmpy.ssp.simulation import simulate_ssp

    with pytest.raises(FMICallException, match="fmi2DoStep"):
        simulate_ssp(str(ssp), stop_time=0.01, step_size=0.005)
