"""Smoke test of `python -m bench`: every benchmark runs a few iterations and reports sane figures.

It proves the benchmarks still work (the harnesses build, the FMU loads through its C ABI and fmpy, the plant
and the master run); it asserts nothing about speed, which is what `make bench` is for.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

from bench.instructions import LATENCY_TICKS, latency_key
from bench.report import schema_problems
from bench.stats import Summary
from bench.targets import evaluate, plant_scaling
from sim.run.master import LOOP_PARTS

REPO = Path(__file__).resolve().parents[2]


def _positive_summary(s: dict[str, float]) -> bool:
    return 0.0 < s["min"] <= s["median"] <= s["max"] and math.isfinite(s["max"])


def test_quick_bench_writes_every_figure(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "bench",
            "--quick",
            "--out",
            str(out),
            "--work",
            str(tmp_path / "work"),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    doc = json.loads(out.read_text())
    assert doc["errors"] == {}
    assert schema_problems(doc) == []
    for kind in ("funnel", "classical"):
        assert _positive_summary(doc["core_step_ns"][kind])
        assert _positive_summary(doc["c_abi_step_ns"][kind])
        # The C ABI must compute what the core computes, or its timing means nothing.
        assert doc["c_abi_detail"]["max_thrust_diff_vs_core_N"][kind] < 1e-9
    counts = doc["instructions_per_tick"]
    if "skipped" not in counts:
        for kind in ("funnel", "classical"):
            c = counts[kind]
            # The C-ABI tick wraps one core step, so it must count more instructions than the step alone.
            assert 0 < c["core_step"] < c["fmi2DoStep"] < c["c_abi_tick"], (kind, c)
        # Latency compensation predicts over one command per tick of latency: each costs instructions.
        ticks = [counts[latency_key(n)]["c_abi_tick"] for n in LATENCY_TICKS]
        assert counts["funnel"]["c_abi_tick"] < ticks[0] < ticks[1], ticks
    assert _positive_summary(doc["fmpy_step_us"])
    assert all(_positive_summary(s) for s in doc["plant_step_us"].values())
    for run_id, m in doc["missions"].items():
        assert m["diverged"] == [], run_id
        assert _positive_summary(m["wall_s"]) and _positive_summary(m["rtf"])
        parts = sum(m[f"share_{p}"] for p in LOOP_PARTS)
        assert 0.0 < parts <= 1.0 + 1e-9, (run_id, parts)
    replay = doc["plant_replay"]
    assert replay["repetitions"] >= 1 and _positive_summary(replay["wall_s"])
    assert doc["mission_over_bare_plant"] == replay["mission_over_bare_plant"]["median"]
    # The mission contains the plant's whole work and more: the ratio cannot fall below 1 by much.
    assert doc["mission_over_bare_plant"] > 0.5
    for kind in ("funnel", "classical"):
        assert doc["c_abi_over_core"][kind] > 0.0
    assert doc["profile"]["top_self_time"], "the profile ranked no function"
    # The table names every target with a verdict.
    verdicts = {t["name"]: t["verdict"] for t in doc["targets"]}
    assert set(verdicts.values()) <= {"PASS", "MISS"}, verdicts
    assert "C-ABI step funnel" in proc.stdout
    assert any(v in proc.stdout for v in ("PASS", "MISS"))


def test_summary_and_targets_on_known_figures() -> None:
    s = Summary.of([3.0, 1.0, 2.0, 10.0])
    assert (s.median, s.min, s.max, s.n) == (2.5, 1.0, 10.0, 4)
    linear = {
        f"offnominal_{n}": {"median": 7.0 * n, "min": 0, "max": 0}
        for n in (4, 10, 20, 40)
    }
    assert math.isclose(plant_scaling(linear)["max_slope"], 1.0)  # type: ignore[index]  # a JSON mapping
    quadratic = {k: {**v, "median": v["median"] ** 2} for k, v in linear.items()}
    doc = {
        "c_abi_step_ns": {"funnel": {"median": 2500.0}, "classical": {"median": 800.0}},
        "plant_scaling": plant_scaling(quadratic),
        "missions": {"offnominal/funnel": {"rtf": {"median": 9.9}, "share_fmu": 0.1}},
    }
    verdicts = {c.name: c.verdict for c in evaluate(doc)}
    assert verdicts["C-ABI step (funnel)"] == "MISS"
    assert verdicts["C-ABI step (classical)"] == "PASS"
    assert verdicts["plant cost vs rope elements (default loop)"] == "MISS"
    assert verdicts["RTF offnominal/funnel (1 core)"] == "MISS"
    assert verdicts["FMU+fmpy share offnominal/funnel"] == "PASS"
    assert verdicts["RTF offnominal/classical (1 core)"] == "N/A"


def test_plant_scaling_catches_a_superlinear_segment_that_a_fit_hides() -> None:
    # A fixed overhead keeps the whole-range fit below 1, but 10 -> 20 elements nearly triples the cost.
    kinked = {
        f"offnominal_{n}": {"median": c, "min": 0, "max": 0}
        for n, c in ((4, 100.0), (10, 110.0), (20, 300.0), (40, 400.0))
    }
    scaling = plant_scaling(kinked)
    assert scaling is not None
    assert scaling["fit_slope"] < 1.0
    assert scaling["max_slope_segment"] == "10->20" and scaling["max_slope"] > 1.4
    doc = {"plant_scaling": scaling, "plant_loop": {"default": "run", "other": "step"}}
    verdicts = {c.name: c.verdict for c in evaluate(doc)}
    assert verdicts["plant cost vs rope elements (run loop)"] == "MISS"
