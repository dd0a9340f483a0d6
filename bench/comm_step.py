"""The longest communication step the loop tolerates (issue 11, finding 5), measured on the product's plant.

``python -m bench.comm_step [--steps 0.005 0.01 ...] [--conditions offnominal] [--out build/comm-step]``

Flies the lemniscate through the real master (:func:`sim.run.master.run_mission`) with communication steps h: the FMU
splits a step longer than 5 ms into 5-ms controller ticks with the measurements held, and the plant advances h
per master step with its solver at 5 ms (``substeps`` = h / 5 ms), so what changes between rows is only how long
the loop runs open between measurements (``--plant-solver-step comm``: the solver steps h instead, which
shows what the plant itself tolerates). Per row: ‖e‖ = ``error.norm`` (‖x − x_ref‖) and the tracking error
``error.user_norm`` as RMS over the run, and the time and cause of a divergence. A benchmark: it reports, it
asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.report.metrics import rms
from sim.report.results import FloatArray, read_csv
from sim.run.config import CONDITIONS, RunConfig
from sim.run.master import DEFAULT_FMU, SimulationDiverged, run_mission

TICK = 0.005
"""s; the FMU's controller tick."""
DEFAULT_STEPS = (0.005, 0.0075, 0.010, 0.0125, 0.015, 0.020, 0.025)


@dataclass(frozen=True)
class Row:
    condition: str
    controller: str
    step: float
    error_rms: float
    user_error_rms: float
    h_min: float
    """min funnel.H over the run (the funnel holds while > 0; 1 without funnel)."""
    simulated_s: float
    diverged_at: float | None
    cause: str

    def cells(self) -> list[str]:
        div = (
            f"{self.diverged_at:.2f} s ({self.cause})"
            if self.diverged_at is not None
            else "—"
        )
        return [
            f"{self.condition}/{self.controller}",
            f"{self.step * 1e3:g}",
            f"{self.error_rms:.4f}",
            f"{self.user_error_rms:.4f}",
            f"{self.h_min:.3f}",
            f"{self.simulated_s:.2f}",
            div,
        ]


def _finite(cols: dict[str, FloatArray], name: str) -> FloatArray:
    """A column without the NaN of a diverged last row."""
    c = cols.get(name, np.zeros(0))
    return c[np.isfinite(c)]


def fly(
    condition: str,
    controller: str,
    step: float,
    fmu: Path,
    out: Path,
    plant_at_tick: bool = True,
) -> Row:
    substeps = max(1, round(step / TICK)) if plant_at_tick else 1
    config = RunConfig(
        condition=condition,  # type: ignore[arg-type]  # checked by RunConfig
        controller=controller,  # type: ignore[arg-type]  # as condition
        step=step,
        substeps=substeps,
    )
    try:
        result = run_mission(
            config, fmu_path=fmu, out_dir=out, progress=False, fmu_logging="off"
        )
    except SimulationDiverged as exc:
        # the partial log is written up to the last step flown
        cols = read_csv(exc.csv_path) if exc.csv_path is not None else {}
        e, eu = _finite(cols, "error.norm"), _finite(cols, "error.user_norm")
        h_min = float(np.min(_finite(cols, "funnel.H"), initial=np.inf))
        return Row(
            condition, controller, step, rms(e), rms(eu), h_min, exc.time,
            exc.time, exc.cause,
        )  # fmt: skip
    n = result.record.steps_completed or 0
    return Row(
        condition,
        controller,
        step,
        rms(result.log.column("error.norm")[:n]),
        rms(result.log.column("error.user_norm")[:n]),
        float(np.min(result.log.column("funnel.H")[:n])),
        n * step,
        None,
        "",
    )


HEADER = [
    "run",
    "comm step (ms)",
    "‖e‖ RMS",
    "tracking RMS",
    "min H",
    "flown (s)",
    "diverged",
]


def markdown(rows: Sequence[Row]) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(r.cells()) + " |" for r in rows]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.comm_step", description=__doc__)
    p.add_argument("--steps", type=float, nargs="+", default=list(DEFAULT_STEPS))
    p.add_argument(
        "--conditions", nargs="+", choices=CONDITIONS, default=["offnominal"]
    )
    p.add_argument("--controllers", nargs="+", default=["funnel", "classical"])
    p.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    p.add_argument(
        "--plant-solver-step",
        choices=("tick", "comm"),
        default="tick",
        help="tick: the plant solver at 5 ms (substeps = h / 5 ms, default); comm: one solver step per "
        "communication step",
    )
    p.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = p.parse_args(argv)
    rows: list[Row] = []
    with tempfile.TemporaryDirectory() as tmp:
        for condition in args.conditions:
            for controller in args.controllers:
                for step in args.steps:
                    row = fly(
                        condition,
                        controller,
                        step,
                        args.fmu,
                        Path(tmp),
                        plant_at_tick=args.plant_solver_step == "tick",
                    )
                    print(" | ".join(row.cells()), flush=True)
                    rows.append(row)
    print(markdown(rows))
    if args.json is not None:
        args.json.write_text(
            json.dumps([r.__dict__ for r in rows], indent=2, default=str) + "\n"
        )
    return 0 if all(math.isfinite(r.error_rms) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
