"""Campaign throughput: the same 8-run campaign on a 1-worker and a 2-worker LocalCluster.

Figures (``campaign`` in build/bench.json): runs per minute on each, the speed-up (target ≥ 1.8× on 2 cores) and
the per-task overhead, (task wall time − the run's own wall time) / task wall time, in the task (target ≤ 5 %).
Beside them, what explains a missed speed-up: worker utilisation (busy task time / (workers × wall); ≈ 1 means
Dask kept every worker busy) and each task's CPU share (process CPU time / wall time; < 1 means the worker waited
for a core that other processes held).
Each worker first flies one 0.05-s run, so process start, imports and the per-process FMU extraction are not
counted as campaign throughput (they are reported as ``warmup_s``). Other processes on the machine inflate and
scatter every figure: the load averages are recorded beside them.
"""

from __future__ import annotations

import hashlib
import os
import statistics
import time
from pathlib import Path
from typing import Any

SPEEDUP_MIN = 1.8
OVERHEAD_MAX = 0.05


def _tasks(fmu_sha: str, runs: int, duration: float) -> list[Any]:
    from sim.campaign.spec import make_tasks

    # near the reference ball (0.53 kg), where every run flies the whole horizon, so runs cost about the same
    masses = [0.4 + 0.25 * i / max(1, runs - 1) for i in range(runs)]
    scenarios = [
        ({"duration": duration, "ball_mass": m}, {"point": i})
        for i, m in enumerate(masses)
    ]
    return make_tasks("bench", ["funnel"], scenarios, {}, fmu_sha)


def warm_up(client: Any, fmu: bytes, n_workers: int) -> float:
    """One 0.05-s run per worker (process start, imports, the FMU's extraction); returns its wall time, s."""
    from sim.campaign.execute import run_tasks

    t0 = time.perf_counter()
    warm = _tasks(hashlib.sha256(fmu).hexdigest(), n_workers, 0.05)
    run_tasks(client, warm, fmu, lambda _r: None, progress=False)
    return time.perf_counter() - t0


def _one(fmu: bytes, n_workers: int, runs: int, duration: float) -> dict[str, Any]:
    from distributed import Client

    from sim.campaign.cluster import local_cluster
    from sim.campaign.execute import run_tasks

    sha = hashlib.sha256(fmu).hexdigest()
    cluster = local_cluster(n_workers)
    client = Client(cluster)
    try:
        warmup = warm_up(client, fmu, n_workers)
        out = run_tasks(
            client, _tasks(sha, runs, duration), fmu, lambda _r: None, progress=False
        )
    finally:
        client.close()
        cluster.close()
    rows = out.rows
    bad = [
        r for r in rows if r["status"] == "error"
    ]  # a diverged run is a flown run; an error is not
    if bad:
        raise RuntimeError(
            f"{len(bad)} bench runs failed: {bad[0]['cause']} {bad[0]['message'][:200]}"
        )
    over = [
        (r["task_wall_time"] - r["run_wall_time"]) / r["task_wall_time"] for r in rows
    ]
    busy = sum(r["task_wall_time"] for r in rows)
    return {
        "workers": n_workers,
        "wall_s": out.wall_time,
        "runs_per_minute": 60.0 * len(rows) / out.wall_time,
        "warmup_s": warmup,
        "task_overhead_fraction": {
            "median": statistics.median(over),
            "min": min(over),
            "max": max(over),
        },
        "worker_utilisation": busy / (n_workers * out.wall_time),
        "task_cpu_s": {"median": statistics.median(r["task_cpu_time"] for r in rows)},
        # CPU time / wall time of a task: < 1 when the worker process waits for a core (other load)
        "cpu_share_of_task": statistics.median(
            r["task_cpu_time"] / r["task_wall_time"] for r in rows
        ),
        "run_wall_s": {"median": statistics.median(r["run_wall_time"] for r in rows)},
        "statuses": {
            st: sum(r["status"] == st for r in rows) for st in ("completed", "diverged")
        },
    }


def campaign_figures(
    fmu_path: Path, runs: int = 8, duration: float = 10.0
) -> dict[str, Any]:
    fmu = fmu_path.read_bytes()
    load0 = list(os.getloadavg())
    one = _one(fmu, 1, runs, duration)
    two = _one(fmu, 2, runs, duration)
    speedup = one["wall_s"] / two["wall_s"]
    overhead = max(
        one["task_overhead_fraction"]["median"], two["task_overhead_fraction"]["median"]
    )
    return {
        "spec": {
            "runs": runs,
            "controller": "funnel",
            "duration_s": duration,
            "ball_mass": "0.4–0.65 kg",
        },
        "one_worker": one,
        "two_workers": two,
        "speedup": speedup,
        "speedup_target": SPEEDUP_MIN,
        "speedup_met": speedup >= SPEEDUP_MIN,
        "task_overhead_fraction": overhead,
        "task_overhead_target": OVERHEAD_MAX,
        "task_overhead_met": overhead <= OVERHEAD_MAX,
        "load_average": {"start": load0, "end": list(os.getloadavg())},
        "cpu_count": os.cpu_count(),
    }


def main() -> None:  # pragma: no cover - manual use: python -m bench.campaign
    import json

    repo = Path(__file__).resolve().parents[1]
    print(json.dumps(campaign_figures(repo / "build" / "FunnelMRAC.fmu"), indent=2))


if __name__ == "__main__":  # pragma: no cover
    main()
