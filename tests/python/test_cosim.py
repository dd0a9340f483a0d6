"""Short co-simulations with the real FMU (build/FunnelMRAC.fmu) and the real exudyn plant.

Each run is ≤ 1 s of simulated time (200 steps), so the whole file takes a few seconds.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest

from sim.plant.airframe import load_airframe
from sim.plant.vehicle import PayloadParams, VehicleParams
from sim.report.results import thrust_band
from sim.run.config import Condition, ControllerName, RunConfig
from sim.run.fmu_slave import FmuError
from sim.run.log import PLANT_COLUMNS
from sim.run.master import (
    LOOP_PARTS,
    RunResult,
    SimulationDiverged,
    gains_loaded,
    measurement_inputs,
    run_mission,
    thrust_names,
)

THRUST_MIN, THRUST_MAX = thrust_band(load_airframe("x8"))
"""The X8's per-motor thrust band, N."""

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"
WEIGHT = VehicleParams().weight
PAYLOAD_WEIGHT = PayloadParams().total_mass * VehicleParams().gravity

THRUST_NAMES = thrust_names(8)
FMU_OUTPUTS = (
    *THRUST_NAMES,
    *(f"motor.requested[{i}]" for i in range(1, 9)),
    *(f"motor.command[{i}]" for i in range(1, 9)),
    "u.thrust",
    "ref.pos.z",
    "user.pos.z",
    "error.norm",
    "error.user_norm",
    "funnel.weighted_error",
    "funnel.diameter",
    "funnel.eta",
    "funnel.H",
    "funnel.case",
)


@pytest.fixture(scope="module")
def fmu() -> Path:
    if not FMU.is_file():
        pytest.fail(f"{FMU} is missing: run `make fmu` first", pytrace=False)
    return FMU


def _fly(fmu: Path, out: Path, config: RunConfig) -> RunResult:
    return run_mission(config, fmu_path=fmu, out_dir=out, progress=False)


def _csv(path: Path) -> dict[str, np.ndarray]:
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(header)}


@pytest.mark.parametrize("controller", ["funnel", "classical", "baseline"])
@pytest.mark.parametrize("condition", ["nominal", "offnominal"])
def test_two_seconds_of_the_mission(
    fmu: Path, tmp_path: Path, condition: Condition, controller: ControllerName
) -> None:
    result = _fly(fmu, tmp_path, RunConfig(condition, controller, duration=2.0))
    assert result.csv_path == tmp_path / condition / f"{controller}.csv"
    cols = _csv(result.csv_path)
    for name in (*PLANT_COLUMNS, *FMU_OUTPUTS):
        assert name in cols, f"column {name} missing from {result.csv_path.name}"
    n = 400
    assert cols["time"].size == n
    np.testing.assert_allclose(cols["time"], np.arange(n) * 0.005, atol=1e-12)

    payload_cols = {
        "plant.ball.x",
        "plant.ball.y",
        "plant.ball.z",
        "plant.rope.tension",
        "plant.rope.stretch",
    }
    for name, values in cols.items():
        if name in payload_cols and condition == "nominal":
            assert np.isnan(values).all(), f"{name} logged without a payload"
        else:
            assert np.isfinite(values).all(), f"{name} has non-finite values"

    # The vehicle climbs toward the first waypoint (1.8 m up at 1.2 s) and stays level-ish.
    z0, z1 = cols["plant.pos.z"][0], cols["plant.pos.z"][-1]
    assert z1 < z0 - 0.2, f"did not lift: z {z0:.3f} -> {z1:.3f} m (NED)"
    assert (
        np.abs(cols["plant.euler.roll"]).max() < 0.5
        and np.abs(cols["plant.euler.pitch"]).max() < 0.5
    )
    # Hover-ish thrust: the controller carries the vehicle (and, unaware, the payload) plus the climb.
    carried = WEIGHT + (PAYLOAD_WEIGHT if condition == "offnominal" else 0.0)
    applied = np.column_stack([cols[t] for t in THRUST_NAMES])
    total = applied.sum(axis=1)
    assert 0.7 * carried < total[40:].mean() < 1.6 * carried
    assert applied.min() >= THRUST_MIN - 1e-9 and applied.max() <= THRUST_MAX + 1e-9
    np.testing.assert_allclose(
        cols["u.thrust"][40:].mean(), total[40:].mean(), rtol=0.1
    )  # the mixer distributes u1 (saturation aside)
    if controller == "funnel":
        assert cols["funnel.H"].min() > 0.0
        assert (cols["funnel.weighted_error"] < cols["funnel.diameter"]).all()
    if condition == "offnominal":
        assert cols["plant.rope.tension"].mean() == pytest.approx(
            PAYLOAD_WEIGHT, rel=0.3
        )

    meta = json.loads(result.json_path.read_text())
    assert meta["diverged"] is False and meta["steps_completed"] == n
    assert meta["fmu"]["parameters"]["controller"] == controller
    assert set(meta["wall_time"]["shares_of_loop"]) == set(LOOP_PARTS)
    assert meta["wall_time"]["total"] > 0 and meta["real_time_factor"] > 0
    assert meta["versions"]["exudyn"] and meta["versions"]["fmpy"]
    assert len(meta["initial_thrust"]) == 8


def test_error_bound_stops_the_run_naming_time_and_cause(
    fmu: Path, tmp_path: Path
) -> None:
    with pytest.raises(SimulationDiverged) as exc:
        _fly(
            fmu,
            tmp_path,
            RunConfig("nominal", "funnel", duration=1.0, max_error_norm=0.05),
        )
    err = exc.value
    assert err.cause == "error_bound"
    assert f"t = {err.time:.4f} s" in str(err) and "error.norm" in str(err)
    assert 0.0 <= err.time < 1.0
    assert err.csv_path is not None and err.csv_path.is_file()
    cols = _csv(err.csv_path)
    # every step up to and including the stopping one
    assert cols["time"].size == round(err.time / 0.005) + 1
    assert np.isfinite(cols["error.norm"]).all()
    meta = json.loads(err.csv_path.with_suffix(".json").read_text())
    assert meta["diverged"] is True
    assert meta["divergence"]["cause"] == "error_bound"
    assert meta["divergence"]["time"] == err.time


def test_plant_divergence_keeps_the_partial_log(fmu: Path, tmp_path: Path) -> None:
    # The hanging ball strains the reference rope by ≈ 2e-5; a bound of 1e-7 is crossed at the first step.
    with pytest.raises(SimulationDiverged) as exc:
        _fly(
            fmu,
            tmp_path,
            RunConfig("offnominal", "classical", duration=1.0, max_rope_strain=1e-7),
        )
    err = exc.value
    assert err.cause == "rope_overstretch"
    assert "diverged at t =" in str(err) and "strain" in str(err)
    assert err.csv_path is not None and _csv(err.csv_path)["time"].size >= 1
    meta = json.loads(err.csv_path.with_suffix(".json").read_text())
    assert meta["diverged"] is True and meta["plant_loop"] == "run"


def test_a_bad_fmu_parameter_is_refused_with_its_name(
    fmu: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.INFO)
    stale = tmp_path / "nominal" / "funnel.csv"
    stale.parent.mkdir(parents=True)
    stale.write_text("time\n0\n")  # an older run's result must not survive a failed one
    with pytest.raises(FmuError) as exc:
        _fly(
            fmu,
            tmp_path,
            RunConfig(
                "nominal",
                "funnel",
                duration=1.0,
                fmu_parameters={"funnel.delta1": -1.0},
            ),
        )
    assert "delta1" in str(exc.value)
    # the FMU's own log message reached Python logging
    assert any(
        r.name == "sim.fmu" and "delta1" in r.getMessage() for r in caplog.records
    )
    assert not (
        tmp_path / "nominal" / "funnel.csv"
    ).exists()  # nothing was flown, nothing pretends to be


def test_unknown_parameter_is_refused_before_flying(fmu: Path, tmp_path: Path) -> None:
    with pytest.raises(KeyError, match=r"funnel\.nonsense"):
        _fly(
            fmu,
            tmp_path,
            RunConfig(
                "nominal",
                "funnel",
                duration=1.0,
                fmu_parameters={"funnel.nonsense": 1.0},
            ),
        )


def test_the_master_feeds_every_measurement_input(fmu: Path) -> None:
    from sim.run.fmu_slave import FmuSlave

    with FmuSlave(fmu) as slave:
        inputs = slave.names("input", ("Real",))
    measured = measurement_inputs(inputs)
    # every input but the external reference's (cmd.*), as many as the plant state packs
    assert measured == tuple(n for n in inputs if not n.startswith("cmd."))
    assert len(measured) == 13
    with pytest.raises(ValueError, match=r"no inputs quat\.\*"):
        measurement_inputs(n for n in inputs if not n.startswith("quat."))


@pytest.mark.parametrize("own", [True, False])
def test_the_run_records_the_gains_the_fmu_reports_it_loaded(
    fmu: Path, own: bool
) -> None:
    from sim.run.fmu_slave import FmuSlave

    shipped = REPO / "config/gains/classical.json"
    with FmuSlave(fmu) as template:
        slave = template.sibling("classical")
        slave.instantiate()
        slave.setup_experiment(0.0, 1.0)
        slave.set_parameters(
            {"controller": "classical", "gains_file": "" if own else str(shipped)}
        )
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        got = gains_loaded(slave)
        slave.close()
        assert Path(str(template._unzip_dir)).is_dir(), (
            "the sibling left the extraction to its template"
        )
    # the FMU's own resource archive-relative (the same in every run), a file of the user's as the FMU resolved it
    assert got.source == ("resources/gains/classical.json" if own else str(shipped))
    assert got.values == json.loads(shipped.read_text())


def test_sim_all_end_to_end(
    fmu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`python -m sim all` on a short horizon: six runs, the report, exit 0 although claims fail."""
    from sim import cli

    code = cli.main(
        [
            "all",
            "--duration",
            "0.25",
            "--fmu",
            str(fmu),
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == cli.EXIT_OK
    out = capsys.readouterr().out
    assert f"summary: {tmp_path / 'summary.json'}" in out
    assert f"figures: {tmp_path / 'figures'}/" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert len(summary["runs"]) == 6 and summary["missing_runs"] == []
    assert all(
        r["samples"] == 50 and not r["diverged"] for r in summary["runs"].values()
    )
    assert summary["shared_gains"]["identical"] is True
    # 0.25 s ends before the 2 s cut: C3 cannot be decided and therefore does not hold
    assert summary["claims"]["C3"]["holds"] is False
    assert "ends before" in summary["claims"]["C3"]["reason"]
    assert len(list((tmp_path / "figures").glob("*.png"))) == 6


def test_sim_run_exits_3_when_the_run_diverges(
    fmu: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    caplog: pytest.LogCaptureFixture,
) -> None:
    from dataclasses import replace

    from sim import cli

    real_config = cli._config
    monkeypatch.setattr(
        cli, "_config", lambda *a: replace(real_config(*a), max_error_norm=0.05)
    )
    argv = [
        "run",
        "--condition",
        "nominal",
        "--controller",
        "classical",
        "--duration",
        "1",
    ]
    code = cli.main([*argv, "--fmu", str(fmu), "--out", str(tmp_path), "--no-progress"])
    assert code == cli.EXIT_DIVERGED
    assert (
        "nominal/classical diverged at t =" in caplog.text
        and "error_bound" in caplog.text
    )
    assert (tmp_path / "nominal" / "classical.csv").is_file()


def test_fmu_messages_reach_the_instance_that_logged_them(fmu: Path) -> None:
    """fmpy's logger proxy is one C global; the wrapper's router must still keep two instances apart."""
    from sim.run.fmu_slave import FmuSlave

    with (
        FmuSlave(fmu, instance_name="good") as good,
        FmuSlave(fmu, instance_name="bad") as bad,
    ):
        # "bad" first: a proxy that only knew the last instance would hand bad's messages to "good"
        for slave in (bad, good):
            slave.instantiate(logging_on=True)
            slave.setup_experiment(0.0, 1.0)
        bad.set_parameters({"funnel.delta1": -1.0})
        good.enter_initialization_mode()
        bad.enter_initialization_mode()
        good.exit_initialization_mode()
        with pytest.raises(FmuError, match="delta1"):
            bad.exit_initialization_mode()
        assert any("delta1" in m for m in bad.messages)
        assert not any("delta1" in m for m in good.messages)
        assert good.messages  # the good instance logged its own events
