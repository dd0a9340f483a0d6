"""Airframe files: the shipped ones load, bad ones are refused with the file and the field named, before anything
runs (no plant, no FMU, no results directory); overrides change the plant only."""

from __future__ import annotations

import json
import math
import subprocess
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sim import cli
from sim.campaign.scenario import Scenario, ScenarioError
from sim.plant import airframe
from sim.plant.airframe import (
    AirframeError,
    CheckerError,
    airframe_path,
    known_airframes,
    load_airframe,
)
from sim.plant.vehicle import VehicleParams
from sim.run.config import RunConfig
from sim.run.master import build_plant

X8_FILE = Path(__file__).resolve().parents[2] / "config" / "airframes" / "x8.json"


def _x8() -> dict[str, Any]:
    doc: dict[str, Any] = json.loads(X8_FILE.read_text())
    return doc


def _write(tmp_path: Path, doc: dict[str, Any]) -> Path:
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    return p


def test_the_shipped_airframes_load() -> None:
    assert {"x8", "quad"} <= set(known_airframes())
    x8, quad = load_airframe("x8"), load_airframe("quad")
    assert (x8.n_motors, quad.n_motors) == (8, 4)
    # the X8 file is the plant's default vehicle, number for number
    assert VehicleParams.from_airframe(x8) == VehicleParams()
    assert VehicleParams.from_airframe(quad).mass == pytest.approx(1.05748)


@pytest.mark.parametrize("name", ["x8", "quad"])
def test_the_plant_flies_the_files_numbers_bit_for_bit(name: str) -> None:
    """The checker's normalized airframe carries each number of the file as Python reads it (the plant's
    numbers did not move when the checks moved to the core)."""
    raw = json.loads(airframe_path(name).read_text())
    loaded = asdict(load_airframe(name))
    for key in raw.keys() - {"source"}:
        # through JSON: tuples become lists, and == on floats is exact
        assert json.loads(json.dumps(loaded[key])) == raw[key], key


def _counting_checker(monkeypatch: pytest.MonkeyPatch) -> list[list[str]]:
    calls: list[list[str]] = []
    run = subprocess.run

    def counted(args: list[str], **kwargs: Any) -> Any:
        calls.append(args)
        return run(args, **kwargs)

    # sim.plant.airframe calls subprocess.run through the module: patching the module's attribute counts its calls
    monkeypatch.setattr(subprocess, "run", counted)
    return calls


def test_each_document_is_checked_once_per_process(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    doc = _x8()
    doc["description"] = f"a copy in {tmp_path}"  # bytes no earlier test checked
    path = _write(tmp_path, doc)
    calls = _counting_checker(monkeypatch)
    first, again = load_airframe(str(path)), load_airframe(str(path))
    assert first == again and len(calls) == 1
    heavier = load_airframe(str(path), {"mass": 2.5})
    assert heavier.mass == 2.5 and len(calls) == 2
    assert calls[1][-3:] == ["--set", "mass=2.5", "--json"]
    load_airframe(str(path), {"mass": 2.5})
    assert len(calls) == 2


def test_a_missing_checker_says_how_to_build_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    doc = _x8()
    doc["description"] = f"unchecked in {tmp_path}"
    path = _write(tmp_path, doc)
    monkeypatch.setattr(airframe, "BUILT_PROGRAM", tmp_path / "funnel-mrac")
    monkeypatch.delenv(airframe.PROGRAM_ENV, raising=False)
    airframe.program.cache_clear()
    try:
        with pytest.raises(CheckerError, match=r"is not built.*`make funnel-mrac`"):
            load_airframe(str(path))
        monkeypatch.setenv(airframe.PROGRAM_ENV, str(tmp_path / "elsewhere"))
        with pytest.raises(
            CheckerError, match=r"FUNNEL_MRAC_CLI=.* is not an executable"
        ):
            load_airframe(str(path))
        load_airframe("x8")  # checked earlier in this process: no checker needed
    finally:
        airframe.program.cache_clear()


def _spin0(d: dict[str, Any]) -> None:
    d["motors"][2]["spin"] = 0


def _no_mass(d: dict[str, Any]) -> None:
    del d["mass"]


def _typo(d: dict[str, Any]) -> None:
    d["mas"] = 2.0


def _nan_mass(d: dict[str, Any]) -> None:
    d["mass"] = math.nan


def _max_below_min(d: dict[str, Any]) -> None:
    d["motors"][1]["thrust_max"] = 0.5


def _asymmetric(d: dict[str, Any]) -> None:
    d["inertia"][0][1] = 1e-3


def _not_pd(d: dict[str, Any]) -> None:
    d["inertia"][2][2] = -0.01


def _same_spin(d: dict[str, Any]) -> None:
    for m in d["motors"]:
        m["spin"] = 1


def _efficiency(d: dict[str, Any]) -> None:
    d["motors"][5]["efficiency"] = 1.5


def _short_position(d: dict[str, Any]) -> None:
    d["motors"][0]["position"] = [0.1]


def _three_motors(d: dict[str, Any]) -> None:
    d["motors"] = d["motors"][:3]


# The core's messages (src/airframe.rs, through `funnel-mrac check-airframe`): `JSON path`: rule.
BAD: list[tuple[str, Any, str]] = [
    ("spin", _spin0, "`motors[2].spin`: must be +1 (counter-clockwise) or -1 (clockwise), got 0"),
    ("missing", _no_mass, "`mass`: is missing from the airframe file"),
    ("unknown", _typo, "`mas`: unknown field `mas`, expected one of `name`, `description`"),
    ("non-finite", _nan_mass, "`mass`: invalid JSON at line 1"),
    ("limits", _max_below_min, "`motors[1].thrust_max`: must be > thrust_min (0.6275), got 0.5"),
    ("asymmetric", _asymmetric, "`inertia`: must be symmetric"),
    ("not positive definite", _not_pd, "`inertia`: must be positive definite"),
    ("no yaw", _same_spin, "`motors`: the layout cannot produce an independent yaw moment"),
    ("efficiency", _efficiency, "`motors[5].efficiency`: must be within [0, 1] (1 = healthy), got 1.5"),
    ("vector", _short_position, "`motors[0].position`: invalid length 1, expected an array of length 2"),
    ("count", _three_motors, "`motors`: must list 4 to 12 motors, got 3"),
]  # fmt: skip


@pytest.mark.parametrize(("case", "breaks", "message"), BAD, ids=[b[0] for b in BAD])
def test_a_bad_airframe_file_is_refused_naming_the_file_and_the_field(
    tmp_path: Path, case: str, breaks: Any, message: str
) -> None:
    doc = _x8()
    breaks(doc)
    path = _write(tmp_path, doc)
    with pytest.raises(AirframeError) as info:
        load_airframe(str(path))
    assert str(info.value).startswith(f"{path}: ")
    assert message in str(info.value)


def test_a_bad_airframe_is_refused_before_anything_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = _x8()
    _spin0(doc)
    path = _write(tmp_path, doc)
    out = tmp_path / "results"
    argv = ["run", "--condition", "nominal", "--controller", "funnel", "--airframe"]
    with pytest.raises(SystemExit) as info:
        cli.main([*argv, str(path), "--out", str(out), "--no-progress"])
    assert info.value.code == cli.EXIT_USAGE
    assert (
        "`motors[2].spin`: must be +1 (counter-clockwise) or -1 (clockwise), got 0"
        in (capsys.readouterr().err)
    )
    assert not out.exists()  # nothing flew, nothing was written
    with pytest.raises(AirframeError, match=r"motors\[2\]\.spin"):
        RunConfig(condition="nominal", controller="funnel", airframe=str(path))


def test_an_unknown_airframe_name_lists_the_known_ones(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["all", "--airframe", "hexa", "--no-progress"]
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "unknown airframe 'hexa'; known: " in err
    for name in known_airframes():
        assert name in err


def test_overrides_change_the_plant_and_are_checked() -> None:
    base = load_airframe("quad")
    af = load_airframe(
        "quad", {"mass": 1.5, "inertia_scale": 2.0, "motors[3].efficiency": 0.0}
    )
    assert af.mass == 1.5 and af.motors[3].efficiency == 0.0
    np.testing.assert_array_equal(np.array(af.inertia), 2.0 * np.array(base.inertia))
    with pytest.raises(AirframeError, match=r"`motors` has 4 entries \(0\.\.3\)"):
        load_airframe("quad", {"motors[4].efficiency": 0.5})
    with pytest.raises(AirframeError, match="there is no field `masss`"):
        load_airframe("quad", {"masss": 1.0})
    with pytest.raises(
        AirframeError, match=r"with the overrides .*`mass`: must be > 0"
    ):
        load_airframe("x8", {"mass": -1.0})
    with pytest.raises(AirframeError, match='must be a number, got "True"'):
        load_airframe("x8", {"mass": True})


def test_the_plant_is_built_from_the_runs_airframe() -> None:
    config = RunConfig(
        condition="nominal",
        controller="funnel",
        airframe="quad",
        airframe_overrides={"motors[0].efficiency": 0.5},
    )
    plant = build_plant(config)
    assert plant.n_motors == 4 and plant.vehicle.airframe == "quad"
    assert plant.efficiency == (0.5, 1.0, 1.0, 1.0)
    with pytest.raises(
        ValueError, match=r"thrusts must be 4 numbers \(N, motors 1\.\.4\)"
    ):
        plant.step([2.6] * 8)


def test_a_campaign_scenario_flies_its_airframe_with_plant_only_changes() -> None:
    sc = Scenario(airframe="quad", mass_scale=1.2, inertia_scale=0.5)
    config = sc.mission_config("funnel")
    assert config.airframe == "quad"
    assert config.airframe_overrides == {
        "mass": pytest.approx(1.2 * 1.05748),
        "inertia_scale": 0.5,
    }
    assert "airframe" not in config.parameters()  # the controller is not told
    with pytest.raises(ScenarioError, match="airframe 'quad' has 4 motors"):
        Scenario(airframe="quad", motor_fault_index=5)
    # defaults stay out of the scenario's dict: ids of campaigns written before airframes are unchanged
    assert "airframe" not in Scenario().identity()
    assert Scenario().as_dict()["airframe"] == "x8"


def test_the_fmu_of_another_airframe_is_refused_before_any_run(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    x8_fmu = Path(__file__).resolve().parents[2] / "build" / "FunnelMRAC.fmu"
    if not x8_fmu.is_file():
        pytest.fail(f"{x8_fmu} is missing: run `make fmu` first", pytrace=False)
    out = tmp_path / "results"
    argv = ["all", "--airframe", "quad", "--out", str(out), "--no-progress"]
    assert cli.main([*argv, "--fmu", str(x8_fmu)]) == cli.EXIT_SOFTWARE
    assert "has 8 motor.thrust outputs but airframe 'quad' has 4 motors" in caplog.text
    assert "make fmu AIRFRAME=quad" in caplog.text
    caplog.clear()
    missing = tmp_path / "FunnelMRAC-quad.fmu"
    assert cli.main([*argv, "--fmu", str(missing)]) == cli.EXIT_SOFTWARE
    assert f"{missing} not found" in caplog.text
    assert "`make fmu AIRFRAME=quad`" in caplog.text
    assert not out.exists()
