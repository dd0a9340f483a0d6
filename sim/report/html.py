"""``results/report.html``: the experiment on one self-contained page (:mod:`sim.report.html_page`).

The claims with their verdicts and numbers, the animation of the off-nominal funnel run, the summary's run table
and η-case table (the same lines as ``summary.md``, :class:`sim.report.summary.Summary`), Figs. 3–7 and each run's
metadata (FMU hash, gains, versions) from its JSON sidecar.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from sim.records import fmt
from sim.report import html_page as hp
from sim.report.results import RunData
from sim.report.summary import Summary, yaw_reference_line

ANIMATED_RUN = ("offnominal", "funnel")
"""The run whose animation the report shows: the paper's point, the funnel carrying the unknown ball."""
CAPTIONS: Mapping[str, str] = {
    "fig3_path": "Fig. 3 — user trajectory and flown tracking-marker paths",
    "fig4_error": "Fig. 4 — tracking error norms",
    "fig5_thrust_nominal": "Fig. 5 — thrusts, nominal: applied (solid) and requested (dotted) against the band",
    "fig5_thrust_offnominal": "Fig. 5 — thrusts, off-nominal: applied (solid) and requested (dotted) against the band",
    "fig6_l2": "Fig. 6 — L2 norm of the tracking error",
    "fig7_funnel": "Fig. 7 — funnel diameter η_max − η² and the weighted error eᵀMe",
}


def animation_path(out_dir: Path) -> Path:
    """Where ``python -m sim animate`` writes the animated run's MP4 (beside its CSV)."""
    condition, controller = ANIMATED_RUN
    return out_dir / condition / f"{controller}.mp4"


def _claims(summary: Summary) -> str:
    rows = []
    for cid, c in summary.claims.items():
        verdict = (
            '<span class="holds">holds</span>'
            if c.holds
            else '<span class="fails">does not hold</span>'
        )
        rows.append([hp.esc(cid), verdict, hp.esc(c.text())])
    return hp.table(["claim", "verdict", "what was measured"], rows, "claims", raw=True)


def _animation(
    runs: Mapping[str, RunData], video: Path | None, problem: str | None
) -> str:
    rid = "/".join(ANIMATED_RUN)
    run = runs.get(rid)
    if run is None:
        return f"<p>{hp.esc(rid)} was not run: nothing to animate.</p>"
    if video is None:
        why = f" ({hp.esc(problem)})" if problem else ""
        return (
            f"<p>No animation of {hp.esc(rid)}{why}: render it with "
            f"<code>python -m sim animate {hp.esc(run.csv_path)}</code>, then <code>python -m sim report</code>.</p>"
        )
    return hp.video(
        video,
        f"{rid}, real time: the vehicle (rotors coloured by their thrust in the band, red while the request is "
        "outside it), the rope through its nodes and the ball, the user path (dashed) and the flown path; right, "
        f"the funnel eᵀMe against η_max − η² and the motor thrusts against the band. From {run.csv_path.name} and "
        "its rope series (python -m sim animate).",
    )


def _metadata(runs: Mapping[str, RunData]) -> str:
    rows = []
    gains: dict[str, object] = {}
    for rid, r in runs.items():
        rec, f = r.record, r.record.fmu
        versions = ", ".join(f"{k} {v}" for k, v in (rec.versions or {}).items())
        if f is not None and f.gains is not None:
            gains.setdefault(
                f.gains.source,
                f.gains.values if f.gains.values is not None else f.gains.error,
            )
        rows.append(
            [
                rid,
                rec.created or "—",
                rec.git_commit or "—",
                f.sha256 if f is not None and f.sha256 else "—",
                f.generation_tool if f is not None and f.generation_tool else "—",
                f.gains.source if f is not None and f.gains is not None else "—",
                fmt(f.yaw_reference if f is not None else None),
                versions or "—",
                fmt(rec.wall_total(), 3),
                fmt(rec.real_time_factor, 3),
            ]
        )
    header = ["run", "created", "git commit", "FMU SHA-256", "FMU generation tool", "gains file",
              "yaw reference", "versions", "wall s", "RTF"]  # fmt: skip
    parts = [hp.table(header, rows, "metadata")]
    for source, values in gains.items():
        parts.append(
            f"<details><summary>gains <code>{hp.esc(source)}</code></summary>"
            f"<pre>{hp.esc(json.dumps(values, indent=2))}</pre></details>"
        )
    for rid, r in runs.items():
        if r.record.fmu is not None:
            parts.append(
                f"<details><summary>FMU parameters of {hp.esc(rid)}</summary>"
                f"<pre>{hp.esc(json.dumps(dict(r.record.fmu.parameters), indent=2))}</pre></details>"
            )
    return "\n".join(parts)


def write_run_report(
    out_dir: Path,
    summary: Summary,
    runs: Mapping[str, RunData],
    figures: Sequence[Path],
    video: Path | None,
    problem: str | None = None,
) -> Path:
    """``<out_dir>/report.html``; ``video``: the animated run's MP4 to embed (None: say why not, ``problem``,
    and how to make it)."""
    md = hp.markdown_html
    body = [
        f"<h1>{hp.esc(summary.title())}</h1>",
        md(summary.conventions_text(), out_dir),
        md("\n".join(summary.vehicle_note()), out_dir),
        "<h2>Claims C1–C5</h2>",
        _claims(summary),
        "<h2>The off-nominal funnel run</h2>",
        _animation(runs, video, problem),
        "<h2>Runs</h2>",
        md("\n".join(summary.run_table()), out_dir),
        md(yaw_reference_line(summary.runs), out_dir),
        md(summary.shared_gains.markdown(), out_dir),
    ]
    if summary.missing_runs:
        body.append(md(f"Not run: {', '.join(summary.missing_runs)}.", out_dir))
    eta = summary.eta_case_table()
    if eta:
        body += ["<h2>The η law</h2>", md("\n".join(eta), out_dir)]
    if figures:
        body.append("<h2>Figures 3–7</h2>")
        body += [hp.figure(p, CAPTIONS.get(p.stem, p.stem)) for p in figures]
    body += ["<h2>Run metadata</h2>", _metadata(runs)]
    return hp.write(out_dir / hp.REPORT_NAME, summary.title(), body)
