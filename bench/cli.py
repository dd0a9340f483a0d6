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


@dataclass
class Bench:
    """What every phase reads and fills: the arguments, the settings, the report document and the scratch paths."""

    args: argparse.Namespace
    s: Settings
    doc: dict[str, Any]
    unpinned: set[int] | None = None
    """The CPUs this process could use before the Python phases were pinned to one (None: not pinned yet, or
    unsupported)."""
    c_abi_done: bool = False

    @property
    def work(self) -> Path:
        path: Path = self.args.work
        return path

    @property
    def fmu_dir(self) -> Path:
        return self.work / "fmu"

    @property
    def measurements(self) -> Path:
        return self.work / "measurements"

    def fmu(self) -> Path:
        return require_fmu(self.args.fmu)

    @contextlib.contextmanager
    def all_cpus(self) -> Iterator[None]:
        # What measures scaling across cores: its Dask workers must not inherit the one-CPU pin of the Python
        # benchmarks (pinned, two workers share one core: a "speed-up" of ≈ 0.85×, measured).
        pinned_to = os.sched_getaffinity(0) if self.unpinned is not None else None
        if self.unpinned is not None:
            os.sched_setaffinity(0, self.unpinned)
        try:
            yield
        finally:
            if pinned_to is not None:
                os.sched_setaffinity(0, pinned_to)


def _core(r: Bench) -> None:
    from bench.rust import core_step_ns

    figures = core_step_ns(r.s.criterion, r.s.cargo_profile_bench)
    r.doc["core_step_ns"] = {k: v.as_dict() for k, v in figures.items()}


def _c_abi(r: Bench) -> None:
    from bench.rust import c_abi_step_ns, extract_fmu

    fmu = r.fmu()
    r.doc["fmu"] = {
        "path": str(fmu),
        "sha256": hashlib.sha256(fmu.read_bytes()).hexdigest(),
    }
    # The harness imports the .fmu itself; the extracted copy is for the fmpy bench.
    extract_fmu(fmu, r.fmu_dir)
    res = c_abi_step_ns(
        fmu,
        r.measurements,
        r.s.c_abi_samples,
        r.s.c_abi_warmup,
        r.s.cargo_profile_release,
        r.s.c_abi_ticks,
    )
    r.doc["c_abi_step_ns"] = {k: v.as_dict() for k, v in res.ns_per_step.items()}
    r.doc["c_abi_step_ns_thrusts_only"] = {
        k: v.as_dict() for k, v in res.ns_per_step_thrusts_only.items()
    }
    r.doc["c_abi_detail"] = {
        "per_step": f"fmi2SetReal(13 inputs) + fmi2DoStep + fmi2GetReal({res.real_outputs} outputs)"
        f" + fmi2GetInteger({res.integer_outputs} outputs)",
        "steps_per_sample": res.steps_per_sample,
        "max_thrust_diff_vs_core_N": res.max_thrust_diff_vs_core,
        "breakdown_ns_per_call": res.breakdown_ns,
    }
    r.c_abi_done = True


def _instructions(r: Bench) -> None:
    from bench import instructions as ins
    from bench.rust import build_harness

    if not ins.available():
        r.doc["instructions_per_tick"] = {
            "skipped": "valgrind/callgrind_annotate not installed"
        }
        return
    harness = build_harness(r.s.cargo_profile_release)
    ticks = r.s.c_abi_ticks or ins.MISSION_TICKS
    r.doc["instructions_per_tick"] = {
        k: ins.count_kind(harness, r.fmu(), k, r.work / "callgrind", ticks)
        for k in ("funnel", "classical")
    }
    for n in ins.LATENCY_TICKS:
        r.doc["instructions_per_tick"][ins.latency_key(n)] = ins.count_kind(
            harness,
            r.fmu(),
            "funnel",
            r.work / "callgrind",
            ticks,
            latency=n * ins.TICK,
        )


def _fmpy(r: Bench) -> None:
    from bench.fmpy_step import fmpy_step_us

    if not r.c_abi_done:
        raise RuntimeError(
            "the fmpy bench replays the C-ABI harness's inputs: run it with --only c_abi,fmpy"
        )
    res = fmpy_step_us(
        r.fmu_dir,
        r.measurements / "funnel.csv",
        "funnel",
        r.s.fmpy_samples,
        r.s.fmpy_max_steps,
    )
    r.doc["fmpy_step_us"] = res.master_path_us.as_dict()
    r.doc["fmpy_step_us_list_api"] = res.list_api_us.as_dict()
    r.doc["fmpy_detail"] = {
        "controller": "funnel",
        "steps_per_sample": res.steps_per_sample,
        "per_step": "setReal + doStep + getReal (every Real output) + getInteger, as sim.run.master",
    }


def _plant(r: Bench) -> None:
    from bench.missions import default_plant_loop
    from bench.plant_step import plant_step_us
    from bench.targets import plant_scaling

    doc = r.doc
    default = default_plant_loop()
    for loop in (default, other_loop(default)):
        res = plant_step_us(
            steps=r.s.plant_steps,
            warmup=r.s.plant_warmup,
            repeats=r.s.plant_repeats,
            loop=loop,
        )
        suffix = "" if loop == default else f"_{loop}_loop"
        doc[f"plant_step_us{suffix}"] = {k: v.as_dict() for k, v in res.step_us.items()}
        doc[f"plant_step_mean_us{suffix}"] = res.mean_us
    doc["plant_loop"] = {"default": default, "other": other_loop(default)}
    doc["plant_scaling"] = plant_scaling(doc["plant_step_us"])
    doc["plant_scaling_other_loop"] = plant_scaling(
        doc[f"plant_step_us_{other_loop(default)}_loop"]
    )


def _missions(r: Bench) -> None:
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

    runs = r.work / "runs"
    loop = default_plant_loop()
    pairs = ReplayFigures(REPLAYED_RUN, loop)
    config = config_of(REPLAYED_RUN, r.s.mission_duration)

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
        r.fmu(),
        runs,
        r.s.mission_repetitions,
        r.s.mission_duration,
        on_sample=replay_after,
    )
    r.doc["missions"] = {k: v.as_dict() for k, v in figures.items()}
    r.doc["missions_plant_loop"] = loop
    r.doc["plant_replay"] = pairs.as_dict()
    if pairs.ratios:
        r.doc["mission_over_bare_plant"] = Summary.of(pairs.ratios).median


def _profile(r: Bench) -> None:
    from bench.profile import profile_run

    walls = {
        k: v["wall_s"]["median"]
        for k, v in (r.doc.get("missions") or {}).items()
        if "wall_s" in v
    }
    worst = max(walls, key=walls.__getitem__) if walls else "offnominal/funnel"
    r.doc["profile"] = profile_run(worst, r.fmu(), r.work, r.s.profile_duration)


def _campaign(r: Bench) -> None:
    """The same 8-run campaign on 1 and 2 local Dask workers (bench/campaign.py); skipped by --quick: it
    starts two clusters, and tests/python/test_campaign*.py already exercise the machinery."""
    if r.args.quick:
        r.doc["campaign"] = {"skipped": "quick mode"}
        return
    from bench.campaign import campaign_figures

    with r.all_cpus():
        r.doc["campaign"] = campaign_figures(r.fmu())


def _tune(r: Bench) -> None:
    """The tuner's runs/min on 1 and 2 local Dask workers (bench/tune.py); skipped by --quick, as the
    campaign is (tests/python/test_tune.py exercises the tuner)."""
    if r.args.quick:
        r.doc["tune"] = {"skipped": "quick mode"}
        return
    from bench.tune import tune_figures

    with r.all_cpus():
        r.doc["tune"] = tune_figures(r.fmu(), r.work / "tune", REPO)


@dataclass(frozen=True)
class Phase:
    name: str
    """What ``--only`` selects it by, and its key in the report's ``errors`` and ``phase_seconds``."""
    body: Callable[[Bench], None]
    pinned: bool
    """Timed pinned to one CPU (``--cpu``): the Python benchmarks. The Rust ones run before the pin, on every CPU
    (their cargo builds too); the pin is taken at the first pinned phase of the table, selected or not."""


PHASE_TABLE: tuple[Phase, ...] = (
    Phase("core", _core, pinned=False),
    Phase("c_abi", _c_abi, pinned=False),
    Phase("instructions", _instructions, pinned=False),
    Phase("fmpy", _fmpy, pinned=True),
    Phase("plant", _plant, pinned=True),
    Phase("missions", _missions, pinned=True),
    Phase("profile", _profile, pinned=True),
    Phase("campaign", _campaign, pinned=True),
    Phase("tune", _tune, pinned=True),
)
"""Every benchmark in the order it runs."""

PHASES: tuple[str, ...] = tuple(p.name for p in PHASE_TABLE)


def _run_phase(r: Bench, phase: Phase) -> None:
    if phase.name not in r.args.phases:
        return
    print(f"[bench] {phase.name} …", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    try:
        phase.body(r)
    # One failing benchmark must not lose the others' figures; the error is reported.
    except Exception as exc:
        r.doc["errors"][phase.name] = f"{type(exc).__name__}: {exc}"
        print(f"[bench] {phase.name} FAILED: {exc}", file=sys.stderr)
        traceback.print_exc(file=sys.stderr)
    r.doc["phase_seconds"][phase.name] = round(time.perf_counter() - t0, 2)


def _pin_python(r: Bench, load_at_start: list[float] | None) -> None:
    r.unpinned = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    pinned = _pin(r.args.cpu)
    r.doc["machine"] = _machine(pinned)
    r.doc["machine"]["load_average_at_start"] = load_at_start


def _ratios(doc: dict[str, Any]) -> None:
    """The figures derived from two phases' figures, where both ran."""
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
    args.work.mkdir(parents=True, exist_ok=True)
    r = Bench(args, s, doc)

    t_all = time.perf_counter()
    # Other processes on the machine inflate every figure: the load averages say how quiet it was.
    load_at_start = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    pinned = False
    for phase in PHASE_TABLE:
        if phase.pinned and not pinned:
            _pin_python(r, load_at_start)
            pinned = True
        _run_phase(r, phase)
    doc["total_seconds"] = round(time.perf_counter() - t_all, 1)
    _ratios(doc)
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
