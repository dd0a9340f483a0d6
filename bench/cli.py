"""The benchmark driver behind ``python -m bench`` (see ``bench/__main__.py`` for the thread set-up)."""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import logging
import os
import platform
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.paths import FMU, REPO, WORK, require_fmu
from bench.report import finish
from bench.rust import QUICK_CRITERION, CriterionSettings
from bench.stats import Summary

PHASES: tuple[str, ...] = (
    "core",
    "c_abi",
    "instructions",
    "fmpy",
    "plant",
    "missions",
    "profile",
    "campaign",
    "tune",
)


@dataclass(frozen=True)
class Settings:
    """How much of each benchmark to run; ``quick`` is the smoke test's few iterations."""

    criterion: CriterionSettings
    cargo_profile_bench: str
    cargo_profile_release: str
    c_abi_samples: int
    c_abi_warmup: int
    c_abi_ticks: int | None
    """Ticks per sample; None = the whole mission."""
    fmpy_samples: int
    fmpy_max_steps: int | None
    plant_steps: int
    plant_warmup: int
    plant_repeats: int
    mission_repetitions: int
    mission_duration: float | None
    profile_duration: float | None

    @classmethod
    def full(cls) -> Settings:
        return cls(
            criterion=CriterionSettings(),
            cargo_profile_bench="bench",
            cargo_profile_release="release",
            c_abi_samples=30,
            c_abi_warmup=2,
            c_abi_ticks=None,
            fmpy_samples=5,
            fmpy_max_steps=None,
            plant_steps=300,
            plant_warmup=20,
            plant_repeats=3,
            mission_repetitions=5,
            mission_duration=None,
            profile_duration=None,
        )

    @classmethod
    def quick(cls) -> Settings:
        """A few iterations of everything: the core bench on the debug build ``cargo test`` already made, the
        C-ABI harness in release (under callgrind a debug build would take a minute)."""
        return cls(
            criterion=QUICK_CRITERION,
            cargo_profile_bench="dev",
            cargo_profile_release="release",
            c_abi_samples=2,
            c_abi_warmup=0,
            c_abi_ticks=50,
            fmpy_samples=1,
            fmpy_max_steps=200,
            plant_steps=3,
            plant_warmup=1,
            plant_repeats=1,
            mission_repetitions=1,
            mission_duration=0.05,
            profile_duration=0.05,
        )


def _parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="python -m bench",
        description="Benchmarks of the controller step (core, C ABI, fmpy), the exudyn plant and the four "
        "paper missions; writes a JSON report and prints a table with the speed targets.",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=REPO / "build" / "bench.json",
        help="report path (default build/bench.json)",
    )
    p.add_argument(
        "--fmu",
        type=Path,
        default=FMU,
        help="controller FMU (default build/FunnelMRAC.fmu)",
    )
    p.add_argument(
        "--work",
        type=Path,
        default=WORK,
        help="scratch directory (default build/bench)",
    )
    p.add_argument(
        "--only",
        default=",".join(PHASES),
        help=f"comma-separated subset of {','.join(PHASES)}",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="a few iterations of each benchmark (smoke test)",
    )
    p.add_argument("--repetitions", type=int, help="mission repetitions (default 5)")
    p.add_argument(
        "--cpu",
        type=int,
        help="CPU to pin the Python benchmarks to (default: the last one allowed)",
    )
    args = p.parse_args(argv)
    phases = [x.strip() for x in args.only.split(",") if x.strip()]
    unknown = [x for x in phases if x not in PHASES]
    if unknown:
        p.error(f"--only: unknown phase(s) {unknown}; choose from {','.join(PHASES)}")
    args.phases = phases
    if args.repetitions is not None and args.repetitions < 1:
        p.error("--repetitions must be >= 1")
    return args


def other_loop(loop: str) -> str:
    return {"run": "step", "step": "run"}[loop]


def _pin(cpu: int | None) -> int | None:
    """Pins this process (and the exudyn threads it starts) to one CPU; returns it, or None where unsupported."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    allowed = sorted(os.sched_getaffinity(0))
    chosen = allowed[-1] if cpu is None else cpu
    if chosen not in allowed:
        raise SystemExit(
            f"--cpu {chosen}: not among the CPUs this process may use {allowed}"
        )
    os.sched_setaffinity(0, {chosen})
    return chosen


def _machine(pinned: int | None) -> dict[str, Any]:
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return {
        "cpu_model": model,
        "logical_cpus": os.cpu_count(),
        "python_pinned_to_cpu": pinned,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "git_commit": commit,
    }


def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    logging.basicConfig(
        level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s"
    )
    s = Settings.quick() if args.quick else Settings.full()
    if args.repetitions is not None:
        s = Settings(**{**s.__dict__, "mission_repetitions": args.repetitions})
    doc: dict[str, Any] = {
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "mode": "quick" if args.quick else "full",
        "settings": {
            k: (v.__dict__ if hasattr(v, "__dict__") else v)
            for k, v in s.__dict__.items()
        },
        "errors": {},
        "phase_seconds": {},
    }
    work: Path = args.work
    work.mkdir(parents=True, exist_ok=True)
    fmu_dir = work / "fmu"
    measurements = work / "measurements"
    state: dict[str, Any] = {}

    def phase(name: str, body: Callable[[], None]) -> None:
        if name not in args.phases:
            return
        print(f"[bench] {name} …", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        try:
            body()
        # One failing benchmark must not lose the others' figures; the error is reported.
        except Exception as exc:
            doc["errors"][name] = f"{type(exc).__name__}: {exc}"
            print(f"[bench] {name} FAILED: {exc}", file=sys.stderr)
            traceback.print_exc(file=sys.stderr)
        doc["phase_seconds"][name] = round(time.perf_counter() - t0, 2)

    def core() -> None:
        from bench.rust import core_step_ns

        figures = core_step_ns(s.criterion, s.cargo_profile_bench)
        doc["core_step_ns"] = {k: v.as_dict() for k, v in figures.items()}

    def c_abi() -> None:
        from bench.rust import c_abi_step_ns, extract_fmu

        fmu = require_fmu(args.fmu)
        doc["fmu"] = {
            "path": str(fmu),
            "sha256": hashlib.sha256(fmu.read_bytes()).hexdigest(),
        }
        # The harness imports the .fmu itself; the extracted copy is for the fmpy bench.
        extract_fmu(fmu, fmu_dir)
        r = c_abi_step_ns(
            fmu,
            measurements,
            s.c_abi_samples,
            s.c_abi_warmup,
            s.cargo_profile_release,
            s.c_abi_ticks,
        )
        doc["c_abi_step_ns"] = {k: v.as_dict() for k, v in r.ns_per_step.items()}
        doc["c_abi_step_ns_thrusts_only"] = {
            k: v.as_dict() for k, v in r.ns_per_step_thrusts_only.items()
        }
        doc["c_abi_detail"] = {
            "per_step": f"fmi2SetReal(13 inputs) + fmi2DoStep + fmi2GetReal({r.real_outputs} outputs)"
            f" + fmi2GetInteger({r.integer_outputs} outputs)",
            "steps_per_sample": r.steps_per_sample,
            "max_thrust_diff_vs_core_N": r.max_thrust_diff_vs_core,
            "breakdown_ns_per_call": r.breakdown_ns,
        }
        state["c_abi_done"] = True

    def instructions() -> None:
        from bench import instructions as ins
        from bench.rust import build_harness

        if not ins.available():
            doc["instructions_per_tick"] = {
                "skipped": "valgrind/callgrind_annotate not installed"
            }
            return
        harness = build_harness(s.cargo_profile_release)
        ticks = s.c_abi_ticks or ins.MISSION_TICKS
        doc["instructions_per_tick"] = {
            k: ins.count_kind(
                harness, require_fmu(args.fmu), k, work / "callgrind", ticks
            )
            for k in ("funnel", "classical")
        }
        for n in ins.LATENCY_TICKS:
            doc["instructions_per_tick"][ins.latency_key(n)] = ins.count_kind(
                harness,
                require_fmu(args.fmu),
                "funnel",
                work / "callgrind",
                ticks,
                latency=n * ins.TICK,
            )

    def fmpy() -> None:
        from bench.fmpy_step import fmpy_step_us

        if not state.get("c_abi_done"):
            raise RuntimeError(
                "the fmpy bench replays the C-ABI harness's inputs: run it with --only c_abi,fmpy"
            )
        r = fmpy_step_us(
            fmu_dir,
            measurements / "funnel.csv",
            "funnel",
            s.fmpy_samples,
            s.fmpy_max_steps,
        )
        doc["fmpy_step_us"] = r.master_path_us.as_dict()
        doc["fmpy_step_us_list_api"] = r.list_api_us.as_dict()
        doc["fmpy_detail"] = {
            "controller": "funnel",
            "steps_per_sample": r.steps_per_sample,
            "per_step": "setReal + doStep + getReal (every Real output) + getInteger, as sim.run.master",
        }

    def plant() -> None:
        from bench.missions import default_plant_loop
        from bench.plant_step import plant_step_us
        from bench.targets import plant_scaling

        default = default_plant_loop()
        for loop in (default, other_loop(default)):
            r = plant_step_us(
                steps=s.plant_steps,
                warmup=s.plant_warmup,
                repeats=s.plant_repeats,
                loop=loop,
            )
            suffix = "" if loop == default else f"_{loop}_loop"
            doc[f"plant_step_us{suffix}"] = {
                k: v.as_dict() for k, v in r.step_us.items()
            }
            doc[f"plant_step_mean_us{suffix}"] = r.mean_us
        doc["plant_loop"] = {"default": default, "other": other_loop(default)}
        doc["plant_scaling"] = plant_scaling(doc["plant_step_us"])
        doc["plant_scaling_other_loop"] = plant_scaling(
            doc[f"plant_step_us_{other_loop(default)}_loop"]
        )

    def missions() -> None:
        from bench.missions import (
            Sample,
            config_of,
            default_plant_loop,
            mission_figures,
        )
        from bench.plant_replay import (
            REPLAYED_RUN,
            ReplayFigures,
            Timing,
            recorded_thrusts,
            replay,
        )

        runs = work / "runs"
        loop = default_plant_loop()
        pairs = ReplayFigures(REPLAYED_RUN, loop)
        config = config_of(REPLAYED_RUN, s.mission_duration)

        def replay_after(run_id: str, sample: Sample) -> None:
            # Right after its mission, in the same process: the pair shares the machine's conditions.
            if run_id == REPLAYED_RUN:
                thrusts = recorded_thrusts(
                    runs / config.condition / f"{config.controller}.csv"
                )
                pairs.add(
                    Timing(sample.wall_s, sample.cpu_s),
                    replay(config, thrusts, loop),
                    sample.simulated_s,
                )

        figures = mission_figures(
            require_fmu(args.fmu),
            runs,
            s.mission_repetitions,
            s.mission_duration,
            on_sample=replay_after,
        )
        doc["missions"] = {k: v.as_dict() for k, v in figures.items()}
        doc["missions_plant_loop"] = loop
        doc["plant_replay"] = pairs.as_dict()
        if pairs.ratios:
            doc["mission_over_bare_plant"] = Summary.of(pairs.ratios).median

    def profile() -> None:
        from bench.profile import profile_run

        walls = {
            k: v["wall_s"]["median"]
            for k, v in (doc.get("missions") or {}).items()
            if "wall_s" in v
        }
        worst = max(walls, key=walls.__getitem__) if walls else "offnominal/funnel"
        doc["profile"] = profile_run(
            worst, require_fmu(args.fmu), work, s.profile_duration
        )

    def campaign() -> None:
        """The same 8-run campaign on 1 and 2 local Dask workers (bench/campaign.py); skipped by --quick: it
        starts two clusters, and tests/python/test_campaign*.py already exercise the machinery."""
        if args.quick:
            doc["campaign"] = {"skipped": "quick mode"}
            return
        from bench.campaign import campaign_figures

        with all_cpus():
            doc["campaign"] = campaign_figures(require_fmu(args.fmu))

    def tune() -> None:
        """The tuner's runs/min on 1 and 2 local Dask workers (bench/tune.py); skipped by --quick, as the
        campaign is (tests/python/test_tune.py exercises the tuner)."""
        if args.quick:
            doc["tune"] = {"skipped": "quick mode"}
            return
        from bench.tune import tune_figures

        with all_cpus():
            doc["tune"] = tune_figures(require_fmu(args.fmu), work / "tune", REPO)

    @contextlib.contextmanager
    def all_cpus() -> Iterator[None]:
        # What measures scaling across cores: its Dask workers must not inherit the one-CPU pin of the Python
        # benchmarks (pinned, two workers share one core: a "speed-up" of ≈ 0.85×, measured).
        pinned_to = os.sched_getaffinity(0) if unpinned is not None else None
        if unpinned is not None:
            os.sched_setaffinity(0, unpinned)
        try:
            yield
        finally:
            if pinned_to is not None:
                os.sched_setaffinity(0, pinned_to)

    t_all = time.perf_counter()
    # Other processes on the machine inflate every figure: the load averages say how quiet it was.
    load_at_start = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    phase("core", core)
    phase("c_abi", c_abi)
    phase("instructions", instructions)
    unpinned = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    pinned = _pin(args.cpu)
    doc["machine"] = _machine(pinned)
    doc["machine"]["load_average_at_start"] = load_at_start
    phase("fmpy", fmpy)
    phase("plant", plant)
    phase("missions", missions)
    phase("profile", profile)
    phase("campaign", campaign)
    phase("tune", tune)
    doc["total_seconds"] = round(time.perf_counter() - t_all, 1)
    core_ns, c_abi_ns = doc.get("core_step_ns") or {}, doc.get("c_abi_step_ns") or {}
    # What the FMU glue and the C call cost on top of the core's own tick (1 = nothing).
    ratios = {
        k: c_abi_ns[k]["median"] / core_ns[k]["median"]
        for k in ("funnel", "classical")
        if k in core_ns and k in c_abi_ns
    }
    if ratios:
        doc["c_abi_over_core"] = ratios
    # The same ratio in callgrind instructions: what the load cannot move (the wall ratio above can even drop
    # below 1 when the core bench happens to run in a busier moment than the C-ABI one).
    counts = doc.get("instructions_per_tick") or {}
    by_count = {
        k: counts[k]["c_abi_tick"] / counts[k]["core_step"]
        for k in ("funnel", "classical")
        if isinstance(counts.get(k), dict)
    }
    if by_count:
        doc["c_abi_over_core_instructions"] = by_count
    doc["machine"]["load_average_at_end"] = (
        list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    )

    text, checks = finish(doc, args.out)
    print(text)
    print(
        f"\nwrote {args.out} (and {args.out.with_suffix('.txt')}) in {doc['total_seconds']} s"
    )
    misses = [c.name for c in checks if c.passed is False]
    if misses:
        print(f"targets missed: {', '.join(misses)}")
    if doc["errors"]:
        print(f"benchmarks that failed: {', '.join(doc['errors'])}", file=sys.stderr)
        return 1
    if doc["schema_problems"] and set(args.phases) == set(PHASES):
        print(f"incomplete report: {doc['schema_problems']}", file=sys.stderr)
        return 1
    return 0
