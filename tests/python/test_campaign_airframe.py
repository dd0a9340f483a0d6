"""Campaigns over airframe fields on a real 1-worker LocalCluster (loopback): the plant's mass and a motor's
efficiency swept while the FMU keeps its nominal airframe; an FMU of another motor count is refused before any
cluster starts (exit 2)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from sim import cli
from sim.campaign.cluster import ClusterOptions, local_cluster
from sim.campaign.sweep import prepare, sweep
from sim.run.master import default_fmu

REPO = Path(__file__).resolve().parents[2]
AIRFRAME = "quad"  # the X8's campaigns: test_campaign.py

SPEC = """
controllers = ["funnel"]
airframe = "{airframe}"
[base]
duration = 0.5
ball_mass = 0.0
motor_fault_index = 1
[design]
kind = "grid"
[design.fields]
mass_scale = [1.0, 1.4]
motor_fault_efficiency = [1.0, 0.0]
"""


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    c = local_cluster(1)
    try:
        yield c
    finally:
        c.close()


def test_a_campaign_sweeps_the_plants_airframe_only(
    cluster: Any, tmp_path: Path
) -> None:
    fmu = REPO / default_fmu(AIRFRAME)
    if not fmu.is_file():
        pytest.fail(f"{fmu} is missing: build it first", pytrace=False)
    spec = tmp_path / "airframe.toml"
    spec.write_text(SPEC.format(airframe=AIRFRAME))
    campaign, store, fmu_bytes = prepare(spec, fmu, tmp_path, keep_series=False)
    opts = ClusterOptions(scheduler=cluster.scheduler_address)
    res = sweep(campaign, store, fmu_bytes, opts, progress=False, figures=False)
    rows = store.read().to_pylist()
    assert res["flown"] == 4 and len(rows) == 4
    assert {r["status"] for r in rows} <= {"completed", "diverged"}, rows
    assert (
        len({r["fmu_sha256"] for r in rows}) == 1
    )  # one controller FMU for every plant
    by = {(r["sc.mass_scale"], r["sc.motor_fault_efficiency"]): r for r in rows}
    assert set(by) == {(1.0, 1.0), (1.4, 1.0), (1.0, 0.0), (1.4, 0.0)}
    healthy = by[(1.0, 1.0)]
    assert healthy["status"] == "completed"
    # a heavier plant and a dead motor 1 each fly differently with the same controller
    for key in ((1.4, 1.0), (1.0, 0.0)):
        assert by[key]["rms_e"] != healthy["rms_e"], key
    assert {r["sc.airframe"] for r in rows} == {AIRFRAME}


def test_an_fmu_of_another_motor_count_is_refused_before_the_cluster(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "quad.toml"
    spec.write_text(SPEC.format(airframe="quad"))
    x8_fmu = REPO / "build" / "FunnelMRAC.fmu"
    argv = ["sweep", str(spec), "--fmu", str(x8_fmu), "--out", str(tmp_path)]
    assert cli.main([*argv, "--no-progress"]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "has 8 motor.thrust outputs but airframe 'quad' has 4 motors" in err
    assert "make fmu AIRFRAME=quad" in err
    assert not (tmp_path / "campaigns").exists()
