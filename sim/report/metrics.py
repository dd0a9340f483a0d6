"""Per-run metrics as pure functions of logged arrays, returned as records (the claims C1–C5 are in ``claims``).

Conventions (reference §12):

* ‖e‖ is the FMU output ``error.norm`` (e = x − x_ref, the MRAC tracking error that the funnel constrains);
  ``error.user_norm`` (against the user trajectory) is reported beside it, never instead of it.
* The L2 norm is √(cumtrapz(t, ‖e‖²)); "after the transient" means the same integral started at a stated cut time.
* RMS is the sample RMS √(mean ‖e_k‖²) over the logged steps (uniform step, so ≈ L2/√T).
* A sample (step) is *saturated* when any motor's requested thrust lies outside the per-motor band.

Nothing here is tuned to make a claim pass.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sim.records import JsonRecord

FloatArray = NDArray[np.float64]

Band = tuple[float, float]
"""(thrust_min, thrust_max) per motor, N: the flown airframe's (:func:`sim.report.results.thrust_band`), never
assumed."""

L2_TRANSIENT_CUT = 2.0
"""s; C3 compares L2 accumulated over t ≥ this. The first waypoint (1.8 m climb) is reached at 1.2 s and the
take-off burst is over well before 2 s; chosen a priori from the mission, not from the results."""
THRUST_TRANSIENT_CUT = 0.5
"""s; C4's "after the initial transient". The t = 0 free-fall burst and the ψ_ref step at t ≈ 0.015 s (reference
§15: requested thrusts leave the band at ticks 3–5, settle after ≈ 0.05 s) lie well inside it."""
SATURATION_TOL = 1e-9
"""N; a requested thrust counts as outside the band only beyond this (float round-off at the limits)."""

ERROR = "error.norm"
USER_ERROR = "error.user_norm"
TIME = "time"


def thrust_columns(kind: str, n_motors: int) -> list[str]:
    """``motor.<kind>[1..n]`` column names (kind: thrust, requested, command) of an n-motor airframe."""
    return [f"motor.{kind}[{i}]" for i in range(1, n_motors + 1)]


def motor_count(log: Mapping[str, object]) -> int:
    """How many ``motor.thrust[i]`` columns (i = 1, 2, … without a gap) a run logged: its airframe's motors."""
    n = 0
    while f"motor.thrust[{n + 1}]" in log:
        n += 1
    return n


# ----------------------------------------------------------------------------------------------------------------
# Signal metrics
# ----------------------------------------------------------------------------------------------------------------


def cumulative_trapezoid(t: ArrayLike, y: ArrayLike) -> FloatArray:
    """∫₀ᵗ y dt by the trapezoidal rule, starting at 0 (same length as t; MATLAB cumtrapz)."""
    t_ = np.asarray(t, dtype=float)
    y_ = np.asarray(y, dtype=float)
    if t_.shape != y_.shape or t_.ndim != 1:
        raise ValueError(
            f"t and y must be 1-D of equal length, got {t_.shape} and {y_.shape}"
        )
    out = np.zeros_like(t_)
    if t_.size > 1:
        out[1:] = np.cumsum(0.5 * (y_[1:] + y_[:-1]) * np.diff(t_))
    return out


def l2_norm_history(t: ArrayLike, e: ArrayLike) -> FloatArray:
    """√(cumtrapz(t, ‖e‖²)): the L2 norm of the error up to each time (paper Fig. 6)."""
    e_ = np.asarray(e, dtype=float)
    return np.sqrt(cumulative_trapezoid(t, e_ * e_))


def l2_norm(t: ArrayLike, e: ArrayLike, t_from: float | None = None) -> float:
    """Final L2 norm, over the whole record or over t ≥ ``t_from`` (the integral restarted at the cut)."""
    t_ = np.asarray(t, dtype=float)
    e_ = np.asarray(e, dtype=float)
    if t_from is not None:
        keep = t_ >= t_from - 1e-12
        t_, e_ = t_[keep], e_[keep]
    if t_.size < 2:
        return math.nan
    return float(l2_norm_history(t_, e_)[-1])


def rms(e: ArrayLike) -> float:
    e_ = np.asarray(e, dtype=float)
    return float(np.sqrt(np.mean(e_ * e_))) if e_.size else math.nan


def _max(x: ArrayLike) -> float:
    a = np.asarray(x, dtype=float)
    return float(np.max(a)) if a.size else math.nan


def _min(x: ArrayLike) -> float:
    a = np.asarray(x, dtype=float)
    return float(np.min(a)) if a.size else math.nan


def outside_band(values: ArrayLike, lo: float, hi: float) -> NDArray[np.bool_]:
    """Element-wise: outside [lo, hi] by more than :data:`SATURATION_TOL`."""
    v = np.asarray(values, dtype=float)
    return (v < lo - SATURATION_TOL) | (v > hi + SATURATION_TOL)


@dataclass(frozen=True)
class BandStats(JsonRecord):
    """Requested thrusts against the band over t ≥ ``from_time``."""

    from_time: float
    samples: int
    first_violation_time: float | None
    last_violation_time: float | None
    requested_min: float
    requested_max: float
    violating_steps: int
    violating_motor_samples: int
    saturated_fraction: float
    within_band: bool

    def when(self) -> str:
        """ " at t = first–last s" of the violations, or "" when there are none."""
        if self.first_violation_time is None:
            return ""
        return (
            f" at t = {self.first_violation_time:.4g}–{self.last_violation_time:.4g} s"
        )


def thrust_band_stats(
    t: ArrayLike, requested: ArrayLike, band: Band, t_from: float = 0.0
) -> BandStats:
    """Requested (pre-saturation) thrusts, shape (samples, motors), against the band over t ≥ ``t_from``."""
    t_ = np.asarray(t, dtype=float)
    r = np.atleast_2d(np.asarray(requested, dtype=float))
    keep = t_ >= t_from - 1e-12
    r = r[keep]
    out = outside_band(r, *band)
    per_step = out.any(axis=1) if r.size else np.zeros(0, dtype=bool)
    t_bad = t_[keep][per_step] if per_step.size else np.zeros(0)
    return BandStats(
        from_time=float(t_from),
        samples=int(r.shape[0]),
        first_violation_time=float(t_bad[0]) if t_bad.size else None,
        last_violation_time=float(t_bad[-1]) if t_bad.size else None,
        requested_min=_min(r),
        requested_max=_max(r),
        violating_steps=int(per_step.sum()),
        violating_motor_samples=int(out.sum()),
        saturated_fraction=float(per_step.mean()) if per_step.size else math.nan,
        within_band=bool(r.size > 0 and not out.any()),
    )


@dataclass(frozen=True)
class ErrorStats(JsonRecord):
    """An error signal's RMS, maximum and L2 norm (whole run and over t ≥ ``cut``)."""

    rms: float
    max: float
    l2: float
    l2_after_cut: float
    cut: float


@dataclass(frozen=True)
class ThrustStats(JsonRecord):
    """Applied (after saturation) and requested (mixer output) thrusts; total thrust when logged."""

    OPTIONAL: ClassVar[frozenset[str]] = frozenset({"total_min", "total_max"})

    applied_min: float
    applied_max: float
    requested_min: float
    requested_max: float
    saturated_fraction: float
    whole_run: BandStats
    after_transient: BandStats
    total_min: float | None = None
    total_max: float | None = None


def true_error(log: Mapping[str, ArrayLike], actuator_delay: float = 0.0) -> FloatArray:
    """‖x(t_k + τ_a) − x_ref(t_k)‖: the plant's true marker state (p, v) at the instant tick k's thrust starts to
    act, against the reference model's state that tick tracked (``ref.pos``, ``ref.vel``).

    Without a delay, noise or compensation it is ``error.norm`` exactly. With them ``error.norm`` is the error of
    what the controller was given or predicted, this one of the vehicle: a prediction that is wrong cannot hide in
    it. τ_a (the actuator delay, s) is taken between the logged steps by linear interpolation; ticks whose t_k + τ_a
    lies past the log are left out. The vehicle flying the mission τ_a late is not in it (:func:`mission_error`)."""
    t = np.asarray(log[TIME], dtype=float)
    plant = np.column_stack(
        [
            np.asarray(log[f"plant.{q}.{a}"], dtype=float)
            for q in ("pos", "vel")
            for a in "xyz"
        ]
    )
    ref = np.column_stack(
        [
            np.asarray(log[f"ref.{q}.{a}"], dtype=float)
            for q in ("pos", "vel")
            for a in "xyz"
        ]
    )
    keep = np.isfinite(t) & np.isfinite(plant).all(axis=1)
    t, plant, ref = t[keep], plant[keep], ref[keep]
    if actuator_delay and t.size:
        plant = np.column_stack(
            [np.interp(t + actuator_delay, t, plant[:, i]) for i in range(6)]
        )
        inside = t + actuator_delay <= t[-1] + 1e-12
        plant, ref = plant[inside], ref[inside]
    e: FloatArray = np.linalg.norm(plant - ref, axis=1)
    return e[np.isfinite(e)]


def mission_error(log: Mapping[str, ArrayLike]) -> FloatArray:
    """‖p(t) − p_mission(t)‖: the plant's true marker position against the mission at the same instant (``user.pos``
    of the logged tick), which also holds the lag by which a delayed vehicle flies the mission."""
    p = np.column_stack([np.asarray(log[f"plant.pos.{a}"], dtype=float) for a in "xyz"])
    u = np.column_stack([np.asarray(log[f"user.pos.{a}"], dtype=float) for a in "xyz"])
    e: FloatArray = np.linalg.norm(p - u, axis=1)
    return e[np.isfinite(e)]


@dataclass(frozen=True)
class MarginStats(JsonRecord):
    """(η_max − η²) − eᵀMe per step: its minimum, where it occurs and how many steps are ≤ 0."""

    min: float
    time_of_min: float
    violations: int
    nan_samples: int


@dataclass(frozen=True)
class RunMetrics(JsonRecord):
    """Metrics of one run; the funnel ones only when the log has the funnel columns."""

    OPTIONAL: ClassVar[frozenset[str]] = frozenset(
        {"eta_case_fraction", "min_H", "funnel_margin"}
    )

    samples: int
    t_end: float
    error: ErrorStats
    user_error: ErrorStats
    thrust: ThrustStats
    wall_time: float | None
    eta_case_fraction: dict[str, float] | None = None
    """Share of steps in each case 1–5 of the η law (16a–16e), by case number as a string."""
    min_H: float | None = None
    funnel_margin: MarginStats | None = None


def run_metrics(
    log: Mapping[str, ArrayLike],
    *,
    wall_time: float | None = None,
    t_cut: float = L2_TRANSIENT_CUT,
    thrust_cut: float = THRUST_TRANSIENT_CUT,
    band: Band,
) -> RunMetrics:
    """Metrics of one run from its logged columns (``time``, ``error.norm``, ``error.user_norm``,
    ``motor.thrust[i]``, ``motor.requested[i]``, optionally ``funnel.H``, ``funnel.weighted_error``,
    ``funnel.diameter``). Rows with a NaN time or error (a diverged last row) are dropped. ``band``: the airframe's
    per-motor thrust limits (N); the motor count is that of the logged columns."""
    t = np.asarray(log[TIME], dtype=float)
    e = np.asarray(log[ERROR], dtype=float)
    valid = np.isfinite(t) & np.isfinite(e)
    t, e = t[valid], e[valid]

    def column(name: str) -> FloatArray:
        values: FloatArray = np.asarray(log[name], dtype=float)[valid]
        return values

    user = column(USER_ERROR) if USER_ERROR in log else np.full_like(t, math.nan)
    n = motor_count(log)
    if n == 0:
        raise ValueError(
            "the log has no motor.thrust[1..n] columns: not a controller FMU's run log"
        )
    thrust = np.column_stack([column(c) for c in thrust_columns("thrust", n)])
    requested = np.column_stack([column(c) for c in thrust_columns("requested", n)])
    whole = thrust_band_stats(t, requested, band)
    total = column("u.thrust") if "u.thrust" in log else None
    thrust_stats = ThrustStats(
        applied_min=_min(thrust),
        applied_max=_max(thrust),
        requested_min=_min(requested),
        requested_max=_max(requested),
        saturated_fraction=whole.saturated_fraction,
        whole_run=whole,
        after_transient=thrust_band_stats(t, requested, band, thrust_cut),
        total_min=_min(total) if total is not None else None,
        total_max=_max(total) if total is not None else None,
    )
    cases: dict[str, float] | None = None
    if "funnel.case" in log:
        case = column("funnel.case")
        values, counts = np.unique(case[np.isfinite(case)], return_counts=True)
        cases = {
            str(int(v)): float(c) / max(1, case.size)
            for v, c in zip(values, counts, strict=True)
        }
    margin = None
    if "funnel.weighted_error" in log and "funnel.diameter" in log:
        margin = funnel_margin_stats(
            t, column("funnel.diameter") - column("funnel.weighted_error")
        )
    return RunMetrics(
        samples=int(t.size),
        t_end=float(t[-1]) if t.size else math.nan,
        error=_error_stats(t, e, t_cut),
        user_error=_error_stats(t, user, t_cut),
        thrust=thrust_stats,
        wall_time=wall_time,
        eta_case_fraction=cases,
        min_H=_min(column("funnel.H")) if "funnel.H" in log else None,
        funnel_margin=margin,
    )


def _error_stats(t: FloatArray, e: FloatArray, t_cut: float) -> ErrorStats:
    return ErrorStats(
        rms=rms(e),
        max=_max(e),
        l2=l2_norm(t, e),
        l2_after_cut=l2_norm(t, e, t_cut),
        cut=float(t_cut),
    )


def funnel_margin_stats(t: ArrayLike, margin: ArrayLike) -> MarginStats:
    """(η_max − η²) − eᵀMe per step: its minimum, where it occurs and how many steps are ≤ 0."""
    t_ = np.asarray(t, dtype=float)
    m = np.asarray(margin, dtype=float)
    if m.size == 0:
        return MarginStats(math.nan, math.nan, 0, 0)
    nan = ~np.isfinite(m)
    finite = np.where(nan, np.inf, m)
    i = int(np.argmin(finite))
    return MarginStats(
        min=float(m[i]) if np.isfinite(m[i]) else math.nan,
        time_of_min=float(t_[i]),
        violations=int(np.sum(m <= 0.0)),
        nan_samples=int(nan.sum()),
    )


@dataclass(frozen=True)
class CurveReading(JsonRecord):
    """Fig. 6 read literally: is curve a (L2 from t = 0) below curve b at every t ≥ the cut?"""

    OPTIONAL: ClassVar[frozenset[str]] = frozenset(
        {
            "reason",
            "below_at_every_t_after_cut",
            "fraction_of_time_below",
            "below_from",
            "final_l2",
        }
    )

    available: bool
    reason: str | None = None
    below_at_every_t_after_cut: bool | None = None
    fraction_of_time_below: float | None = None
    below_from: float | None = None
    final_l2: dict[str, float] | None = None


def l2_curve_comparison(
    a: tuple[FloatArray, FloatArray] | None,
    b: tuple[FloatArray, FloatArray] | None,
    t_cut: float,
    labels: tuple[str, str] = ("a", "b"),
) -> CurveReading:
    """Fig. 6 read literally: is curve ``a`` (L2 from t = 0) below curve ``b`` at every t ≥ ``t_cut``?

    Reported beside C3, not deciding it: the cumulative-from-0 curves still carry the take-off burst, which the
    paper's "after the transient" sets aside. ``b`` is interpolated onto ``a``'s times."""
    if a is None or b is None:
        return CurveReading(available=False)
    ta, la = np.asarray(a[0], dtype=float), np.asarray(a[1], dtype=float)
    tb, lb = np.asarray(b[0], dtype=float), np.asarray(b[1], dtype=float)
    t_end = min(float(ta[-1]), float(tb[-1])) if ta.size and tb.size else math.nan
    keep = (ta >= t_cut - 1e-12) & (ta <= t_end + 1e-12)
    if not keep.any():
        return CurveReading(False, reason=f"no common samples after {t_cut} s")
    t = ta[keep]
    below = la[keep] < np.interp(t, tb, lb)
    crossing = math.nan
    if not below.all() and below[-1]:
        # the last time the ordering flipped to "a below b" (a curve that dips below and stays there)
        crossing = float(t[np.flatnonzero(~below)[-1] + 1])
    return CurveReading(
        available=True,
        below_at_every_t_after_cut=bool(below.all()),
        fraction_of_time_below=float(below.mean()),
        below_from=float(t[0]) if below.all() else crossing,
        final_l2={
            labels[0]: float(la[keep][-1]),
            labels[1]: float(np.interp(t[-1], tb, lb)),
        },
    )
