"""Metrics and claims C1–C5 on synthetic signals with known answers (no FMU, no plant)."""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np
import pytest

from sim.plant.airframe import load_airframe
from sim.report import metrics
from sim.report.claims import (
    Claim,
    FunnelBeatsClassical,
    FunnelConstraint,
    NotDecided,
    OffnominalBeatsNominal,
    RequestedThrustInBand,
    RunSummary,
    evaluate_claims,
)
from sim.report.results import thrust_band

BAND = thrust_band(load_airframe("x8"))
"""The X8's per-motor thrust band, N (the synthetic runs' motors saturate in it)."""
H = 0.005


C = TypeVar("C", bound=Claim)


def _kind(claims: dict[str, Claim], cid: str, kind: type[C]) -> C:
    """The claim, asserted to be of the kind its outcome implies (decided on numbers, or not decided and why)."""
    c = claims[cid]
    assert isinstance(c, kind), f"{cid} is {c!r}"
    return c


def _t(duration: float = 4.0) -> np.ndarray:
    return np.arange(round(duration / H) + 1) * H


def test_cumulative_trapezoid_is_exact_for_a_linear_signal() -> None:
    t = _t(2.0)
    np.testing.assert_allclose(metrics.cumulative_trapezoid(t, t), t**2 / 2, atol=1e-12)


def test_cumulative_trapezoid_rejects_mismatched_shapes() -> None:
    with pytest.raises(ValueError, match="equal length"):
        metrics.cumulative_trapezoid([0.0, 1.0], [1.0])


def test_l2_of_a_constant_error_is_c_sqrt_t_and_restarts_at_the_cut() -> None:
    t = _t(4.0)
    e = np.full_like(t, 0.3)
    assert metrics.l2_norm(t, e) == pytest.approx(0.3 * math.sqrt(4.0), rel=1e-12)
    assert metrics.l2_norm(t, e, t_from=1.0) == pytest.approx(
        0.3 * math.sqrt(3.0), rel=1e-12
    )
    hist = metrics.l2_norm_history(t, e)
    np.testing.assert_allclose(hist, 0.3 * np.sqrt(t), atol=1e-12)


def test_l2_of_a_ramp_matches_the_trapezoid_sum() -> None:
    # e = t: ∫ t² = T³/3, trapezoid error h²T/6 is known exactly for a quadratic integrand.
    t = _t(2.0)
    exact = math.sqrt(2.0**3 / 3 + H**2 * 2.0 / 6)
    assert metrics.l2_norm(t, t) == pytest.approx(exact, rel=1e-12)


def test_rms() -> None:
    assert metrics.rms([3.0, 4.0]) == pytest.approx(math.sqrt(12.5))
    assert math.isnan(metrics.rms([]))


def _requested(t: np.ndarray, bad_steps: list[int], value: float = 12.0) -> np.ndarray:
    r = np.full((t.size, 8), 2.5)
    for k in bad_steps:
        r[k, 3] = value
    return r


def test_band_fraction_counts_steps_with_any_motor_outside() -> None:
    t = _t(0.045)  # 10 samples
    r = _requested(t, [1, 2])
    r[2, 5] = 0.1  # same step, second motor: one step, two motor samples
    stats = metrics.thrust_band_stats(t, r, BAND)
    assert stats.samples == 10
    assert stats.violating_steps == 2
    assert stats.violating_motor_samples == 3
    assert stats.saturated_fraction == pytest.approx(0.2)
    assert stats.within_band is False
    assert stats.requested_max == 12.0 and stats.requested_min == 0.1
    assert stats.first_violation_time == pytest.approx(t[1])
    assert stats.last_violation_time == pytest.approx(t[2])
    after = metrics.thrust_band_stats(t, r, BAND, t_from=0.015)
    assert after.samples == 7 and after.within_band is True
    assert after.saturated_fraction == 0.0
    assert after.first_violation_time is None


def test_band_edges_are_inside() -> None:
    r = np.array([[BAND[0]] * 4 + [BAND[1]] * 4])
    assert metrics.thrust_band_stats([0.0], r, BAND).within_band is True


def synthetic_log(
    duration: float = 4.0,
    error: float = 0.05,
    bad_thrust_steps: tuple[int, ...] = (),
    margin_dip: float | None = None,
    with_funnel: bool = True,
) -> dict[str, np.ndarray]:
    """A run: constant ‖e‖, user error 2‖e‖, hover thrust, funnel diameter 0.5 and eᵀMe = ‖e‖²."""
    t = _t(duration)
    log: dict[str, np.ndarray] = {
        "time": t,
        "error.norm": np.full_like(t, error),
        "error.user_norm": np.full_like(t, 2 * error),
        "u.thrust": np.full_like(t, 19.86),
    }
    req = _requested(t, list(bad_thrust_steps))
    for i in range(8):
        log[f"motor.requested[{i + 1}]"] = req[:, i]
        log[f"motor.thrust[{i + 1}]"] = np.clip(req[:, i], BAND[0], BAND[1])
    if with_funnel:
        weighted = np.full_like(t, error**2)
        diameter = np.full_like(t, 0.5)
        if margin_dip is not None:
            weighted[t.size // 2] = (
                0.5 + margin_dip
            )  # eᵀMe reaches above the funnel at one step
        log["funnel.weighted_error"] = weighted
        log["funnel.diameter"] = diameter
        log["funnel.H"] = diameter - weighted
    else:
        log["funnel.H"] = np.ones_like(t)
    return log


def test_run_metrics_of_a_known_run() -> None:
    log = synthetic_log(error=0.05, bad_thrust_steps=(3, 4))
    m = metrics.run_metrics(log, wall_time=1.5, band=BAND)
    assert m.samples == 801 and m.t_end == pytest.approx(4.0)
    err = m.error
    assert err.rms == pytest.approx(0.05) and err.max == pytest.approx(0.05)
    assert err.l2 == pytest.approx(0.05 * 2.0)
    assert err.l2_after_cut == pytest.approx(0.05 * math.sqrt(2.0))
    assert m.user_error.rms == pytest.approx(0.1)
    th = m.thrust
    assert th.applied_max == BAND[1] and th.requested_max == 12.0
    assert th.whole_run.violating_steps == 2 and th.whole_run.within_band is False
    assert th.after_transient.within_band is True  # steps 3, 4 are before 0.5 s
    assert th.total_min == pytest.approx(19.86)
    assert m.min_H == pytest.approx(0.5 - 0.0025)
    assert m.funnel_margin is not None and m.funnel_margin.violations == 0
    assert m.wall_time == 1.5


def test_run_metrics_drop_a_trailing_nan_row() -> None:
    log = synthetic_log(duration=1.0)
    for name in log:
        if name != "time":
            log[name] = log[name].copy()
            log[name][-1] = (
                math.nan
            )  # the row of a divergence: plant logged, FMU outputs missing
    m = metrics.run_metrics(log, band=BAND)
    assert m.samples == log["time"].size - 1
    assert math.isfinite(m.error.l2)


def test_funnel_margin_reports_the_violation() -> None:
    m = metrics.run_metrics(synthetic_log(margin_dip=0.01), band=BAND)
    fm = m.funnel_margin
    assert fm is not None
    assert fm.violations == 1
    assert fm.min == pytest.approx(-0.01)
    assert fm.time_of_min == pytest.approx(2.0)


# ----------------------------------------------------------------------------------------------------------------
# Claims on fabricated summaries
# ----------------------------------------------------------------------------------------------------------------


def _summary(log: dict[str, np.ndarray], diverged: str | None = None) -> RunSummary:
    m = metrics.run_metrics(log, band=BAND)
    t, e = log["time"], log["error.norm"]
    return RunSummary(
        m, diverged is not None, diverged, (t, metrics.l2_norm_history(t, e))
    )


def paper_runs(**override: RunSummary) -> dict[str, RunSummary]:
    runs = {
        "nominal/funnel": _summary(synthetic_log(error=0.02)),
        "nominal/classical": _summary(synthetic_log(error=0.04, with_funnel=False)),
        "offnominal/funnel": _summary(synthetic_log(error=0.03)),
        "offnominal/classical": _summary(synthetic_log(error=0.08, with_funnel=False)),
    }
    runs.update(override)
    return runs


def test_all_claims_hold_on_a_good_experiment() -> None:
    claims = evaluate_claims(paper_runs(), band=BAND)
    assert {k: c.holds for k, c in claims.items()} == dict.fromkeys(
        ("C1", "C2", "C3", "C4", "C5"), True
    )
    assert _kind(claims, "C1", FunnelBeatsClassical).rms.to_json() == {
        "funnel": pytest.approx(0.02),
        "classical": pytest.approx(0.04),
        "holds": True,
    }
    c3 = _kind(claims, "C3", OffnominalBeatsNominal)
    assert c3.cut == metrics.L2_TRANSIENT_CUT
    assert c3.curve_reading.below_at_every_t_after_cut is True
    c4 = _kind(claims, "C4", RequestedThrustInBand)
    assert c4.transient_cut == metrics.THRUST_TRANSIENT_CUT
    c5 = _kind(claims, "C5", FunnelConstraint)
    assert c5.min_margin == pytest.approx(0.5 - 0.03**2)


def test_c1_fails_when_the_funnel_error_is_larger() -> None:
    runs = paper_runs(**{"nominal/funnel": _summary(synthetic_log(error=0.05))})
    c1 = _kind(evaluate_claims(runs, band=BAND), "C1", FunnelBeatsClassical)
    assert c1.holds is False
    assert c1.rms.holds is False and c1.l2.holds is False
    assert c1.user_error.funnel_smaller_on_both is False


def test_c1_needs_both_rms_and_l2() -> None:
    # RMS does not grow with the horizon, L2 does: a shorter classical log has the larger RMS, the smaller L2.
    short_classical = _summary(
        synthetic_log(duration=0.5, error=0.04, with_funnel=False)
    )
    claims = evaluate_claims(
        paper_runs(**{"nominal/classical": short_classical}), band=BAND
    )
    c1 = _kind(claims, "C1", FunnelBeatsClassical)
    assert c1.rms.holds is True and c1.l2.holds is False
    assert c1.holds is False


def test_a_diverged_run_voids_its_claims_with_the_reason() -> None:
    why = "stopped at t = 2.840 s: rope_overstretch (strain 0.06)"
    runs = paper_runs(
        **{
            "offnominal/classical": _summary(
                synthetic_log(duration=2.84, error=0.2), diverged=why
            )
        }
    )
    claims = evaluate_claims(runs, band=BAND)
    c2 = _kind(claims, "C2", NotDecided)
    assert c2.holds is False and why in c2.reason
    c4 = _kind(claims, "C4", NotDecided)
    assert c4.holds is False and "offnominal/classical" in c4.reason
    # claims that do not involve the diverged run are still decided on the numbers
    assert _kind(claims, "C1", FunnelBeatsClassical).holds is True
    assert _kind(claims, "C3", OffnominalBeatsNominal).holds is True
    assert _kind(claims, "C5", FunnelConstraint).holds is True


def test_a_missing_run_is_named() -> None:
    runs = paper_runs()
    del runs["offnominal/funnel"]
    claims = evaluate_claims(runs, band=BAND)
    for cid in ("C2", "C3", "C4", "C5"):
        c = _kind(claims, cid, NotDecided)
        assert c.holds is False
        assert "missing runs: offnominal/funnel" in c.reason
    assert claims["C1"].holds is True


def test_c3_compares_the_l2_after_the_cut() -> None:
    # Off-nominal funnel: a big take-off error in the first second, then small; nominal classical: medium throughout.
    log = synthetic_log(error=0.03)
    log["error.norm"] = np.where(log["time"] < 1.0, 0.5, 0.03)
    runs = paper_runs(**{"offnominal/funnel": _summary(log)})
    c3 = _kind(evaluate_claims(runs, band=BAND), "C3", OffnominalBeatsNominal)
    assert c3.holds is True  # after 2 s: 0.03 < 0.04
    assert c3.l2_whole_run["offnominal/funnel"] > c3.l2_whole_run["nominal/classical"]
    cr = c3.curve_reading
    # the L2-from-0 curve still carries the take-off
    assert cr.below_at_every_t_after_cut is False
    assert cr.fraction_of_time_below is not None
    assert 0.0 <= cr.fraction_of_time_below < 1.0


def test_c3_fails_when_the_offnominal_funnel_is_worse() -> None:
    runs = paper_runs(**{"offnominal/funnel": _summary(synthetic_log(error=0.06))})
    assert (
        _kind(evaluate_claims(runs, band=BAND), "C3", OffnominalBeatsNominal).holds
        is False
    )


def test_c4_separates_the_whole_run_from_after_the_transient() -> None:
    runs = paper_runs(
        **{
            "nominal/funnel": _summary(
                synthetic_log(error=0.02, bad_thrust_steps=(3, 4, 5))
            )
        }
    )
    c4 = _kind(evaluate_claims(runs, band=BAND), "C4", RequestedThrustInBand)
    assert c4.holds is False
    assert c4.holds_after_transient is True
    whole = c4.runs["nominal/funnel"].whole_run
    assert whole.violating_steps == 3
    assert whole.saturated_fraction == pytest.approx(3 / 801)


def test_c4_fails_after_the_transient_too_when_a_late_request_leaves_the_band() -> None:
    late = synthetic_log(error=0.02, bad_thrust_steps=(600,))
    claims = evaluate_claims(
        paper_runs(**{"offnominal/funnel": _summary(late)}), band=BAND
    )
    c4 = _kind(claims, "C4", RequestedThrustInBand)
    assert c4.holds is False and c4.holds_after_transient is False


def test_c5_fails_on_a_single_step_outside_the_funnel() -> None:
    runs = paper_runs(
        **{"offnominal/funnel": _summary(synthetic_log(error=0.03, margin_dip=1e-4))}
    )
    c5 = _kind(evaluate_claims(runs, band=BAND), "C5", FunnelConstraint)
    assert c5.holds is False
    assert c5.runs["offnominal/funnel"].violations == 1
    assert c5.runs["nominal/funnel"].holds is True


def test_c5_needs_the_funnel_columns() -> None:
    runs = paper_runs(
        **{"nominal/funnel": _summary(synthetic_log(error=0.02, with_funnel=False))}
    )
    c5 = _kind(evaluate_claims(runs, band=BAND), "C5", NotDecided)
    assert c5.holds is False and "funnel.weighted_error" in c5.reason


def test_eta_case_shares() -> None:
    log = synthetic_log(duration=0.995)  # 200 samples
    log["funnel.case"] = np.repeat([2.0, 4.0], [150, 50])
    m = metrics.run_metrics(log, band=BAND)
    assert m.eta_case_fraction == {"2": 0.75, "4": 0.25}


def test_c3_is_undecided_when_a_run_ends_before_the_cut() -> None:
    runs = paper_runs(
        **{
            "nominal/classical": _summary(
                synthetic_log(duration=1.0, error=0.04, with_funnel=False)
            )
        }
    )
    c3 = _kind(evaluate_claims(runs, band=BAND), "C3", NotDecided)
    assert c3.holds is False and "ends before" in c3.reason


def _tracking_log(n: int, lag: float) -> dict[str, np.ndarray]:
    """The plant's marker moving along p(t) = (t, 2t, −t) with v = (1, 2, −1), `lag` s behind the reference's."""
    t = np.arange(n) * 0.005
    log: dict[str, np.ndarray] = {"time": t}
    for i, (a, slope) in enumerate(zip("xyz", (1.0, 2.0, -1.0), strict=True)):
        log[f"ref.pos.{a}"] = slope * t
        log[f"ref.vel.{a}"] = np.full(n, slope)
        log[f"plant.pos.{a}"] = slope * (t - lag)
        log[f"plant.vel.{a}"] = np.full(n, slope)
        log[f"user.pos.{a}"] = slope * t + (0.01 if i == 0 else 0.0)
    return log


def test_the_true_error_is_taken_when_the_thrust_acts() -> None:
    true_error, mission_error = metrics.true_error, metrics.mission_error
    lag = 0.003  # the plant flies the reference 3 ms late: what an actuator delay of 3 ms does
    log = _tracking_log(40, lag)
    np.testing.assert_allclose(
        true_error(log), np.sqrt(6.0) * lag * np.ones(40), rtol=1e-12
    )
    aligned = true_error(log, actuator_delay=lag)
    assert aligned.size == 39  # t_k + 3 ms past the last row: left out
    np.testing.assert_allclose(aligned, 0.0, atol=1e-15)
    np.testing.assert_allclose(
        mission_error(log), np.hypot(0.01 + lag, np.hypot(2 * lag, lag)), rtol=1e-12
    )
    log["plant.pos.x"][-3:] = np.nan  # a diverged run's last rows
    assert true_error(log).size == 37
