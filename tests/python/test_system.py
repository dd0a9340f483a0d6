"""build/FunnelMRAC-X8.ssp (``make ssp``): it validates, loads in libcosim and fmpy and flies 0.5 s in both."""

from __future__ import annotations

import json
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sim import cli
from sim.run.config import PAPER_RUNS, RunConfig
from sim.system.engines import (
    EngineRun,
    first_departure,
    flight_divergence,
    fly,
    fly_master,
    loop_metrics,
    max_position_difference,
)
from sim.system.ssp import DEFAULT_SSP, bound_latency, run_ssp, validate_ssp

SSP = DEFAULT_SSP


@pytest.fixture(scope="module")
def ssp() -> Path:
    if not SSP.is_file():
        pytest.fail(f"{SSP} is missing: run `make ssp`", pytrace=False)
    return SSP


def test_ssp_validates_and_holds_both_fmus_and_every_paper_run(ssp: Path) -> None:
    ssds = validate_ssp(ssp)
    runs = (
        "nominal-funnel",
        "nominal-classical",
        "offnominal-funnel",
        "offnominal-classical",
    )
    assert sorted(ssds) == sorted(
        ["SystemStructure.ssd", *(f"{r}{s}.ssd" for r in runs for s in ("", "-jacobi"))]
    )
    names = zipfile.ZipFile(ssp).namelist()
    assert (
        "resources/FunnelMRAC.fmu" in names and "resources/MultirotorPlant.fmu" in names
    )
    text = zipfile.ZipFile(ssp).read("offnominal-classical.ssd").decode()
    assert text.count("<ssd:Connection ") == 8 + 13
    assert 'name="payload"' in text and "gains/classical.json" in text
    assert 'name="latency"' not in text  # the Gauss-Seidel variant: no delay to declare


def test_the_jacobi_variants_declare_one_step_of_latency(
    ssp: Path, tmp_path: Path
) -> None:
    for condition, controller in PAPER_RUNS:
        plain = run_ssp(ssp, condition, controller, tmp_path)
        jacobi = run_ssp(ssp, condition, controller, tmp_path, jacobi=True)
        assert bound_latency(plain) == 0.0
        assert bound_latency(jacobi) == 0.005
        text = zipfile.ZipFile(jacobi).read("SystemStructure.ssd").decode()
        assert f"gains/{controller}.json" in text and "Jacobi exchange" in text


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


def test_the_jacobi_engines_are_the_master_with_one_tick_of_actuator_delay(
    ssp: Path, tmp_path: Path
) -> None:
    """libcosim and fmpy exchange after every FMU has stepped: the plant flies [t_k, t_k + h] with u_(k−1) (u_0
    first), which is the master's actuator_delay = h; on time, the master departs from them at once."""
    delayed = RunConfig(
        condition="nominal", controller="funnel", duration=0.5, actuator_delay=0.005
    )
    master = fly_master(delayed, tmp_path / "master")
    on_time = fly_master(replace(delayed, actuator_delay=0.0), tmp_path / "on-time")
    for engine in ("libcosim", "fmpy"):
        jacobi = fly(engine, ssp, delayed, tmp_path, compensate=False)
        assert jacobi.latency == 0.0
        assert max_position_difference(jacobi, master) < 1e-9
        assert first_departure(jacobi, on_time, 1e-9) <= 0.02


def test_the_declared_latency_restores_the_funnel_in_a_jacobi_engine(
    ssp: Path, tmp_path: Path
) -> None:
    """fmpy (Jacobi), nominal funnel, 1.5 s: without the -jacobi variant's latency the roll loop's limit cycle has
    set in (docs/latency.md) and C5 breaks; with it the run tracks like the master's."""
    config = RunConfig(condition="nominal", controller="funnel", duration=1.5)
    m = fly_master(config, tmp_path / "m")
    master = loop_metrics("funnel", m.times, m.positions, m.extra)
    assert master.rms_e == pytest.approx(master.rms_controller_e, rel=1e-9)
    late = fly("fmpy", ssp, config, tmp_path, compensate=False)
    lost = loop_metrics("funnel", late.times, late.positions, late.extra, 0.005)
    assert lost.rms_e > 2.0 * master.rms_e and lost.c5_held is False
    compensated = fly("fmpy", ssp, config, tmp_path)
    assert compensated.latency == 0.005
    flown = loop_metrics(
        "funnel", compensated.times, compensated.positions, compensated.extra, 0.005
    )
    assert flown.rms_e == pytest.approx(master.rms_e, rel=0.2) and flown.c5_held


def test_an_engine_flight_past_the_masters_bounds_is_flagged() -> None:
    config = RunConfig(condition="nominal", controller="funnel", duration=0.02)
    times = np.arange(5, dtype=float) * config.step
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
    assert [r["latency_declared_s"] for r in rows] == [0.0, 0.005]
    assert rows[1]["c5_held"] and 0.5 < rows[1]["rms_vs_master"] < 2.0
    # engine, run, step (ms), latency declared (ms), completed, still a flight
    assert (
        "| libcosim | nominal/funnel | 5 | 5 | yes | yes |"
        in (tmp_path / "system" / "table.md").read_text()
    )


def test_a_shorter_step_flies_a_copy_of_the_ssp_rewritten_for_it(
    ssp: Path, tmp_path: Path
) -> None:
    """The macro-step route: at h = 2.5 ms the controller ticks and the plant steps at 2.5 ms, the Jacobi delay
    is 2.5 ms, and the master it is compared with flies the same step."""
    status = cli.main(
        ["system", "--engine", "libcosim", "--condition", "nominal", "--controller", "classical",
         "--duration", "0.05", "--step", "0.0025", "--compensation", "off", "--out", str(tmp_path)]
    )  # fmt: skip
    assert status == 0
    rows = json.loads((tmp_path / "system" / "table.json").read_text())
    assert [(r["engine"], r["step_s"], r["latency_declared_s"]) for r in rows] == [
        ("master", 0.0025, 0.0),
        ("libcosim", 0.0025, 0.0),
    ]
    assert rows[1]["duration"] == pytest.approx(0.05)
    assert 0.0 < rows[1]["max_position_difference_m"] < 1e-3


def test_stock_fmpy_simulate_ssp_cannot_start_this_loop(ssp: Path) -> None:
    """Why sim.system.engines drives fmpy.ssp's primitives itself: simulate_ssp starts every connector at 0.0, so the
    controller's first fmi2DoStep sees the quaternion (0, 0, 0, 0) and returns fmi2Error. If a later fmpy fixes
    this, this test fails and sim.system.engines can fall back to simulate_ssp."""
    from fmpy.fmi1 import FMICallException
    from fmpy.ssp.simulation import simulate_ssp

    with pytest.raises(FMICallException, match="fmi2DoStep"):
        simulate_ssp(str(ssp), stop_time=0.01, step_size=0.005)
