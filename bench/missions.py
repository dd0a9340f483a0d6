"""The four paper runs through the real co-simulation master (``sim.run.master.run_mission``), timed.

Per run and repetition: wall time (``Timers.total``: FMU load and setup, the loop, the CSV write), the real-time
factor (simulated seconds per wall second) and the share of that same run's wall time spent in the FMU + fmpy
calls, in the plant, in logging (per-step log rows plus the CSV write) and in the master's own per-step checks
and input packing. Repetitions are interleaved
(all four runs, then again) so that a slow spell of the machine does not land on one run only.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from bench.stats import Summary
from sim.run.config import PAPER_RUNS, RunConfig, parse_run_id
from sim.run.master import LOOP_PARTS, PLANT_DRIVER, SimulationDiverged, run_mission

RUN_IDS: tuple[str, ...] = tuple(f"{c}/{k}" for c, k in PAPER_RUNS)


@dataclass(frozen=True)
class Sample:
    wall_s: float
    simulated_s: float
    fmu_s: float
    plant_s: float
    logging_s: float
    master_s: float
    cpu_s: float
    """Process CPU time during the run: ≈ wall_s when the pinned core was not shared with other processes."""

    @property
    def rtf(self) -> float:
        return self.simulated_s / self.wall_s

    def share(self, part: str) -> float:
        return float(getattr(self, f"{part}_s")) / self.wall_s


@dataclass
class MissionFigures:
    samples: list[Sample] = field(default_factory=list)
    diverged: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, object]:
        if not self.samples:
            return {"diverged": self.diverged, "repetitions": 0}
        shares = {p: Summary.of(s.share(p) for s in self.samples) for p in LOOP_PARTS}
        other = Summary.of(
            1.0 - sum(s.share(p) for p in LOOP_PARTS) for s in self.samples
        )
        return {
            "wall_s": Summary.of(s.wall_s for s in self.samples).as_dict(),
            "rtf": Summary.of(s.rtf for s in self.samples).as_dict(),
            "simulated_s": self.samples[0].simulated_s,
            "share_fmu": shares["fmu"].median,
            "share_plant": shares["plant"].median,
            "share_logging": shares["logging"].median,
            "share_master": shares["master"].median,
            "share_other": other.median,
            "shares": {k: v.as_dict() for k, v in shares.items()}
            | {"other": other.as_dict()},
            # Simulated seconds per CPU second: what the RTF would be on an uncontended core. Informative; the
            # target is checked on wall time.
            "rtf_cpu": Summary.of(
                s.simulated_s / s.cpu_s for s in self.samples
            ).as_dict(),
            "cpu_over_wall": Summary.of(
                s.cpu_s / s.wall_s for s in self.samples
            ).as_dict(),
            "repetitions": len(self.samples),
            "diverged": self.diverged,
        }


def default_plant_loop() -> str:
    """The plant driver of ``run_mission`` (and so of ``make sim``)."""
    return PLANT_DRIVER


def config_of(run_id: str, duration: float | None = None) -> RunConfig:
    """The configuration of paper run ``condition/controller``, optionally shortened to ``duration`` s."""
    condition, controller = parse_run_id(run_id)
    if duration is None:
        return RunConfig(condition=condition, controller=controller)
    return RunConfig(condition=condition, controller=controller, duration=duration)


def time_run(config: RunConfig, fmu: Path, out_dir: Path) -> Sample:
    cpu0 = time.process_time()
    result = run_mission(config, fmu_path=fmu, out_dir=out_dir, progress=False)
    cpu = time.process_time() - cpu0
    t = result.timers
    simulated = float(result.metadata["simulated_time"])  # type: ignore[arg-type]  # a float in the JSON
    return Sample(
        wall_s=t.total,
        simulated_s=simulated,
        fmu_s=t.fmu,
        plant_s=t.plant,
        logging_s=t.logging + t.write,
        master_s=t.master,
        cpu_s=cpu,
    )


def mission_figures(
    fmu: Path,
    out_dir: Path,
    repetitions: int = 3,
    duration: float | None = None,
    runs: Sequence[str] = RUN_IDS,
    on_sample: Callable[[str, Sample], None] | None = None,
) -> dict[str, MissionFigures]:
    """``repetitions`` timed flights of each run; a diverged flight is recorded as such, never timed."""
    figures = {r: MissionFigures() for r in runs}
    todo = [(rep, r) for rep in range(repetitions) for r in runs]
    for _, run_id in tqdm(todo, desc="missions", unit="run"):
        config = config_of(run_id, duration)
        try:
            sample = time_run(config, fmu, out_dir)
        except SimulationDiverged as exc:
            figures[run_id].diverged.append(str(exc))
            continue
        figures[run_id].samples.append(sample)
        if on_sample is not None:
            on_sample(run_id, sample)
    return figures
