"""What goes wrong in a long campaign, each as it would happen (issue 25):

* the plant cannot go on: a ``plant_failure`` row with time and cause, counted apart from ``diverged``;
* a sweep's stderr: nothing but its own lines (no ``ERROR``, no ``Traceback``) on success, on Ctrl-C and with a
  failing run, from a real ``python -m sim sweep --workers 2``;
* the scheduler killed mid-sweep (``--scheduler``): exit non-zero naming the address and what to do, every
  finished row kept, and the rerun against a new scheduler flies the rest;
* the results directory on a full filesystem (a tiny tmpfs, mounted here as root) or read-only: exit non-zero
  naming the path, every Parquet part on disk still readable.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from waiting import wait_for

from sim import cli
from sim.campaign.cluster import local_cluster
from sim.campaign.store import read_runs
from sim.campaign.summary import comparisons, write_summary
from sim.campaign.worker import RunTask, fly
from sim.plant.exudyn_plant import MultirotorPlant, PlantDivergence
from sim.run.config import RunConfig
from sim.run.master import SimulationDiverged, run_mission

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"
DASK = Path(sys.executable).parent / "dask"
SPEC = """
controllers = ["funnel", "classical"]
[base]
duration = 0.2
[design]
kind = "grid"
[design.fields]
ball_mass = [0.0, 0.53]
"""


def _spec(tmp: Path, name: str, text: str = SPEC) -> Path:
    p = tmp / f"{name}.toml"
    p.write_text(text)
    return p


def _parts(out: Path, name: str) -> Path:
    return out / "campaigns" / name / "runs.parquet"


# -- the plant as an instrument -----------------------------------------------------------------------------------


@pytest.fixture
def plant_fails_at_0_1_s(monkeypatch: pytest.MonkeyPatch) -> None:
    """The plant flies 0.1 s, then a step that no rescue solves (the rescue itself: tests/python/test_plant.py)."""
    original = MultirotorPlant.run

    def run(
        self: MultirotorPlant, n_steps: int, controller: Any, *, input_delay: int = 0
    ) -> None:
        original(self, 20, controller, input_delay=input_delay)
        raise self._divergence(
            PlantDivergence.SOLVER, self.time, "the step failed (test)"
        )

    monkeypatch.setattr(MultirotorPlant, "run", run)


@pytest.mark.usefixtures("plant_fails_at_0_1_s")
def test_a_plant_failure_is_its_own_status_with_time_and_cause(tmp_path: Path) -> None:
    with pytest.raises(
        SimulationDiverged, match=r"stopped by a plant failure at t = 0\.1000 s"
    ):
        run_mission(
            RunConfig("offnominal", "funnel", duration=0.5),
            fmu_path=FMU,
            out_dir=tmp_path,
            progress=False,
        )
    sidecar = json.loads((tmp_path / "offnominal" / "funnel.json").read_text())
    assert sidecar["status"] == "plant_failure" and sidecar["diverged"] is True
    assert sidecar["divergence"]["cause"] == "solver_failure"
    assert sidecar["plant_retries"] == []
    fmu = FMU.read_bytes()
    row = fly(
        RunTask("r", "c", "funnel", {"duration": 0.5}, hashlib.sha256(fmu).hexdigest()),
        fmu,
    )
    assert (row["status"], row["cause"]) == ("plant_failure", "solver_failure")
    assert (
        row["stop_time"] == pytest.approx(0.1)
        and "the step failed (test)" in row["message"]
    )
    assert row["plant_retries"] == 0


def _row(
    scenario: str, controller: str, status: str, rms: float | None
) -> dict[str, Any]:
    return {
        "scenario_id": scenario,
        "controller": controller,
        "status": status,
        "point": 0,
        "cause": "" if status == "completed" else "solver_failure",
        "stop_time": 1.0,
        "message": "",
        "rms_e": rms,
        "l2_e": rms,
        "max_e": rms,
        "c5_violations": 0,
        "c5_margin_min": 0.1,
        "saturated_fraction": 0.0,
        "saturated_fraction_after_transient": 0.0,
        "plant_retries": 1 if status == "completed" else 0,
    }


def test_the_summary_counts_plant_failures_apart_from_the_controllers(
    tmp_path: Path,
) -> None:
    rows = [
        _row("a", "funnel", "plant_failure", None),
        _row("a", "classical", "completed", 0.2),
        _row("b", "funnel", "completed", 0.1),
        _row("b", "classical", "diverged", None),
    ]
    comp = comparisons(rows)
    assert comp["plant_failures"] == 1
    funnel = comp["per_controller"]["funnel"]
    assert (funnel["plant_failure"], funnel["diverged"], funnel["completed"]) == (
        1,
        0,
        1,
    )
    # the plant's failure is not classical's win; classical's divergence is funnel's
    assert comp["only_classical_completed"] == 0 and comp["only_funnel_completed"] == 1
    md, _ = write_summary(tmp_path, "pf", rows, [], figures=False)
    text = md.read_text()
    assert "| funnel | 2 | 1 | 0 | 1 | 0 |" in text
    assert (
        "Plant failures (the exudyn plant could not go on; not the controller's): 1."
        in text
    )
    assert (
        "rescued by a restart or a looser tolerance: 2." in text
    )  # one in each completed run


# -- a sweep's stderr -----------------------------------------------------------------------------------------------


def _sweep(args: list[str], **kw: Any) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "sim", "sweep", *args, "--no-progress"],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def _assert_clean(stderr: str) -> None:
    assert "Traceback" not in stderr, stderr
    assert not [line for line in stderr.splitlines() if "ERROR" in line], stderr
    assert "still alive after" not in stderr, stderr  # a worker killed at shutdown
    assert "Port 8787" not in stderr, stderr


def test_a_sweep_leaves_nothing_but_its_own_lines_on_stderr(tmp_path: Path) -> None:
    proc = _sweep(
        [str(_spec(tmp_path, "clean")), "--workers", "2", "--out", str(tmp_path)]
    )
    _out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    _assert_clean(err)
    rows = read_runs(_parts(tmp_path, "clean")).to_pylist()
    assert len(rows) == 4 and {r["status"] for r in rows} == {"completed"}


def test_a_failing_run_and_ctrl_c_leave_stderr_clean(tmp_path: Path) -> None:
    bad = tmp_path / "bad-gains.json"
    bad.write_text('{"controller": "funnel", "funnel": {"eta_max": "not a number"}}')
    failing = _spec(tmp_path, "failing", SPEC + f'\n[gains]\nfunnel = "{bad}"\n')
    proc = _sweep([str(failing), "--workers", "2", "--out", str(tmp_path)])
    _out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    _assert_clean(err)
    assert {
        r["status"] for r in read_runs(_parts(tmp_path, "failing")).to_pylist()
    } == {
        "error",
        "completed",
    }

    # two short runs and two of 20 s: Ctrl-C once a short one is stored, so the cluster is up (SIGINT is
    # ignored while it starts) and the long ones are in flight
    mixed = SPEC.replace("duration = 0.2\n", "").replace(
        "ball_mass = [0.0, 0.53]", "ball_mass = [0.53]\nduration = [0.2, 20.0]"
    )
    long = _spec(tmp_path, "long", mixed)
    proc = _sweep([str(long), "--workers", "2", "--out", str(tmp_path)])
    deadline = time.monotonic() + 300
    while not list(_parts(tmp_path, "long").glob("part-*.parquet")):
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.2)
    # what a terminal sends the client; local_cluster's workers ignore it
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    _assert_clean(err)
    assert "finished rows are kept" in err


# -- the scheduler killed mid-sweep ---------------------------------------------------------------------------------


class _Cluster:
    """A ``dask scheduler`` and one ``dask worker`` on 127.0.0.1, as processes this test can kill."""

    def __init__(self, d: Path) -> None:
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        self.procs: list[subprocess.Popen[bytes]] = []
        slog = d / "scheduler.log"
        with slog.open("wb") as f:
            self.scheduler = subprocess.Popen(
                [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
                stdout=f, stderr=subprocess.STDOUT, cwd=d, env=env,
            )  # fmt: skip
        self.procs.append(self.scheduler)
        self.address = wait_for(
            slog, r"Scheduler at:\s+(tcp://127\.0\.0\.1:\d+)", timeout=120.0
        )
        wlog = d / "worker.log"
        with wlog.open("wb") as f:
            self.procs.append(subprocess.Popen(
                [str(DASK), "worker", self.address, "--host", "127.0.0.1", "--nthreads", "1", "--nworkers", "1",
                 "--no-dashboard"],
                stdout=f, stderr=subprocess.STDOUT, cwd=d, env=env,
            ))  # fmt: skip
        wait_for(wlog, r"(Registered to):", timeout=120.0)

    def stop(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                p.kill()
            p.wait(timeout=60)


@pytest.fixture
def clusters(tmp_path: Path) -> Iterator[list[_Cluster]]:
    made: list[_Cluster] = []
    try:
        yield made
    finally:
        for c in made:
            c.stop()


def test_a_killed_scheduler_ends_the_sweep_naming_it_and_a_rerun_flies_the_rest(
    tmp_path: Path, clusters: list[_Cluster]
) -> None:
    d1 = tmp_path / "first"
    d1.mkdir()
    first = _Cluster(d1)
    clusters.append(first)
    spec = _spec(tmp_path, "lost", SPEC.replace("[0.0, 0.53]", "[0.0, 0.2, 0.4, 0.53]"))
    out = tmp_path / "out"
    proc = _sweep([str(spec), "--scheduler", first.address, "--out", str(out)])
    parts = _parts(out, "lost")
    deadline = time.monotonic() + 300
    while len(list(parts.glob("part-*.parquet"))) < 1:
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    first.scheduler.kill()
    _out, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, err
    assert f"lost the Dask scheduler at {first.address}" in err, err
    assert "--scheduler" in err and "flies only the runs still missing" in err
    assert "Traceback" not in err, err
    kept = read_runs(parts).to_pylist()
    assert 1 <= len(kept) < 8 and {r["status"] for r in kept} == {"completed"}, kept

    d2 = tmp_path / "second"
    d2.mkdir()
    second = _Cluster(d2)
    clusters.append(second)
    assert (
        cli.main(
            [
                "sweep",
                str(spec),
                "--scheduler",
                second.address,
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    rows = read_runs(parts).to_pylist()
    assert len(rows) == 8 and {r["status"] for r in rows} == {"completed"}
    assert {r["run_id"] for r in kept} <= {r["run_id"] for r in rows}
    by_id = {r["run_id"]: r for r in rows}
    assert all(by_id[r["run_id"]]["finished_at"] == r["finished_at"] for r in kept), (
        "a kept row was flown again"
    )


# -- a full or read-only results directory --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    c = local_cluster(2)
    try:
        yield c
    finally:
        c.close()


@pytest.fixture
def tmpfs(tmp_path: Path) -> Iterator[Any]:
    """``mount(size)`` a tmpfs of ``size`` at a fresh folder (root only); ``remount_ro()``; unmounted after."""
    mounted: list[Path] = []

    class Mounts:
        def mount(self, size: str) -> Path:
            where = tmp_path / f"tmpfs{len(mounted)}"
            where.mkdir()
            proc = subprocess.run(
                ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                capture_output=True,
                text=True,
                check=False,
            )
            if proc.returncode != 0:
                pytest.skip(
                    f"cannot mount a tmpfs here (needs root and CAP_SYS_ADMIN): {proc.stderr.strip()}"
                )
            mounted.append(where)
            return where

        def remount_ro(self, where: Path) -> None:
            subprocess.run(["mount", "-o", "remount,ro", str(where)], check=True)

    try:
        yield Mounts()
    finally:
        for where in mounted:
            subprocess.run(["umount", str(where)], check=False)


def _readable(parts: Path) -> list[dict[str, Any]]:
    """Every part reads back on its own (none half-written), and no temporary file is left."""
    import pyarrow.parquet as pq

    assert not list(parts.glob(".*.tmp")), list(parts.iterdir())
    for p in parts.glob("part-*.parquet"):
        pq.read_table(p)
    rows: list[dict[str, Any]] = read_runs(parts).to_pylist()
    return rows


def test_a_full_results_filesystem_is_named_and_keeps_every_stored_row(
    tmpfs: Any, cluster: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmpfs.mount("64k")  # spec.json, hashes.json and two or three 19-KB parts
    spec = _spec(tmp_path, "full", SPEC.replace("[0.0, 0.53]", "[0.0, 0.2, 0.4, 0.53]"))
    args = [
        "sweep",
        str(spec),
        "--scheduler",
        cluster.scheduler_address,
        "--out",
        str(out),
        "--no-progress",
    ]
    code = cli.main(args)
    err = capsys.readouterr().err
    assert code == 1, err
    assert f"cannot write {out}" in err and "No space left on device" in err, err
    assert "the filesystem is full" in err and "resumes from them" in err
    rows = _readable(_parts(out, "full"))
    assert 1 <= len(rows) < 8 and {r["status"] for r in rows} == {"completed"}


def test_a_read_only_results_directory_is_named_and_its_rows_stay_readable(
    tmpfs: Any, cluster: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmpfs.mount("4m")
    spec = _spec(tmp_path, "ro", SPEC)
    args = [
        "sweep",
        str(spec),
        "--scheduler",
        cluster.scheduler_address,
        "--out",
        str(out),
        "--no-progress",
    ]
    assert cli.main(args) == 0
    tmpfs.remount_ro(out)
    more = _spec(tmp_path, "ro", SPEC.replace("[0.0, 0.53]", "[0.0, 0.2, 0.53]"))
    code = cli.main(["sweep", str(more), *args[2:]])
    err = capsys.readouterr().err
    assert code == 1, err
    assert (
        f"cannot write {out}/campaigns/ro/" in err and "Read-only file system" in err
    ), err
    assert "not writable" in err
    rows = _readable(_parts(out, "ro"))
    assert len(rows) == 4 and {r["status"] for r in rows} == {"completed"}
