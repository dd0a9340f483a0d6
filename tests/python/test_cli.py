"""``python -m sim``: help, bad input, and the report on fabricated results (no FMU, no plant)."""

from __future__ import annotations

import importlib
import json
import math
import subprocess
import sys
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sim import cli
from sim.plant.airframe import load_airframe
from sim.report.results import RunData, thrust_band
from sim.report.summary import shared_gains_check
from sim.run.config import parse_run_id
from sim.run.log import PLANT_COLUMNS
from sim.run.record import FmuRecord, GainsRecord, RunRecord

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("command", [[], ["run"], ["all"], ["report"], ["animate"]])
def test_help_of_every_command(
    command: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main([*command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: python -m sim")
    if command in (["run"], ["all"]):
        for option in ("--duration", "--step", "--rope-elements", "--out"):
            assert option in out
    if command == ["run"]:
        assert "--condition" in out and "--controller" in out
    if command == ["animate"]:
        for option in ("--out", "--fps", "--speed", "--camera", "--gif"):
            assert option in out


def test_module_entry_point() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "sim", "--help"],
        check=False,
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert "{run,all,report,animate}" in proc.stdout


def test_the_console_script_is_the_command_line() -> None:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    module, _, attr = project["scripts"]["funnel-sim"].partition(":")
    assert getattr(importlib.import_module(module), attr) is cli.main


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (
            ["run", "--condition", "windy", "--controller", "funnel"],
            "invalid choice: 'windy'",
        ),
        (["run", "--condition", "nominal"], "--controller"),
        (
            ["run", "--condition", "nominal", "--controller", "pid"],
            "invalid choice: 'pid'",
        ),
        (["all", "--step", "-0.005"], "step must be a finite number > 0"),
        (["all", "--duration", "abc"], "duration must be a number"),
        (["all", "--rope-elements", "0"], "rope-elements must be >= 1"),
        (["all", "--duration", "0.001", "--step", "0.005"], "shorter than one step"),
        (["all", "--frobnicate"], "unrecognized arguments: --frobnicate"),
        (["fly"], "invalid choice: 'fly'"),
    ],
)
def test_bad_input_is_a_usage_error_naming_it(
    argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == cli.EXIT_USAGE
    assert needle in capsys.readouterr().err


def test_run_without_the_fmu_says_how_to_build_it(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    code = cli.main(
        [
            "run",
            "--condition",
            "nominal",
            "--controller",
            "funnel",
            "--fmu",
            str(tmp_path / "missing.fmu"),
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == cli.EXIT_SOFTWARE
    assert "make fmu" in caplog.text and "missing.fmu" in caplog.text


def test_report_without_runs_is_a_clear_error(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    assert cli.main(["report", "--out", str(tmp_path)]) == cli.EXIT_SOFTWARE
    assert "no runs under" in caplog.text and "python -m sim all" in caplog.text


# ----------------------------------------------------------------------------------------------------------------
# The report on fabricated runs
# ----------------------------------------------------------------------------------------------------------------


def _write_run(
    out: Path,
    run_id: str,
    error: float,
    duration: float = 3.0,
    diverged_at: float | None = None,
    late_saturation: bool = False,
    airframe: str | None = None,
    motors: int = 8,
) -> None:
    """A master-shaped CSV + sidecar: ‖e‖ constant, a circle flown 1 cm off the user path, hover thrust."""
    condition, controller = run_id.split("/")
    h = 0.005
    t = np.arange(round((diverged_at or duration) / h)) * h
    cols: dict[str, np.ndarray] = {c: np.full_like(t, math.nan) for c in PLANT_COLUMNS}
    cols["time"] = t
    user = np.column_stack([np.cos(t), np.sin(t), np.full_like(t, -1.0)])
    for i, a in enumerate("xyz"):
        cols[f"plant.pos.{a}"] = user[:, i] + 0.01
        cols[f"user.pos.{a}"] = user[:, i]
    cols["error.norm"] = np.full_like(t, error)
    cols["error.user_norm"] = np.full_like(t, 2 * error)
    cols["u.thrust"] = np.full_like(t, 19.86)
    for i in range(1, motors + 1):
        req = np.full_like(t, 2.48)
        if late_saturation:
            req[t.size // 2] = 11.0
        cols[f"motor.requested[{i}]"] = req
        cols[f"motor.thrust[{i}]"] = np.clip(req, *thrust_band(load_airframe("x8")))
    funnel = controller == "funnel"
    cols["funnel.diameter"] = np.full_like(t, 0.8 if funnel else 1.0)
    cols["funnel.weighted_error"] = np.full_like(t, error**2 if funnel else 0.0)
    cols["funnel.H"] = cols["funnel.diameter"] - cols["funnel.weighted_error"]
    names = list(cols)
    path = out / condition / f"{controller}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(
        path,
        np.column_stack([cols[n] for n in names]),
        delimiter=",",
        header=",".join(names),
        comments="",
    )
    divergence = (
        {
            "time": diverged_at,
            "cause": "rope_overstretch",
            "detail": "rope end-to-end strain 0.06 exceeds 0.05",
        }
        if diverged_at is not None
        else None
    )
    meta = {
        "run": run_id,
        "diverged": diverged_at is not None,
        "divergence": divergence,
        "simulated_time": float(t.size * h),
        "wall_time": {"total": 1.25, "fmu": 0.2, "plant": 0.9, "logging": 0.1},
        "real_time_factor": float(t.size * h) / 1.25,
    }
    if airframe is not None:
        meta["airframe"] = airframe
    path.with_suffix(".json").write_text(json.dumps(meta))


def test_report_on_fabricated_runs_writes_summary_and_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _write_run(tmp_path, "nominal/funnel", 0.02)
    _write_run(tmp_path, "nominal/classical", 0.04)
    _write_run(tmp_path, "offnominal/funnel", 0.03, late_saturation=True)
    _write_run(tmp_path, "offnominal/classical", 0.3, diverged_at=1.5)
    _write_run(tmp_path, "nominal/baseline", 0.1)

    assert (
        cli.main(["report", "--out", str(tmp_path)]) == cli.EXIT_OK
    )  # failing claims are findings
    out = capsys.readouterr().out
    assert str(tmp_path / "summary.md") in out and str(tmp_path / "figures") in out

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["runs"]) == {
        "nominal/funnel",
        "nominal/classical",
        "offnominal/funnel",
        "offnominal/classical",
        "nominal/baseline",
    }
    assert summary["missing_runs"] == ["offnominal/baseline"]
    nf = summary["runs"]["nominal/funnel"]
    assert nf["error"]["rms"] == pytest.approx(0.02)
    assert nf["wall_time"] == 1.25 and nf["diverged"] is False
    oc = summary["runs"]["offnominal/classical"]
    assert (
        oc["diverged"] is True and oc["samples"] == 300
    )  # metrics up to the divergence
    claims = summary["claims"]
    assert claims["C1"]["holds"] is True
    assert (
        claims["C2"]["holds"] is False and "rope_overstretch" in claims["C2"]["reason"]
    )
    assert claims["C3"]["holds"] is True
    assert (
        claims["C4"]["holds"] is False
        and "offnominal/classical" in claims["C4"]["reason"]
    )
    assert claims["C5"]["holds"] is True

    md = (tmp_path / "summary.md").read_text()
    assert "**C2: DOES NOT HOLD**" in md and "**C1: HOLDS**" in md
    assert "diverged at 1.5 s (rope_overstretch)" in md

    figures = sorted(p.name for p in (tmp_path / "figures").glob("*.png"))
    assert figures == [
        "fig3_path.png",
        "fig4_error.png",
        "fig5_thrust_nominal.png",
        "fig5_thrust_offnominal.png",
        "fig6_l2.png",
        "fig7_funnel.png",
    ]
    assert all((tmp_path / "figures" / f).stat().st_size > 10_000 for f in figures)

    # report.html: the same, on one page with the figures inside it; the fabricated off-nominal funnel run has no
    # vehicle state to animate, and the page says so instead of showing a broken video
    assert str(tmp_path / "report.html") in out
    page = (tmp_path / "report.html").read_text()
    assert page.count('<img src="data:image/png;base64,') == 6
    assert page.count("<tr><td>C") == 5 and "<video" not in page
    assert "No animation of offnominal/funnel (" in page
    assert "has no row with the vehicle" in page


def test_the_report_of_another_airframe_says_its_claims_are_the_x8s(
    tmp_path: Path,
) -> None:
    for run_id, e in (("nominal/funnel", 0.02), ("nominal/classical", 0.04)):
        _write_run(tmp_path, run_id, e, airframe="quad", motors=4, late_saturation=True)
    assert cli.main(["report", "--out", str(tmp_path)]) == cli.EXIT_OK
    md = (tmp_path / "summary.md").read_text()
    assert md.startswith("# Funnel MRAC on the quad airframe: summary")
    assert "The paper's claims C1–C5 are about the X8" in md
    assert "checked on the quad airframe" in md and "4 motors" in md
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["airframe"]["name"] == "quad" and summary["airframe"]["motors"] == 4
    # the 4 logged motors, one request of 11 N each: outside the quad's band
    band = summary["runs"]["nominal/funnel"]["thrust"]["whole_run"]
    assert band["violating_steps"] == 1 and band["violating_motor_samples"] == 4
    assert summary["conventions"]["thrust_band_N"] == [0.6275, 10.625]


def test_runs_of_two_airframes_in_one_directory_are_refused(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    _write_run(tmp_path, "nominal/funnel", 0.02, airframe="quad", motors=4)
    _write_run(tmp_path, "nominal/classical", 0.04)
    assert cli.main(["report", "--out", str(tmp_path)]) == cli.EXIT_SOFTWARE
    assert "runs of different airframes (quad, x8)" in caplog.text


def test_report_names_a_corrupt_csv(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    _write_run(tmp_path, "nominal/funnel", 0.02)
    path = tmp_path / "nominal" / "funnel.csv"
    path.write_text(path.read_text().splitlines()[0] + "\n1,2,3\n")
    assert cli.main(["report", "--out", str(tmp_path)]) == cli.EXIT_SOFTWARE
    assert str(path) in caplog.text


def _gains(classical_kp: float) -> dict[str, dict[str, object]]:
    """Gains files of two controllers that share all but ``classical_kp`` (and their own blocks)."""
    common = {"outer": {"k_p": [5.0, 5.0, 6.0]}, "mixer": {"thrust_max": 10.625}}
    return {
        "funnel": {"controller": "funnel", **common, "funnel": {"eta_max": 0.5}},
        "classical": {
            "controller": "classical",
            "outer": {"k_p": [classical_kp, 5.0, 6.0]},
            "mixer": common["mixer"],
        },
    }


def _run_with_gains(rid: str, gains: GainsRecord | None) -> RunData:
    condition, controller = parse_run_id(rid)
    record = RunRecord.from_json({"run": rid})
    fmu = FmuRecord("F.fmu", "abc", None, None, None, {}, gains)
    return RunData(condition, controller, {}, replace(record, fmu=fmu), Path("x.csv"))


@pytest.mark.parametrize(("kp", "identical"), [(5.0, True), (5.5, False)])
def test_shared_gains_are_checked_on_the_recorded_gains(
    kp: float, identical: bool
) -> None:
    runs = {
        rid: _run_with_gains(
            rid,
            GainsRecord(
                f"resources/gains/{rid.split('/')[1]}.json",
                values=_gains(kp)[rid.split("/")[1]],
            ),
        )
        for rid in ("nominal/funnel", "nominal/classical", "offnominal/funnel")
    }
    check = shared_gains_check(runs)
    assert check.same_fmu is True
    assert check.identical is identical
    assert check.files == [
        "resources/gains/classical.json",
        "resources/gains/funnel.json",
    ]
    assert check.differences == ([] if identical else ["/outer/k_p"])


def test_shared_gains_of_runs_that_recorded_none_are_undecided() -> None:
    runs = {"nominal/funnel": _run_with_gains("nominal/funnel", None)}
    check = shared_gains_check(runs)
    assert check.identical is None
    assert check.reason is not None and "rerun" in check.reason
