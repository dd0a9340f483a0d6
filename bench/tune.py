"""Tuner throughput: the same small envelope tuning job on a 1-worker and a 2-worker LocalCluster.

Figures (``tune`` in build/bench.json): runs per minute of the whole tuner — ask, fly, store every row, tell,
checkpoint and history after the generation, then the best gains and the starting gains on the validation set, the
paired comparison, its figures and summary.md — on each cluster, and the speed-up. No target: a figure, beside the
campaign's (bench/campaign.py), whose difference from it is the tuner's own overhead. Each cluster first flies one
0.05-s run per worker (:func:`bench.campaign.warm_up`, reported as ``warmup_s``), and each tuner writes to a fresh
directory, so nothing is resumed. Other processes inflate every figure: the load averages are recorded beside them.
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path
from typing import Any

GENERATIONS, POPULATION, TUNING, VALIDATION, DURATION = 1, 4, 4, 4, 2.0
RUNS = GENERATIONS * POPULATION * TUNING + 2 * VALIDATION + TUNING
"""Candidates × tuning scenarios, starting and tuned gains on the validation set, the starting gains on the
tuning set."""

SPEC = f"""
description = "make bench: tuner throughput"
controller = "funnel"
gains = "config/gains/funnel.json"
optimizer = "cma"
objectives = [{{ metric = "rms_e", aggregate = "cvar", alpha = 0.25 }}]
generations = {GENERATIONS}
population = {POPULATION}
seed = 1
[constraints]
completion = 1.0
[[parameters]]
path = "outer.k_p"
[[parameters]]
path = "inner.k_p_rate"
[base]
duration = {DURATION}
[envelope]
seed = 1
tuning = {TUNING}
validation = {VALIDATION}
[envelope.fields]
ball_mass = [0.4, 0.65]   # near the reference ball, where every run flies the whole horizon: runs cost alike
"""


def _one(
    fmu_path: Path, spec: Path, n_workers: int, work: Path, root: Path
) -> dict[str, Any]:
    from distributed import Client

    from bench.campaign import warm_up
    from sim.campaign.cluster import ClusterOptions, local_cluster
    from sim.campaign.tune import load_tuning, tune

    fmu = fmu_path.read_bytes()
    job = load_tuning(spec, fmu, root=root)
    out = work / f"tune-{n_workers}"
    shutil.rmtree(out, ignore_errors=True)
    cluster = local_cluster(n_workers)
    client = Client(cluster)
    try:
        warmup = warm_up(client, fmu, n_workers)
        t0 = time.perf_counter()
        res = tune(
            job, out, ClusterOptions(scheduler=cluster.scheduler_address), fmu,
            progress=False,
        )  # fmt: skip
        wall = time.perf_counter() - t0
    finally:
        client.close()
        cluster.close()
    from sim.campaign.store import read_runs

    rows = read_runs(Path(res["dir"]) / "runs.parquet").to_pylist()
    if len(rows) != RUNS:
        raise RuntimeError(f"the tuner flew {len(rows)} runs, expected {RUNS}")
    bad = [r for r in rows if r["status"] == "error"]
    if bad:
        raise RuntimeError(
            f"{len(bad)} tuner runs failed: {bad[0]['cause']} {bad[0]['message'][:200]}"
        )
    busy = sum(r["task_wall_time"] for r in rows)
    return {
        "workers": n_workers,
        "runs": len(rows),
        "wall_s": wall,
        "runs_per_minute": 60.0 * len(rows) / wall,
        "warmup_s": warmup,
        # busy task time / (workers × wall): what of the tuner's wall time the workers spent flying
        "worker_utilisation": busy / (n_workers * wall),
        "verdict": res["validation"]["comparison"]["verdict"],
    }


def tune_figures(fmu_path: Path, work: Path, root: Path) -> dict[str, Any]:
    work.mkdir(parents=True, exist_ok=True)
    spec = work / "bench-tune.toml"
    spec.write_text(SPEC)
    load0 = list(os.getloadavg())
    one = _one(fmu_path, spec, 1, work, root)
    two = _one(fmu_path, spec, 2, work, root)
    return {
        "spec": {
            "generations": GENERATIONS,
            "population": POPULATION,
            "tuning_scenarios": TUNING,
            "validation_scenarios": VALIDATION,
            "duration_s": DURATION,
            "runs": RUNS,
        },
        "one_worker": one,
        "two_workers": two,
        "speedup": one["wall_s"] / two["wall_s"],
        "load_average": {"start": load0, "end": list(os.getloadavg())},
        "cpu_count": os.cpu_count(),
    }


def main() -> None:  # pragma: no cover - manual use: python -m bench.tune
    import json

    repo = Path(__file__).resolve().parents[1]
    figures = tune_figures(
        repo / "build" / "FunnelMRAC.fmu", repo / "build" / "bench", repo
    )
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":  # pragma: no cover
    main()
