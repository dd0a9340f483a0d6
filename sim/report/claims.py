"""The paper's claims C1–C5, decided on per-run metrics; each claim is a record that renders itself (JSON and the
summary's sentence).

A claim whose runs are missing or diverged does not hold, and says why (:class:`NotDecided`). Nothing here is
tuned to make a claim pass.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from sim.records import JsonRecord, finite_or_none, fmt
from sim.report.metrics import (
    L2_TRANSIENT_CUT,
    THRUST_TRANSIENT_CUT,
    Band,
    BandStats,
    CurveReading,
    ErrorStats,
    FloatArray,
    MarginStats,
    RunMetrics,
    l2_curve_comparison,
)


@dataclass(frozen=True)
class RunSummary:
    """What a claim needs of one run: its metrics, whether it ran to the end, and (for C3's curve reading) its
    L2 history ``(t, √cumtrapz ‖e‖²)``."""

    metrics: RunMetrics
    diverged: bool = False
    divergence: str | None = None
    """Why and when it stopped, quoted by the claims it voids."""
    l2_curve: tuple[FloatArray, FloatArray] | None = None

    def error(self, block: str = "error") -> ErrorStats:
        """``error`` (‖e‖) or ``user_error`` statistics."""
        return self.metrics.user_error if block == "user_error" else self.metrics.error


Runs = Mapping[str, RunSummary]


class Claim(JsonRecord):
    """A decided claim: ``holds`` and the sentence the summary prints for it."""

    holds: bool

    def text(self) -> str:
        return json.dumps(finite_or_none(self.to_json()))


@dataclass(frozen=True)
class NotDecided(Claim):
    """A claim that cannot be decided on what was flown (missing or diverged runs, wrong cuts): it does not hold."""

    OPTIONAL: ClassVar[frozenset[str]] = frozenset({"runs", "cut"})

    holds: bool
    reason: str
    runs: list[str] | None = None
    cut: float | None = None

    def text(self) -> str:
        return self.reason


def _missing(runs: Runs, ids: list[str]) -> NotDecided | None:
    absent = [r for r in ids if r not in runs]
    if absent:
        return NotDecided(False, f"missing runs: {', '.join(absent)}")
    diverged = [r for r in ids if runs[r].diverged]
    if diverged:
        why = "; ".join(
            f"{r}: {runs[r].divergence or 'stopped early'}" for r in diverged
        )
        return NotDecided(False, f"diverged runs: {why}", runs=ids)
    return None


def _less(a: float, b: float) -> bool:
    return bool(math.isfinite(a) and math.isfinite(b) and a < b)


def _lt(holds: bool) -> str:
    return "<" if holds else "not <"


@dataclass(frozen=True)
class Comparison(JsonRecord):
    """funnel vs classical on one figure; ``holds`` is funnel < classical."""

    funnel: float
    classical: float
    holds: bool

    @classmethod
    def of(cls, funnel: float, classical: float) -> Comparison:
        return cls(funnel, classical, _less(funnel, classical))


@dataclass(frozen=True)
class Pair(JsonRecord):
    funnel: float
    classical: float


@dataclass(frozen=True)
class UserErrorBeside(JsonRecord):
    note: str
    rms: Pair
    l2: Pair
    funnel_smaller_on_both: bool


@dataclass(frozen=True)
class FunnelBeatsClassical(Claim):
    """C1 (nominal) / C2 (offnominal)."""

    holds: bool
    condition: str
    statement: str
    rms: Comparison
    l2: Comparison
    user_error: UserErrorBeside

    def text(self) -> str:
        u = self.user_error
        return (
            f"{self.statement}: RMS {fmt(self.rms.funnel)} vs {fmt(self.rms.classical)} m "
            f"({_lt(self.rms.holds)}), L2 {fmt(self.l2.funnel)} vs {fmt(self.l2.classical)} "
            f"({_lt(self.l2.holds)}). Beside: user-trajectory error RMS {fmt(u.rms.funnel)} vs "
            f"{fmt(u.rms.classical)}, L2 {fmt(u.l2.funnel)} vs {fmt(u.l2.classical)} "
            f"(funnel smaller on both: {fmt(u.funnel_smaller_on_both)})."
        )


def claim_funnel_beats_classical(
    runs: Runs, condition: str
) -> FunnelBeatsClassical | NotDecided:
    """C1 (nominal) / C2 (offnominal): the funnel run's ‖e‖ is smaller than the classical run's, on RMS and on the
    final L2 norm. User-trajectory numbers are reported beside and do not decide the claim."""
    f_id, c_id = f"{condition}/funnel", f"{condition}/classical"
    bad = _missing(runs, [f_id, c_id])
    if bad:
        return bad
    f, c = runs[f_id].error(), runs[c_id].error()
    fu, cu = runs[f_id].error("user_error"), runs[c_id].error("user_error")
    rms, l2 = Comparison.of(f.rms, c.rms), Comparison.of(f.l2, c.l2)
    return FunnelBeatsClassical(
        holds=rms.holds and l2.holds,
        condition=condition,
        statement=f"{condition}: funnel ‖e‖ < classical ‖e‖ (RMS and final L2)",
        rms=rms,
        l2=l2,
        user_error=UserErrorBeside(
            note="‖[p; v] − [p_user; v_user]‖, the reference plotter's error; beside the claim, not deciding it",
            rms=Pair(fu.rms, cu.rms),
            l2=Pair(fu.l2, cu.l2),
            funnel_smaller_on_both=_less(fu.rms, cu.rms) and _less(fu.l2, cu.l2),
        ),
    )


@dataclass(frozen=True)
class OffnominalBeatsNominal(Claim):
    """C3."""

    holds: bool
    statement: str
    cut: float
    l2_after_cut: dict[str, float]
    l2_whole_run: dict[str, float]
    user_error_l2_after_cut: dict[str, float]
    curve_reading: CurveReading

    def text(self) -> str:
        f, c = "offnominal/funnel", "nominal/classical"
        cr = self.curve_reading
        return (
            f"{self.statement} (cut {self.cut} s): {fmt(self.l2_after_cut[f])} vs "
            f"{fmt(self.l2_after_cut[c])}. Whole run: {fmt(self.l2_whole_run[f])} vs "
            f"{fmt(self.l2_whole_run[c])}. Fig. 6 read literally (L2 from t = 0, "
            f"off-nominal funnel below nominal classical at every t ≥ cut): "
            f"{fmt(cr.below_at_every_t_after_cut)}, below for "
            f"{fmt(cr.fraction_of_time_below, 3)} of that time."
        )


def claim_offnominal_funnel_beats_nominal_classical(
    runs: Runs, t_cut: float = L2_TRANSIENT_CUT
) -> OffnominalBeatsNominal | NotDecided:
    """C3: L2 of ‖e‖ accumulated over t ≥ cut, offnominal funnel < nominal classical (paper Fig. 6)."""
    f_id, c_id = "offnominal/funnel", "nominal/classical"
    bad = _missing(runs, [f_id, c_id])
    if bad:
        return bad
    f, c = runs[f_id], runs[c_id]
    cuts = {f.error().cut, c.error().cut}
    if cuts != {float(t_cut)}:
        return NotDecided(
            False, f"runs were evaluated with cut(s) {sorted(cuts)} s, not {t_cut} s"
        )
    a, b = f.error().l2_after_cut, c.error().l2_after_cut
    if not (math.isfinite(a) and math.isfinite(b)):
        return NotDecided(
            False,
            f"no L2 after the {t_cut} s cut: a run ends before it "
            f"({f_id} {f.metrics.t_end} s, {c_id} {c.metrics.t_end} s)",
            cut=float(t_cut),
        )
    return OffnominalBeatsNominal(
        holds=_less(a, b),
        statement="L2 of ‖e‖ over t ≥ cut: offnominal funnel < nominal classical",
        cut=float(t_cut),
        l2_after_cut={f_id: a, c_id: b},
        l2_whole_run={f_id: f.error().l2, c_id: c.error().l2},
        user_error_l2_after_cut={
            f_id: f.error("user_error").l2_after_cut,
            c_id: c.error("user_error").l2_after_cut,
        },
        curve_reading=l2_curve_comparison(
            f.l2_curve, c.l2_curve, t_cut, labels=(f_id, c_id)
        ),
    )


@dataclass(frozen=True)
class RunBand(JsonRecord):
    whole_run: BandStats
    after_transient: BandStats


@dataclass(frozen=True)
class RequestedThrustInBand(Claim):
    """C4."""

    holds: bool
    holds_after_transient: bool
    statement: str
    band: list[float]
    transient_cut: float
    runs: dict[str, RunBand]

    def text(self) -> str:
        parts = []
        for rid, r in self.runs.items():
            w, a = r.whole_run, r.after_transient
            parts.append(
                f"{rid} requested {fmt(w.requested_min)}–{fmt(w.requested_max)} N, "
                f"outside the band in {fmt(w.violating_steps)} steps "
                f"({fmt(w.saturated_fraction, 3)}){w.when()}; after {self.transient_cut} s "
                f"{fmt(a.requested_min)}–{fmt(a.requested_max)} N, "
                f"{fmt(a.violating_steps)} steps ({fmt(a.saturated_fraction, 3)}){a.when()}"
            )
        return (
            f"{self.statement}, whole run: {fmt(self.holds)}; after the {self.transient_cut} s transient: "
            f"{fmt(self.holds_after_transient)}. " + "; ".join(parts) + "."
        )


def claim_requested_thrust_in_band(
    runs: Runs,
    run_ids: list[str],
    band: Band,
    thrust_cut: float = THRUST_TRANSIENT_CUT,
) -> RequestedThrustInBand | NotDecided:
    """C4: every motor's *requested* (pre-saturation) thrust stays within the airframe's ``band`` [min, max] N.

    ``holds`` is the paper's literal claim, over the whole run; ``holds_after_transient`` restricts it to
    t ≥ ``thrust_cut``. Counts are of requested-thrust violations; the applied thrust is clipped into the band by
    construction and would prove nothing."""
    bad = _missing(runs, run_ids)
    if bad:
        return bad
    per_run: dict[str, RunBand] = {}
    whole_ok, after_ok = True, True
    for rid in run_ids:
        th = runs[rid].metrics.thrust
        whole, after = th.whole_run, th.after_transient
        if after.from_time != float(thrust_cut):
            return NotDecided(
                False, f"{rid} was evaluated with thrust cut {after.from_time} s"
            )
        whole_ok &= whole.within_band
        after_ok &= after.within_band
        per_run[rid] = RunBand(whole, after)
    return RequestedThrustInBand(
        holds=whole_ok,
        holds_after_transient=after_ok,
        statement=f"requested thrust of every motor within [{band[0]}, {band[1]}] N",
        band=[band[0], band[1]],
        transient_cut=float(thrust_cut),
        runs=per_run,
    )


@dataclass(frozen=True)
class RunMargin(JsonRecord):
    min: float
    time_of_min: float
    violations: int
    nan_samples: int
    holds: bool
    min_H: float | None

    @classmethod
    def of(cls, m: MarginStats, min_h: float | None) -> RunMargin:
        ok = m.violations == 0 and m.nan_samples == 0 and math.isfinite(m.min)
        return cls(m.min, m.time_of_min, m.violations, m.nan_samples, ok, min_h)


@dataclass(frozen=True)
class FunnelConstraint(Claim):
    """C5."""

    holds: bool
    statement: str
    min_margin: float
    runs: dict[str, RunMargin]

    def text(self) -> str:
        parts = [
            f"{rid}: min margin (η_max − η²) − eᵀMe = {fmt(r.min)} at t = "
            f"{fmt(r.time_of_min)} s, {fmt(r.violations)} violating steps, "
            f"min H = {fmt(r.min_H)}"
            for rid, r in self.runs.items()
        ]
        return f"{self.statement}: " + "; ".join(parts) + "."


def claim_funnel_constraint(
    runs: Runs, run_ids: list[str]
) -> FunnelConstraint | NotDecided:
    """C5: eᵀMe < η_max − η² (funnel.weighted_error < funnel.diameter) at every logged step of the funnel runs."""
    bad = _missing(runs, run_ids)
    if bad:
        return bad
    per_run: dict[str, RunMargin] = {}
    for rid in run_ids:
        fm = runs[rid].metrics.funnel_margin
        if fm is None:
            return NotDecided(
                False, f"{rid} has no funnel.weighted_error / funnel.diameter log"
            )
        per_run[rid] = RunMargin.of(fm, runs[rid].metrics.min_H)
    margins = [r.min for r in per_run.values()]
    return FunnelConstraint(
        holds=all(r.holds for r in per_run.values()),
        statement="eᵀMe < η_max − η² at every step (funnel runs)",
        min_margin=min(margins) if margins else math.nan,
        runs=per_run,
    )


PAPER_RUN_IDS = [
    "nominal/funnel",
    "nominal/classical",
    "offnominal/funnel",
    "offnominal/classical",
]


def evaluate_claims(
    runs: Runs,
    *,
    t_cut: float = L2_TRANSIENT_CUT,
    thrust_cut: float = THRUST_TRANSIENT_CUT,
    band: Band,
) -> dict[str, Claim]:
    """C1–C5 over the paper runs (``"<condition>/<controller>"`` keys); baseline runs are ignored. ``band``: the
    flown airframe's thrust limits (the runs' metrics were computed against it)."""
    return {
        "C1": claim_funnel_beats_classical(runs, "nominal"),
        "C2": claim_funnel_beats_classical(runs, "offnominal"),
        "C3": claim_offnominal_funnel_beats_nominal_classical(runs, t_cut),
        "C4": claim_requested_thrust_in_band(runs, PAPER_RUN_IDS, band, thrust_cut),
        "C5": claim_funnel_constraint(runs, ["nominal/funnel", "offnominal/funnel"]),
    }
