"""A real ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1, used through ``sweep --scheduler``:
the same runs give the same metrics as in-process (seeds belong to runs, not to workers)."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from waiting import wait_for

from sim import cli
from sim.campaign.store import read_runs
from sim.campaign.worker import RunTask, fly

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"
DASK = Path(sys.executable).parent / "dask"
SPEC = """
controllers = ["funnel"]
[base]
duration = 0.3
noise_velocity = 0.01
gust_intensity = 0.5
[design]
kind = "lhs"
samples = 2
seed = 4
[design.fields]
ball_mass = [0.2, 1.0]
"""


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    d = tmp_path_factory.mktemp("dask")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    procs: list[subprocess.Popen[bytes]] = []
    slog = d / "scheduler.log"
    try:
        with slog.open("wb") as f:
            procs.append(subprocess.Popen(
                [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
                stdout=f, stderr=subprocess.STDOUT, cwd=d, env=env,
            ))  # fmt: skip
        address = wait_for(slog, r"Scheduler at:\s+(tcp://127\.0\.0\.1:\d+)")
        for i in range(2):
            wlog = d / f"worker{i}.log"
            with wlog.open("wb") as f:
                procs.append(subprocess.Popen(
                    [str(DASK), "worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--nworkers", "1",
                     "--no-dashboard"],
                    stdout=f, stderr=subprocess.STDOUT, cwd=d, env=env,
                ))  # fmt: skip
        for i in range(2):
            wait_for(d / f"worker{i}.log", r"(Registered to):")
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_sweep_on_a_remote_scheduler_matches_in_process(
    scheduler: str, tmp_path: Path
) -> None:
    spec = tmp_path / "remote.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    code = cli.main(
        [
            "sweep",
            str(spec),
            "--scheduler",
            scheduler,
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert code == 0
    rows = read_runs(out / "campaigns" / "remote" / "runs.parquet").to_pylist()
    assert len(rows) == 2 and {r["status"] for r in rows} == {"completed"}
    assert len({r["worker"] for r in rows}) >= 1
    # the same task flown here, in this process, gives the same numbers
    fmu = FMU.read_bytes()
    sha = hashlib.sha256(fmu).hexdigest()
    for r in rows:
        scenario = {k[3:]: v for k, v in r.items() if k.startswith("sc.")}
        here = fly(RunTask(r["run_id"], "remote", "funnel", scenario, sha), fmu)
        for m in ("rms_e", "max_e", "min_H", "saturated_fraction", "max_rope_tension"):
            assert here[m] == pytest.approx(r[m], rel=1e-12, abs=1e-12), m


def test_tls_options_need_all_three_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "tls.toml"
    spec.write_text(SPEC)
    ca = tmp_path / "ca.pem"
    ca.write_text("x")
    code = cli.main(
        [
            "sweep",
            str(spec),
            "--scheduler",
            "tls://127.0.0.1:1",
            "--tls-ca-file",
            str(ca),
        ]
    )
    assert code == 2
    assert "--tls-cert" in capsys.readouterr().err
