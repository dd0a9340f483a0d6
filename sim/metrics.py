"""Per-run metrics and the paper's claims C1–C5, as pure functions of logged arrays.

Conventions (reference §12):

* ‖e‖ is the FMU output ``error.norm`` (e = x − x_ref, the MRAC tracking error that the funnel constrains);
  ``error.user_norm`` (against the user trajectory) is reported beside it, never instead of it.
* The L2 norm is √(cumtrapz(t, ‖e‖²)); "after the transient" means the same integral started at a stated cut time.
* RMS is the sample RMS √(mean ‖e_k‖²) over the logged steps (uniform step, so ≈ L2/√T).
* A sample (step) is *saturated* when any motor's requested thrust lies outside the per-motor band.

Every claim is a dict with ``"holds"`` plus the numbers it was decided on. A claim whose runs are missing or diverged
does not hold, and says why. Nothing here is tuned to make a claim pass.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

THRUST_MIN = 0.6275
"""N, per-motor lower saturation (reference §2.4)."""
THRUST_MAX = 10.625
"""N, per-motor upper saturation."""
N_MOTORS = 8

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


def thrust_columns(kind: str) -> list[str]:
    """``motor.<kind>[1..8]`` column names (kind: thrust, requested, command)."""
    return [f"motor.{kind}[{i}]" for i in range(1, N_MOTORS + 1)]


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


def outside_band(
    values: ArrayLike, lo: float = THRUST_MIN, hi: float = THRUST_MAX
) -> NDArray[np.bool_]:
    """Element-wise: outside [lo, hi] by more than :data:`SATURATION_TOL`."""
    v = np.asarray(values, dtype=float)
    return (v < lo - SATURATION_TOL) | (v > hi + SATURATION_TOL)


def thrust_band_stats(
    t: ArrayLike,
    requested: ArrayLike,
    t_from: float = 0.0,
    lo: float = THRUST_MIN,
    hi: float = THRUST_MAX,
) -> dict[str, float | int | bool]:
    """Requested (pre-saturation) thrusts, shape (n, 8), against the band over t ≥ ``t_from``."""
    t_ = np.asarray(t, dtype=float)
    r = np.atleast_2d(np.asarray(requested, dtype=float))
    keep = t_ >= t_from - 1e-12
    r = r[keep]
    out = outside_band(r, lo, hi)
    per_step = out.any(axis=1) if r.size else np.zeros(0, dtype=bool)
    t_bad = t_[keep][per_step] if per_step.size else np.zeros(0)
    return {
        "from_time": float(t_from),
        "samples": int(r.shape[0]),
        "first_violation_time": float(t_bad[0]) if t_bad.size else None,
        "last_violation_time": float(t_bad[-1]) if t_bad.size else None,
        "requested_min": _min(r),
        "requested_max": _max(r),
        "violating_steps": int(per_step.sum()),
        "violating_motor_samples": int(out.sum()),
        "saturated_fraction": float(per_step.mean()) if per_step.size else math.nan,
        "within_band": bool(r.size > 0 and not out.any()),
    }


def run_metrics(
    log: Mapping[str, ArrayLike],
    *,
    wall_time: float | None = None,
    t_cut: float = L2_TRANSIENT_CUT,
    thrust_cut: float = THRUST_TRANSIENT_CUT,
) -> dict[str, object]:
    """Metrics of one run from its logged columns (``time``, ``error.norm``, ``error.user_norm``,
    ``motor.thrust[i]``, ``motor.requested[i]``, optionally ``funnel.H``, ``funnel.weighted_error``,
    ``funnel.diameter``). Rows with a NaN time or error (a diverged last row) are dropped."""
    t = np.asarray(log[TIME], dtype=float)
    e = np.asarray(log[ERROR], dtype=float)
    valid = np.isfinite(t) & np.isfinite(e)
    t, e = t[valid], e[valid]
    user = (
        np.asarray(log[USER_ERROR], dtype=float)[valid]
        if USER_ERROR in log
        else np.full_like(t, math.nan)
    )
    thrust = np.column_stack(
        [np.asarray(log[c], dtype=float)[valid] for c in thrust_columns("thrust")]
    )
    requested = np.column_stack(
        [np.asarray(log[c], dtype=float)[valid] for c in thrust_columns("requested")]
    )

    whole = thrust_band_stats(t, requested, 0.0)
    thrust_block: dict[str, object] = {
        "applied_min": _min(thrust),
        "applied_max": _max(thrust),
        "requested_min": _min(requested),
        "requested_max": _max(requested),
        "saturated_fraction": whole["saturated_fraction"],
        "whole_run": whole,
        "after_transient": thrust_band_stats(t, requested, thrust_cut),
    }
    if "u.thrust" in log:
        total = np.asarray(log["u.thrust"], dtype=float)[valid]
        thrust_block["total_min"] = _min(total)
        thrust_block["total_max"] = _max(total)
    m: dict[str, object] = {
        "samples": int(t.size),
        "t_end": float(t[-1]) if t.size else math.nan,
        "error": _error_block(t, e, t_cut),
        "user_error": _error_block(t, user, t_cut),
        "thrust": thrust_block,
        "wall_time": wall_time,
    }
    if "funnel.case" in log:
        cases = np.asarray(log["funnel.case"], dtype=float)[valid]
        values, counts = np.unique(cases[np.isfinite(cases)], return_counts=True)
        m["eta_case_fraction"] = {
            str(int(v)): float(c) / max(1, cases.size)
            for v, c in zip(values, counts, strict=True)
        }
    if "funnel.H" in log:
        m["min_H"] = _min(np.asarray(log["funnel.H"], dtype=float)[valid])
    if "funnel.weighted_error" in log and "funnel.diameter" in log:
        margin = (
            np.asarray(log["funnel.diameter"], dtype=float)[valid]
            - np.asarray(log["funnel.weighted_error"], dtype=float)[valid]
        )
        m["funnel_margin"] = funnel_margin_stats(t, margin)
    return m


def _error_block(t: FloatArray, e: FloatArray, t_cut: float) -> dict[str, float]:
    return {
        "rms": rms(e),
        "max": _max(e),
        "l2": l2_norm(t, e),
        "l2_after_cut": l2_norm(t, e, t_cut),
        "cut": float(t_cut),
    }


def funnel_margin_stats(t: ArrayLike, margin: ArrayLike) -> dict[str, float | int]:
    """(η_max − η²) − eᵀMe per step: its minimum, where it occurs and how many steps are ≤ 0."""
    t_ = np.asarray(t, dtype=float)
    m = np.asarray(margin, dtype=float)
    if m.size == 0:
        return {
            "min": math.nan,
            "time_of_min": math.nan,
            "violations": 0,
            "nan_samples": 0,
        }
    nan = ~np.isfinite(m)
    finite = np.where(nan, np.inf, m)
    i = int(np.argmin(finite))
    return {
        "min": float(m[i]) if np.isfinite(m[i]) else math.nan,
        "time_of_min": float(t_[i]),
        "violations": int(np.sum(m <= 0.0)),
        "nan_samples": int(nan.sum()),
    }


# ----------------------------------------------------------------------------------------------------------------
# Claims
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunSummary:
    """What a claim needs of one run: its metrics, whether it ran to the end, and (for C3's curve reading) its
    L2 history ``(t, √cumtrapz ‖e‖²)``."""

    metrics: Mapping[str, object]
    diverged: bool = False
    divergence: str | None = None
    """Why and when it stopped, quoted by the claims it voids."""
    l2_curve: tuple[FloatArray, FloatArray] | None = None

    def error(self, key: str, block: str = "error") -> float:
        return float(self.metrics[block][key])  # type: ignore[index]


Runs = Mapping[str, RunSummary]


def _missing(runs: Runs, ids: list[str]) -> dict[str, object] | None:
    absent = [r for r in ids if r not in runs]
    if absent:
        return {"holds": False, "reason": f"missing runs: {', '.join(absent)}"}
    diverged = [r for r in ids if runs[r].diverged]
    if diverged:
        why = "; ".join(
            f"{r}: {runs[r].divergence or 'stopped early'}" for r in diverged
        )
        return {
            "holds": False,
            "reason": f"diverged runs: {why}",
            "runs": ids,
        }
    return None


def _less(a: float, b: float) -> bool:
    return bool(math.isfinite(a) and math.isfinite(b) and a < b)


def claim_funnel_beats_classical(runs: Runs, condition: str) -> dict[str, object]:
    """C1 (nominal) / C2 (offnominal): the funnel run's ‖e‖ is smaller than the classical run's, on RMS and on the
    final L2 norm. User-trajectory numbers are reported beside and do not decide the claim."""
    f_id, c_id = f"{condition}/funnel", f"{condition}/classical"
    bad = _missing(runs, [f_id, c_id])
    if bad:
        return bad
    f, c = runs[f_id], runs[c_id]
    rms_f, rms_c = f.error("rms"), c.error("rms")
    l2_f, l2_c = f.error("l2"), c.error("l2")
    return {
        "holds": _less(rms_f, rms_c) and _less(l2_f, l2_c),
        "condition": condition,
        "statement": f"{condition}: funnel ‖e‖ < classical ‖e‖ (RMS and final L2)",
        "rms": {"funnel": rms_f, "classical": rms_c, "holds": _less(rms_f, rms_c)},
        "l2": {"funnel": l2_f, "classical": l2_c, "holds": _less(l2_f, l2_c)},
        "user_error": {
            "note": "‖[p; v] − [p_user; v_user]‖, the reference plotter's error; beside the claim, not deciding it",
            "rms": {
                "funnel": f.error("rms", "user_error"),
                "classical": c.error("rms", "user_error"),
            },
            "l2": {
                "funnel": f.error("l2", "user_error"),
                "classical": c.error("l2", "user_error"),
            },
            "funnel_smaller_on_both": _less(
                f.error("rms", "user_error"), c.error("rms", "user_error")
            )
            and _less(f.error("l2", "user_error"), c.error("l2", "user_error")),
        },
    }


def claim_offnominal_funnel_beats_nominal_classical(
    runs: Runs, t_cut: float = L2_TRANSIENT_CUT
) -> dict[str, object]:
    """C3: L2 of ‖e‖ accumulated over t ≥ cut, offnominal funnel < nominal classical (paper Fig. 6)."""
    f_id, c_id = "offnominal/funnel", "nominal/classical"
    bad = _missing(runs, [f_id, c_id])
    if bad:
        return bad
    f, c = runs[f_id], runs[c_id]
    cuts = {float(f.metrics["error"]["cut"]), float(c.metrics["error"]["cut"])}  # type: ignore[index]
    if cuts != {float(t_cut)}:
        return {
            "holds": False,
            "reason": f"runs were evaluated with cut(s) {sorted(cuts)} s, not {t_cut} s",
        }
    a, b = f.error("l2_after_cut"), c.error("l2_after_cut")
    if not (math.isfinite(a) and math.isfinite(b)):
        return {
            "holds": False,
            "reason": f"no L2 after the {t_cut} s cut: a run ends before it "
            f"({f_id} {f.metrics.get('t_end')} s, {c_id} {c.metrics.get('t_end')} s)",
            "cut": float(t_cut),
        }
    return {
        "holds": _less(a, b),
        "statement": "L2 of ‖e‖ over t ≥ cut: offnominal funnel < nominal classical",
        "cut": float(t_cut),
        "l2_after_cut": {"offnominal/funnel": a, "nominal/classical": b},
        "l2_whole_run": {
            "offnominal/funnel": f.error("l2"),
            "nominal/classical": c.error("l2"),
        },
        "user_error_l2_after_cut": {
            "offnominal/funnel": f.error("l2_after_cut", "user_error"),
            "nominal/classical": c.error("l2_after_cut", "user_error"),
        },
        "curve_reading": l2_curve_comparison(
            f.l2_curve, c.l2_curve, t_cut, labels=(f_id, c_id)
        ),
    }


def l2_curve_comparison(
    a: tuple[FloatArray, FloatArray] | None,
    b: tuple[FloatArray, FloatArray] | None,
    t_cut: float,
    labels: tuple[str, str] = ("a", "b"),
) -> dict[str, object]:
    """Fig. 6 read literally: is curve ``a`` (L2 from t = 0) below curve ``b`` at every t ≥ ``t_cut``?

    Reported beside C3, not deciding it: the cumulative-from-0 curves still carry the take-off burst, which the
    paper's "after the transient" sets aside. ``b`` is interpolated onto ``a``'s times."""
    if a is None or b is None:
        return {"available": False}
    ta, la = np.asarray(a[0], dtype=float), np.asarray(a[1], dtype=float)
    tb, lb = np.asarray(b[0], dtype=float), np.asarray(b[1], dtype=float)
    t_end = min(float(ta[-1]), float(tb[-1])) if ta.size and tb.size else math.nan
    keep = (ta >= t_cut - 1e-12) & (ta <= t_end + 1e-12)
    if not keep.any():
        return {"available": False, "reason": f"no common samples after {t_cut} s"}
    t = ta[keep]
    below = la[keep] < np.interp(t, tb, lb)
    crossing = math.nan
    if not below.all() and below[-1]:
        # the last time the ordering flipped to "a below b" (a curve that dips below and stays there)
        crossing = float(t[np.flatnonzero(~below)[-1] + 1])
    return {
        "available": True,
        "below_at_every_t_after_cut": bool(below.all()),
        "fraction_of_time_below": float(below.mean()),
        "below_from": float(t[0]) if below.all() else crossing,
        "final_l2": {
            labels[0]: float(la[keep][-1]),
            labels[1]: float(np.interp(t[-1], tb, lb)),
        },
    }


def claim_requested_thrust_in_band(
    runs: Runs, run_ids: list[str], thrust_cut: float = THRUST_TRANSIENT_CUT
) -> dict[str, object]:
    """C4: every motor's *requested* (pre-saturation) thrust stays within [THRUST_MIN, THRUST_MAX] N.

    ``holds`` is the paper's literal claim, over the whole run; ``holds_after_transient`` restricts it to
    t ≥ ``thrust_cut``. Counts are of requested-thrust violations; the applied thrust is clipped into the band by
    construction and would prove nothing."""
    bad = _missing(runs, run_ids)
    if bad:
        return bad
    per_run: dict[str, object] = {}
    whole_ok, after_ok = True, True
    for rid in run_ids:
        th = runs[rid].metrics["thrust"]
        whole, after = th["whole_run"], th["after_transient"]  # type: ignore[index]
        if float(after["from_time"]) != float(thrust_cut):
            return {
                "holds": False,
                "reason": f"{rid} was evaluated with thrust cut {after['from_time']} s",
            }
        whole_ok &= bool(whole["within_band"])
        after_ok &= bool(after["within_band"])
        per_run[rid] = {"whole_run": dict(whole), "after_transient": dict(after)}
    return {
        "holds": whole_ok,
        "holds_after_transient": after_ok,
        "statement": f"requested thrust of every motor within [{THRUST_MIN}, {THRUST_MAX}] N",
        "band": [THRUST_MIN, THRUST_MAX],
        "transient_cut": float(thrust_cut),
        "runs": per_run,
    }


def claim_funnel_constraint(runs: Runs, run_ids: list[str]) -> dict[str, object]:
    """C5: eᵀMe < η_max − η² (funnel.weighted_error < funnel.diameter) at every logged step of the funnel runs."""
    bad = _missing(runs, run_ids)
    if bad:
        return bad
    per_run: dict[str, object] = {}
    ok = True
    for rid in run_ids:
        fm = runs[rid].metrics.get("funnel_margin")
        if fm is None:
            return {
                "holds": False,
                "reason": f"{rid} has no funnel.weighted_error / funnel.diameter log",
            }
        fm = dict(fm)  # type: ignore[arg-type]
        run_ok = (
            fm["violations"] == 0
            and fm["nan_samples"] == 0
            and math.isfinite(fm["min"])
        )
        ok &= run_ok
        per_run[rid] = {**fm, "holds": run_ok, "min_H": runs[rid].metrics.get("min_H")}
    margins = [float(v["min"]) for v in per_run.values()]  # type: ignore[index]
    return {
        "holds": ok,
        "statement": "eᵀMe < η_max − η² at every step (funnel runs)",
        "min_margin": min(margins) if margins else math.nan,
        "runs": per_run,
    }


def evaluate_claims(
    runs: Runs,
    *,
    t_cut: float = L2_TRANSIENT_CUT,
    thrust_cut: float = THRUST_TRANSIENT_CUT,
) -> dict[str, dict[str, object]]:
    """C1–C5 over the paper runs (``"<condition>/<controller>"`` keys); baseline runs are ignored."""
    paper = [
        "nominal/funnel",
        "nominal/classical",
        "offnominal/funnel",
        "offnominal/classical",
    ]
    return {
        "C1": claim_funnel_beats_classical(runs, "nominal"),
        "C2": claim_funnel_beats_classical(runs, "offnominal"),
        "C3": claim_offnominal_funnel_beats_nominal_classical(runs, t_cut),
        "C4": claim_requested_thrust_in_band(runs, paper, thrust_cut),
        "C5": claim_funnel_constraint(runs, ["nominal/funnel", "offnominal/funnel"]),
    }
