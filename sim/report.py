"""``python -m sim report``: read every run under the results directory, write ``summary.json``, ``summary.md``
(:mod:`sim.summary`) and ``figures/*.png`` (:mod:`sim.figures`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sim.results import ReportError, load_runs
from sim.summary import Summary, summarize


@dataclass(frozen=True)
class Report:
    summary: Summary
    summary_json: Path
    summary_md: Path
    figures: list[Path]


def build_report(out_dir: Path | str = "results", *, figures: bool = True) -> Report:
    """Read every run under ``out_dir``, write ``summary.json``, ``summary.md`` and ``figures/*.png``."""
    out = Path(out_dir)
    runs = load_runs(out)
    if not runs:
        raise ReportError(
            f"no runs under {out}/ (expected {out}/<condition>/<controller>.csv); run `python -m sim all` first"
        )
    summary = summarize(runs)
    figs: list[Path] = []
    if figures:
        from sim.figures import make_figures  # matplotlib only when drawing

        figs = make_figures(runs, out / "figures")
    summary.figures = [str(p) for p in figs]
    js, md = summary.write(out)
    return Report(summary, js, md, figs)
