"""``python -m sim report``: read every run under the results directory, write ``summary.json``, ``summary.md``
(:mod:`sim.report.summary`), ``figures/*.png`` (:mod:`sim.report.figures`) and ``report.html``
(:mod:`sim.report.html`), the off-nominal funnel run's animation (:mod:`sim.report.animation`) embedded in it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sim.report.results import ReportError, load_runs
from sim.report.summary import Summary, summarize


@dataclass(frozen=True)
class Report:
    summary: Summary
    summary_json: Path
    summary_md: Path
    figures: list[Path]
    html: Path | None = None
    animation: Path | None = None
    animation_problem: str | None = None
    """Why the animated run has no animation in the report (its data, or no ffmpeg): the page says it too."""


def build_report(
    out_dir: Path | str = "results",
    *,
    figures: bool = True,
    html: bool = False,
    animate: bool = False,
    progress: bool = False,
) -> Report:
    """Read every run under ``out_dir``, write ``summary.json``, ``summary.md`` and ``figures/*.png``; with ``html``
    also ``report.html``, embedding the off-nominal funnel MP4 when it is there. ``animate``: render that MP4 first
    when it is missing or older than its CSV."""
    out = Path(out_dir)
    runs = load_runs(out)
    if not runs:
        raise ReportError(
            f"no runs under {out}/ (expected {out}/<condition>/<controller>.csv); run `python -m sim all` first"
        )
    summary = summarize(runs)
    figs: list[Path] = []
    if figures:
        from sim.report.figures import make_figures  # matplotlib only when drawing

        figs = make_figures(runs, out / "figures")
    summary.figures = [str(p) for p in figs]
    js, md = summary.write(out)
    if not html:
        return Report(summary, js, md, figs)
    from sim.report.html import ANIMATED_RUN, animation_path, write_run_report

    video = animation_path(out)
    animated = runs.get("/".join(ANIMATED_RUN))
    problem = None
    if animate and animated is not None and _stale(video, animated.csv_path):
        from sim.report.animation import AnimationError, AnimationOptions, render

        try:
            render(animated.csv_path, video, AnimationOptions(progress=progress))
        except AnimationError as exc:
            # the rest of the report stands without it (results flown before the rope series, say)
            problem = str(exc)
    shown = (
        video if animated is not None and not _stale(video, animated.csv_path) else None
    )
    page = write_run_report(out, summary, runs, figs, shown, problem)
    return Report(summary, js, md, figs, page, shown, problem)


def _stale(video: Path, csv: Path) -> bool:
    """No video, or one rendered before the run it shows was last flown."""
    return not video.is_file() or video.stat().st_mtime < csv.stat().st_mtime
