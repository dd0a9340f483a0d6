"""The two Rust-side figures: the core step (criterion, bench/criterion) and the step through the FMU's C ABI
(bench/c-abi, which imports the FMU with the `fmi` crate)."""

from __future__ import annotations

import json
import shutil
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path

from bench.paths import REPO, cargo, target_dir
from bench.stats import Summary

KINDS: tuple[str, ...] = ("funnel", "classical")
HARNESS_PACKAGE = "funnel-mrac-c-abi-bench"
HARNESS_BIN = "c-abi-bench"


@dataclass(frozen=True)
class CriterionSettings:
    """Criterion's own knobs; the defaults are what ``make bench`` uses."""

    sample_size: int = 50
    warm_up_s: float = 1.0
    measurement_s: float = 3.0

    def args(self) -> list[str]:
        return [
            "--sample-size",
            str(self.sample_size),
            "--warm-up-time",
            str(self.warm_up_s),
            "--measurement-time",
            str(self.measurement_s),
            "--noplot",
        ]


QUICK_CRITERION = CriterionSettings(sample_size=10, warm_up_s=0.05, measurement_s=0.2)


def _run(cmd: list[str], what: str) -> subprocess.CompletedProcess[str]:
    out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise RuntimeError(
            f"{what} failed (exit {out.returncode}): {' '.join(cmd)}\n"
            f"{out.stderr[-4000:]}"
        )
    return out


def criterion_samples(group: str, bench_id: str) -> list[float]:
    """ns per iteration of each criterion sample of ``group/bench_id`` (its ``new/sample.json``)."""
    path = target_dir() / "criterion" / group / bench_id / "new" / "sample.json"
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{path} missing: criterion did not write its samples for {group}/{bench_id}"
        ) from None
    iters, times = data["iters"], data["times"]
    if len(iters) != len(times) or not iters:
        raise ValueError(f"{path}: iters and times must be non-empty and equally long")
    return [t / i for t, i in zip(times, iters, strict=True)]


def core_step_ns(
    settings: CriterionSettings = CriterionSettings(), profile: str = "bench"
) -> dict[str, Summary]:
    """Runs ``cargo bench --bench core_step`` and summarizes ns per tick over criterion's samples.

    profile: cargo profile; ``dev`` lets the smoke test reuse ``cargo test``'s build instead of an optimized one.
    """
    shutil.rmtree(target_dir() / "criterion" / "core_step", ignore_errors=True)
    cmd = [cargo(), "bench", "-q", "-p", "funnel-mrac", "--bench", "core_step"]
    if profile != "bench":
        cmd += ["--profile", profile]
    _run([*cmd, "--", *settings.args()], "criterion core-step bench")
    return {k: Summary.of(criterion_samples("core_step", k)) for k in KINDS}


def extract_fmu(fmu: Path, into: Path) -> Path:
    """Unzips ``fmu`` into a fresh ``into`` and checks it holds what the harness loads."""
    shutil.rmtree(into, ignore_errors=True)
    into.mkdir(parents=True)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(into)
    for needed in ("modelDescription.xml", "binaries/linux64/FunnelMRAC.so"):
        if not (into / needed).is_file():
            raise FileNotFoundError(
                f"{fmu} has no {needed}: rebuild it with `make fmu`"
            )
    return into


@dataclass(frozen=True)
class CAbiResult:
    ns_per_step: dict[str, Summary]
    ns_per_step_thrusts_only: dict[str, Summary]
    max_thrust_diff_vs_core: dict[str, float]
    breakdown_ns: dict[str, dict[str, float]]
    real_outputs: int
    integer_outputs: int
    steps_per_sample: int
    measurements_dir: Path


def build_harness(profile: str = "release") -> Path:
    _run(
        [cargo(), "build", "-q", "-p", HARNESS_PACKAGE, "--profile", profile],
        "building the C-ABI harness",
    )
    folder = "debug" if profile == "dev" else profile
    return target_dir() / folder / HARNESS_BIN


def c_abi_step_ns(
    fmu: Path,
    measurements_dir: Path,
    samples: int = 30,
    warmup: int = 2,
    profile: str = "release",
    ticks: int | None = None,
) -> CAbiResult:
    """Times whole recorded missions through the C ABI; also dumps the replayed inputs for the fmpy bench."""
    exe = build_harness(profile)
    out = _run(
        [
            str(exe),
            "--fmu",
            str(fmu),
            "--samples",
            str(samples),
            "--warmup",
            str(warmup),
            "--dump-measurements",
            str(measurements_dir),
            *([] if ticks is None else ["--ticks", str(ticks)]),
        ],
        "the C-ABI harness",
    )
    report = json.loads(out.stdout)
    kinds = report["kinds"]
    return CAbiResult(
        ns_per_step={k: Summary.of(kinds[k]["ns_per_step"]) for k in KINDS},
        ns_per_step_thrusts_only={
            k: Summary.of(kinds[k]["ns_per_step_thrusts_only"]) for k in KINDS
        },
        max_thrust_diff_vs_core={
            k: float(kinds[k]["max_thrust_diff_vs_core"]) for k in KINDS
        },
        breakdown_ns={k: dict(kinds[k]["breakdown_ns"]) for k in KINDS},
        real_outputs=int(report["real_outputs_per_step"]),
        integer_outputs=int(report["integer_outputs_per_step"]),
        steps_per_sample=int(report["steps_per_sample"]),
        measurements_dir=measurements_dir,
    )
