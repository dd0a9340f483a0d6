"""Campaigns on a real 2-worker LocalCluster (one per module, loopback only): 4 runs, resume, a killed worker, a
raising run, the Parquet schema; bad specs refused before anything starts (exit 2)."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest

from sim import cli
from sim.campaign.cluster import ClusterOptions, local_cluster
from sim.campaign.store import SCHEMA, read_runs
from sim.campaign.sweep import prepare, sweep
from sim.campaign.worker import KILL_ONCE_ENV

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"

SPEC = """
controllers = ["funnel", "classical"]
[base]
duration = 0.3
gust_intensity = 0.5
noise_position = 0.002
[design]
kind = "grid"
[design.fields]
ball_mass = [0.0, 0.53]
"""


@pytest.fixture(scope="module")
def kill_marker(tmp_path_factory: pytest.TempPathFactory) -> Path:
    marker = tmp_path_factory.mktemp("kill") / "killed"
    marker.write_text(
        "disarmed"
    )  # a present marker = no kill; a test removes it to arm
    return marker


@pytest.fixture(scope="module")
def cluster(kill_marker: Path) -> Iterator[Any]:
    if not FMU.is_file():
        pytest.fail(f"{FMU} is missing: run `make fmu` first", pytrace=False)
    os.environ[KILL_ONCE_ENV] = str(kill_marker)  # inherited by the worker processes
    c = local_cluster(2)
    try:
        yield c
    finally:
        c.close()
        os.environ.pop(KILL_ONCE_ENV, None)


def _spec(tmp: Path, text: str = SPEC, name: str = "four") -> Path:
    p = tmp / f"{name}.toml"
    p.write_text(text)
    return p


def _sweep(
    cluster: Any, spec: Path, out: Path, figures: bool = False
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    campaign, store, fmu = prepare(spec, FMU, out, keep_series=False)
    opts = ClusterOptions(scheduler=cluster.scheduler_address)
    res = sweep(campaign, store, fmu, opts, progress=False, figures=figures)
    return res, store.read().to_pylist()


def test_local_cluster_listens_on_loopback_only(cluster: Any) -> None:
    assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
    workers = cluster.scheduler_info["workers"]
    assert len(workers) == 2
    assert all(a.startswith("tcp://127.0.0.1:") for a in workers)
    assert all(w["nthreads"] == 1 for w in workers.values())
    # every socket the cluster listens on (scheduler, its HTTP endpoints, nannies, workers) is on loopback
    import psutil

    procs = [psutil.Process(), *psutil.Process().children(recursive=True)]
    listening = [
        c.laddr.ip
        for p in procs
        for c in p.net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    ]
    assert len(listening) >= 5
    assert set(listening) == {"127.0.0.1"}, listening


def test_four_runs_then_resume_skips_them(cluster: Any, tmp_path: Path) -> None:
    spec = _spec(tmp_path)
    res, rows = _sweep(cluster, spec, tmp_path / "out", figures=True)
    assert res["flown"] == 4 and len(rows) == 4
    assert {r["status"] for r in rows} == {"completed"}, [r["message"] for r in rows]
    assert {r["controller"] for r in rows} == {"funnel", "classical"}
    for r in rows:
        assert r["rms_e"] > 0 and r["max_e"] >= r["rms_e"] and r["steps"] == 60
        assert r["task_wall_time"] >= r["run_wall_time"] > 0
    payload = [r for r in rows if r["sc.ball_mass"] > 0]
    assert all(r["max_rope_tension"] > 0 for r in payload)
    assert all(r["max_rope_tension"] is None for r in rows if r["sc.ball_mass"] == 0)
    # the FMU is extracted once per worker process, not once per run
    per_worker: dict[str, int] = {}
    for r in rows:
        per_worker[r["worker"]] = max(
            per_worker.get(r["worker"], 0), r["fmu_extractions"]
        )
    assert set(per_worker.values()) == {1}
    d = tmp_path / "out" / "campaigns" / "four"
    assert (d / "summary.md").read_text().count("funnel beats classical on RMS") == 1
    assert (d / "figures" / "divergence_map.png").is_file()
    # report.html: the summary as one page, both figures inside it (alt = the figure's name)
    page = (d / "report.html").read_text()
    assert page.count('src="data:image/png;base64,') == 2
    assert 'alt="metrics_vs_ball_mass"' in page and 'alt="divergence_map"' in page
    assert (d / "hashes.json").read_text().count(rows[0]["fmu_sha256"]) == 1

    again, rows2 = _sweep(cluster, spec, tmp_path / "out")
    assert again["flown"] == 0 and again["skipped"] == 4
    assert sorted(r["run_id"] for r in rows2) == sorted(r["run_id"] for r in rows)


def test_parquet_schema_json_spec_and_series(cluster: Any, tmp_path: Path) -> None:
    spec = tmp_path / "one.json"
    spec.write_text(
        json.dumps(
            {
                "controllers": ["funnel"],
                "base": {"duration": 0.2, "ball_mass": 0.0},
                "design": {
                    "kind": "random",
                    "samples": 1,
                    "seed": 2,
                    "fields": {"wind_n": [0.0, 3.0]},
                },
            }
        )
    )
    campaign, store, fmu = prepare(spec, FMU, tmp_path / "out", keep_series=True)
    sweep(
        campaign,
        store,
        fmu,
        ClusterOptions(scheduler=cluster.scheduler_address),
        progress=False,
        figures=False,
    )
    parts = list(store.parts.glob("part-*.parquet"))
    assert len(parts) == 1
    schema = pq.read_schema(parts[0])
    assert schema.equals(SCHEMA)
    for col in ("run_id", "controller", "status", "rms_e", "max_e", "l2_e", "rms_user_e", "min_H", "c5_margin_min",
                "saturated_fraction", "max_rope_tension", "cause", "stop_time", "message",
                "run_wall_time"):  # fmt: skip
        assert col in schema.names
    row = read_runs(store.parts).to_pylist()[0]
    assert 0.0 <= row["sc.wind_n"] <= 3.0
    series = pq.read_table(store.series / f"{row['run_id']}.parquet")
    assert series.num_rows == 40 and "error.norm" in series.column_names


def test_killed_worker_task_is_rerun(
    cluster: Any, kill_marker: Path, tmp_path: Path
) -> None:
    kill_marker.unlink()  # arm: the first task to start SIGKILLs its worker process
    _res, rows = _sweep(cluster, _spec(tmp_path, name="killed"), tmp_path / "out")
    assert kill_marker.is_file(), "no worker was killed"
    assert len(rows) == 4 and {r["status"] for r in rows} == {"completed"}
    killed_pid = kill_marker.read_text().strip()
    assert all(not r["worker"].endswith(f":{killed_pid}") for r in rows)


def test_raising_run_is_recorded_and_campaign_finishes(
    cluster: Any, tmp_path: Path
) -> None:
    bad = tmp_path / "bad-gains.json"
    bad.write_text('{"controller": "funnel", "funnel": {"eta_max": "not a number"}}')
    text = SPEC + f'\n[gains]\nfunnel = "{bad}"\n'
    _res, rows = _sweep(cluster, _spec(tmp_path, text, "raising"), tmp_path / "out")
    assert len(rows) == 4
    funnel = [r for r in rows if r["controller"] == "funnel"]
    assert {r["status"] for r in funnel} == {"error"}
    assert all(r["cause"] == "fmu_refused" and "gains" in r["message"] for r in funnel)
    assert {r["status"] for r in rows if r["controller"] == "classical"} == {
        "completed"
    }
    # an error is retried on resume (it is a software failure, not a result)
    again, _ = _sweep(cluster, _spec(tmp_path, text, "raising"), tmp_path / "out")
    assert again["flown"] == 2


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        (SPEC.replace("gust_intensity", "gust_intensty"), ["gust_intensty", "unknown"]),
        (
            SPEC.replace("duration = 0.3", "duration = 600.0"),
            ["duration", "600.0", "[0.01, 60]"],
        ),
        (
            SPEC.replace("duration = 0.3", 'duration = "long"'),
            ["duration", "'long'", "not a number"],
        ),
        (SPEC.replace("[0.0, 0.53]", "[0.0, 3.5]"), ["ball_mass", "3.5", "[0, 2] kg"]),
        (
            SPEC.replace('"grid"', '"sobol"'),
            ["design.kind", "sobol", "grid, lhs, random"],
        ),
        (SPEC.replace('"classical"', '"pid"'), ["controllers", "pid"]),
        ("colour = 1\n" + SPEC, ["unknown key", "colour"]),
        (
            SPEC.replace("noise_position = 0.002", "delay_steps = 1.5"),
            ["delay_steps", "not an integer"],
        ),
    ],
)
def test_bad_spec_exits_2_before_start(
    text: str, needles: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code = cli.main(
        [
            "sweep",
            str(_spec(tmp_path, text, "bad")),
            "--out",
            str(out),
            "--workers",
            "2",
        ]
    )
    err = capsys.readouterr().err
    assert code == 2
    for n in needles:
        assert n in err, err
    assert not (out / "campaigns" / "bad" / "runs.parquet").exists()
