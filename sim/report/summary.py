"""The experiment's summary: per-run entries, the shared-gains premise and the claims C1–C5, rendered as
``summary.json`` and ``summary.md``.

Everything is recomputed from what the master wrote, so ``python -m sim report`` can be rerun on old results. A
diverged run is reported with its metrics up to the divergence; the claims that need it do not hold and say why.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

from sim.plant.airframe import DEFAULT_AIRFRAME, Airframe
from sim.records import JsonRecord, finite_or_none, fmt
from sim.report import metrics
from sim.report.claims import Claim, RunSummary, evaluate_claims
from sim.report.results import RunData, runs_airframe, thrust_band
from sim.run.config import ALL_RUNS
from sim.run.record import Divergence

OWN_GAINS: tuple[str, ...] = ("/controller", "/funnel")
"""Gains-file blocks that may legitimately differ between the controllers; everything else must be shared."""

CONVENTIONS: Mapping[str, object] = {
    "error": "‖e‖ = ‖x − x_ref‖ (FMU output error.norm); claims C1–C3 are decided on it",
    "user_error": "‖[p; v] − [p_user; v_user]‖ (error.user_norm), reported beside",
    "l2": "√(cumtrapz(t, ‖e‖²)) over the logged run",
    "l2_transient_cut_s": metrics.L2_TRANSIENT_CUT,
    "thrust_transient_cut_s": metrics.THRUST_TRANSIENT_CUT,
    "thrust_band_N": None,  # the flown airframe's, set by summarize
    "baseline": "adaptation off; reported beside the paper's runs, not part of any claim",
}


@dataclass(frozen=True)
class RunEntry(JsonRecord):
    """A run's entry of ``summary.json``: how it ended, its timers, then its metrics (inline)."""

    diverged: bool
    divergence: Divergence | None
    csv: str
    yaw_reference: str | None
    """The FMU's ``yaw_reference``; None for a run that predates the parameter."""
    simulated_time: float | None
    real_time_factor: float | None
    timers: dict[str, object] | None
    metrics: metrics.RunMetrics

    def to_json(self) -> dict[str, object]:
        out = {k: v for k, v in super().to_json().items() if k != "metrics"}
        return {**out, **self.metrics.to_json()}

    def status(self) -> str:
        d = self.divergence
        if d is None:
            return "completed"
        return f"diverged at {fmt(d.time)} s ({d.cause})"

    def markdown_row(self, run_id: str) -> str:
        m, th = self.metrics, self.metrics.thrust
        cells = [
            run_id,
            self.status(),
            fmt(m.error.rms),
            fmt(m.error.max),
            fmt(m.error.l2),
            fmt(m.user_error.rms),
            fmt(m.user_error.l2),
            f"{fmt(th.applied_min)}–{fmt(th.applied_max)}",
            f"{fmt(th.requested_min)}–{fmt(th.requested_max)}",
            f"{fmt(th.whole_run.saturated_fraction, 3)} / {fmt(th.after_transient.saturated_fraction, 3)}",
            fmt(m.min_H),
            fmt(m.wall_time, 3),
            fmt(self.real_time_factor, 3),
        ]
        return "| " + " | ".join(cells) + " |"


def run_summary(run: RunData, band: metrics.Band) -> tuple[RunEntry, RunSummary]:
    """The run's entry of ``summary.json`` and what the claims need of it (``band``: the airframe's, N)."""
    m = metrics.run_metrics(run.columns, wall_time=run.record.wall_total(), band=band)
    entry = RunEntry(
        diverged=run.diverged,
        divergence=run.divergence,
        csv=str(run.csv_path),
        yaw_reference=run.record.fmu.yaw_reference if run.record.fmu else None,
        simulated_time=run.record.simulated_time,
        real_time_factor=run.record.real_time_factor,
        timers=run.record.wall_time,
        metrics=m,
    )
    t, e = run.valid_error()
    curve = (t, metrics.l2_norm_history(t, e)) if t.size > 1 else None
    d = run.divergence
    return entry, RunSummary(m, run.diverged, d.text() if d else None, curve)


def yaw_reference_line(runs: Mapping[str, RunEntry]) -> str:
    """Which yaw reference the runs used: one name if they all agree, else each run's."""
    used = {rid: r.yaw_reference or "not recorded" for rid, r in runs.items()}
    kinds = set(used.values())
    which = (
        f"{kinds.pop()} in every run"
        if len(kinds) == 1
        else "; ".join(f"{rid} {y}" for rid, y in used.items())
    )
    return (
        f"Yaw reference (FMU parameter yaw_reference): {which}. smooth = C² from the initial yaw; "
        "tangent_step = the reference simulator's rule, which steps by 0.11 rad at t = 0.015 s."
    )


def _flatten(d: object, prefix: str = "") -> dict[str, object]:
    if isinstance(d, Mapping):
        out: dict[str, object] = {}
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}/{k}"))
        return out
    return {prefix: d}


@dataclass(frozen=True)
class SharedGains(JsonRecord):
    """The experiment's premise, checked on what was flown: every run used the same FMU, and the gains its
    controllers loaded differ only in :data:`OWN_GAINS`. ``identical`` is None when it cannot be told."""

    OPTIONAL: ClassVar[frozenset[str]] = frozenset(
        {"files", "excluded", "differences", "reason"}
    )

    same_fmu: bool
    fmu_sha256: list[str]
    identical: bool | None
    files: list[str] | None = None
    excluded: list[str] | None = None
    differences: list[str] | None = None
    reason: str | None = None

    def markdown(self) -> str:
        return (
            f"Same FMU for every run: {fmt(self.same_fmu)}; gains shared by the controllers identical "
            f"(all but {', '.join(self.excluded or [])}): {fmt(self.identical)}"
            + (
                f" — differences: {', '.join(self.differences)}"
                if self.differences
                else ""
            )
            + (f" ({self.reason})" if self.reason else "")
            + "."
        )


def shared_gains_check(runs: Mapping[str, RunData]) -> SharedGains:
    """:class:`SharedGains` from the gains each run's JSON records (the master read them from the FMU it flew)."""
    hashes = sorted(
        {str(r.record.fmu.sha256 if r.record.fmu else None) for r in runs.values()}
    )
    same = len(hashes) == 1
    gains: dict[str, dict[str, object]] = {}
    for rid, r in runs.items():
        g = r.record.fmu.gains if r.record.fmu else None
        if g is None:
            why = f"{rid}'s JSON records no gains (written before the master recorded them); rerun it"
            return SharedGains(same, hashes, None, reason=why)
        if g.values is None:
            return SharedGains(same, hashes, None, reason=f"{rid}: {g.error}")
        gains.setdefault(g.source, _flatten(g.values))
    shared = {
        source: {k: v for k, v in g.items() if not k.startswith(OWN_GAINS)}
        for source, g in gains.items()
    }
    names = sorted(shared)
    differences = sorted(
        {
            k
            for a in names
            for b in names
            for k in set(shared[a]) | set(shared[b])
            if shared[a].get(k, "<absent>") != shared[b].get(k, "<absent>")
        }
    )
    return SharedGains(
        same,
        hashes,
        identical=not differences and len(names) > 1,
        files=names,
        excluded=list(OWN_GAINS),
        differences=differences,
    )


@dataclass
class Summary(JsonRecord):
    created: str
    conventions: Mapping[str, object]
    missing_runs: list[str]
    shared_gains: SharedGains
    runs: dict[str, RunEntry]
    claims: dict[str, Claim]
    figures: list[str] = field(default_factory=list)
    airframe: Mapping[str, object] = field(default_factory=dict)
    """The vehicle flown: name, file, motor count (the claims are the paper's, about the X8)."""

    def title(self) -> str:
        name = str(self.airframe.get("name", DEFAULT_AIRFRAME))
        return f"Funnel MRAC on the {_vehicle_title(name)}: summary"

    def conventions_text(self) -> str:
        band = self.conventions["thrust_band_N"]
        lo, hi = band if isinstance(band, list | tuple) else ("?", "?")
        return (
            f"Created {self.created}. ‖e‖ = ‖x − x_ref‖ (the claims' error); ‖e_user‖ = "
            "‖[p; v] − [p_user; v_user]‖ (beside). L2 = √∫‖e‖²dt. Thrusts in N; *requested* is the mixer "
            f"output before saturation, band [{lo}, {hi}] N; 'sat.' = "
            "fraction of steps with any motor's request outside the band."
        )

    def vehicle_note(self) -> list[str]:
        """For a vehicle other than the X8, the paragraph saying its claims are the X8's (and a blank line)."""
        return _other_vehicle_note(self.airframe)

    def run_table(self) -> list[str]:
        """The runs as a markdown table, one row each."""
        return [
            (
                "| run | status | RMS ‖e‖ | max ‖e‖ | L2 ‖e‖ | RMS ‖e_user‖ | L2 ‖e_user‖ | applied min–max "
                "| requested min–max | sat. whole / after cut | min H | wall s | RTF |"
            ),
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
            *(r.markdown_row(rid) for rid, r in self.runs.items()),
        ]

    def eta_case_table(self) -> list[str]:
        """Each funnel run's share of steps in each case of the η law, with its caption; [] without funnel runs."""
        case_lines = [
            f"| {rid} | "
            + " | ".join(
                fmt(r.metrics.eta_case_fraction.get(str(k)) or 0.0, 3)
                for k in range(1, 6)
            )
            + " |"
            for rid, r in self.runs.items()
            if rid.endswith("/funnel") and r.metrics.eta_case_fraction
        ]
        if not case_lines:
            return []
        return [
            (
                "Share of steps in each case of the η law (16a H ≤ δ2, 16b σ_nom, 16c η at √δ1, "
                "16d η at √(η_max − δ3), 16e ‖e‖ ≤ e_min):"
            ),
            "",
            "| run | 16a | 16b | 16c | 16d | 16e |",
            "|---|---|---|---|---|---|",
            *case_lines,
        ]

    def markdown(self) -> str:
        lines = [
            f"# {self.title()}",
            "",
            self.conventions_text(),
            "",
            *self.vehicle_note(),
            *self.run_table(),
            "",
            yaw_reference_line(self.runs),
            "",
            self.shared_gains.markdown(),
        ]
        if self.missing_runs:
            lines += ["", f"Not run: {', '.join(self.missing_runs)}."]
        eta = self.eta_case_table()
        if eta:
            lines += ["", *eta]
        lines += ["", "## Claims", ""]
        for cid, c in self.claims.items():
            verdict = "HOLDS" if c.holds else "DOES NOT HOLD"
            lines.append(f"- **{cid}: {verdict}** — {c.text()}")
        lines.append("")
        return "\n".join(lines)

    def write(self, out_dir: Path) -> tuple[Path, Path]:
        """``summary.json`` (NaN/Inf as null) and ``summary.md`` in ``out_dir``."""
        out_dir.mkdir(parents=True, exist_ok=True)
        js, md = out_dir / "summary.json", out_dir / "summary.md"
        js.write_text(
            json.dumps(finite_or_none(self.to_json()), indent=2, allow_nan=False) + "\n"
        )
        md.write_text(self.markdown())
        return js, md


def _vehicle_title(name: str) -> str:
    return "X8" if name == DEFAULT_AIRFRAME else f"{name} airframe"


def _other_vehicle_note(airframe: Mapping[str, object]) -> list[str]:
    """For a vehicle other than the X8: which claims are checked, and that they are checked on another vehicle."""
    name = str(airframe.get("name", DEFAULT_AIRFRAME))
    if name == DEFAULT_AIRFRAME:
        return []
    return [
        (
            f"**Another vehicle.** The paper's claims C1–C5 are about the X8. Here all five are checked on the "
            f"{name} airframe ({airframe.get('file')}, {airframe.get('motors')} motors) with the X8's criteria "
            "unchanged (same run pairs, cut times and thresholds) and this airframe's thrust band and gains: "
            "what holds or fails here says how the law carries over to this vehicle, not whether the paper's X8 "
            "results reproduce (that is `python -m sim all` on the X8)."
        ),
        "",
    ]


def _airframe_record(af: Airframe) -> dict[str, object]:
    return {"name": af.name, "file": af.path, "motors": af.n_motors}


def summarize(runs: Mapping[str, RunData]) -> Summary:
    af = runs_airframe(dict(runs))
    band = thrust_band(af)
    entries: dict[str, RunEntry] = {}
    claim_inputs: dict[str, RunSummary] = {}
    for rid, run in runs.items():
        entries[rid], claim_inputs[rid] = run_summary(run, band)
    return Summary(
        created=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        conventions={**CONVENTIONS, "thrust_band_N": [band[0], band[1]]},
        missing_runs=[f"{c}/{k}" for c, k in ALL_RUNS if f"{c}/{k}" not in runs],
        shared_gains=shared_gains_check(runs),
        runs=entries,
        claims=evaluate_claims(claim_inputs, band=band),
        airframe=_airframe_record(af),
    )
