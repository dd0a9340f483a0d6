"""The tuner's validation: starting and tuned gains on scenarios the tuner never saw, paired by scenario.

Per gains: completed runs; median and 90th-percentile RMS ‖e‖ and the largest max ‖e‖ over the scenarios *both*
completed (the same plants for both, so a tuned set that also flies the hard ones is not charged for them); C5
held over the whole horizon (funnel); C4 after the take-off transient (completed runs). Then:

* the **Wilcoxon signed-rank test** (scipy, two-sided, zero differences dropped) on the paired RMS ‖e‖ of the
  scenarios both completed, with the median of tuned − starting;
* the **completion pairs**: scenarios only one of them completed, with the exact two-sided sign test on them
  (scipy's binomtest: were the flips one-sided by more than chance?);
* a **verdict**: ``better`` when the tuned gains complete at least as many scenarios, their p90 RMS is lower and
  the Wilcoxon test finds them lower at p < 0.05; ``worse`` when they complete fewer, or the test finds them higher
  at p < 0.05 without completing more; ``mixed`` when they complete more but the test finds them higher; otherwise
  ``not distinguishable``.

Where the scenarios vary over ranges (an envelope), :func:`halves` splits the completions by each range: how many
of the scenarios below and above a split value (the range's midpoint in the summary) each side completed, so that
a reader sees where in the envelope the starting gains fail and whether the tuned ones fail there too (e.g. an
uncompensated actuator latency beyond the delay margin).

``validation.parquet`` holds the pairs (scenario fields, each side's status, RMS, max ‖e‖, C5, C4), and
``validation_rms.png`` plots tuned against starting RMS ‖e‖ per scenario.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from sim.campaign.summary import c4_after_transient, c5_held

ALPHA = 0.05
SIDES = ("start", "tuned")
LABELS = {"start": "starting gains", "tuned": "tuned gains"}


def _rms(r: Mapping[str, Any]) -> float:
    v = r.get("rms_e")
    return float(v) if r["status"] == "completed" and v is not None else math.nan


def _side(
    rows: Sequence[Mapping[str, Any]], both: Sequence[int], funnel: bool
) -> dict[str, Any]:
    done = [r for r in rows if r["status"] == "completed"]
    rms = np.array([_rms(rows[i]) for i in both])
    max_e = np.array([float(rows[i]["max_e"]) for i in both])
    return {
        "runs": len(rows),
        "completed": len(done),
        "median_rms_e": float(np.median(rms)) if rms.size else math.nan,
        "p90_rms_e": float(np.quantile(rms, 0.9)) if rms.size else math.nan,
        "max_max_e": float(np.max(max_e)) if max_e.size else math.nan,
        "c5_held": sum(c5_held(r) for r in rows) if funnel else None,
        "c4_after_transient": sum(c4_after_transient(r) for r in done),
    }


def compare(
    scenarios: Sequence[Mapping[str, Any]],
    start: Sequence[Mapping[str, Any]],
    tuned: Sequence[Mapping[str, Any]],
    controller: str,
) -> dict[str, Any]:
    """The paired comparison of two equally long row lists (row i of each = scenario i)."""
    from scipy.stats import binomtest, wilcoxon

    both = [
        i
        for i, (a, b) in enumerate(zip(start, tuned, strict=True))
        if a["status"] == "completed" and b["status"] == "completed"
    ]
    funnel = controller == "funnel"
    sides = {"start": _side(start, both, funnel), "tuned": _side(tuned, both, funnel)}
    d = np.array([_rms(tuned[i]) - _rms(start[i]) for i in both])
    test: dict[str, Any] = {"pairs": len(both), "median_difference": math.nan}
    test.update(statistic=math.nan, p_value=math.nan)
    if np.count_nonzero(d) > 0:
        w = wilcoxon(d, zero_method="wilcox", alternative="two-sided")
        test.update(
            statistic=float(w.statistic),
            p_value=float(w.pvalue),
            median_difference=float(np.median(d)),
        )
    elif d.size:
        test.update(median_difference=0.0, p_value=1.0)
    only_start = sum(
        a["status"] == "completed" and b["status"] != "completed"
        for a, b in zip(start, tuned, strict=True)
    )
    only_tuned = sum(
        b["status"] == "completed" and a["status"] != "completed"
        for a, b in zip(start, tuned, strict=True)
    )
    flips = only_start + only_tuned
    sign_p = float(binomtest(only_tuned, flips).pvalue) if flips else 1.0
    verdict, why = _verdict(sides, test)
    return {
        "controller": controller,
        "scenarios": len(scenarios),
        **sides,
        "wilcoxon": test,
        "completion_pairs": {
            "only_start_completed": only_start,
            "only_tuned_completed": only_tuned,
            "sign_test_p_value": sign_p,
        },
        "verdict": verdict,
        "reason": why,
        "pairs": [
            {
                "scenario": dict(sc),
                **{f"{k}_{f}": v for k, r in (("start", a), ("tuned", b)) for f, v in _brief(r, funnel).items()},
            }
            for sc, a, b in zip(scenarios, start, tuned, strict=True)
        ],
    }  # fmt: skip


def _brief(r: Mapping[str, Any], funnel: bool) -> dict[str, Any]:
    done = r["status"] == "completed"
    return {
        "status": r["status"],
        "stop_time": r.get("stop_time"),
        "rms_e": _rms(r),
        "max_e": float(r["max_e"]) if done and r["max_e"] is not None else math.nan,
        "c5_held": c5_held(r) if funnel else None,
        "c4_after_transient": c4_after_transient(r) if done else None,
    }


def _verdict(sides: Mapping[str, Any], test: Mapping[str, Any]) -> tuple[str, str]:
    s, t = sides["start"], sides["tuned"]
    significant = test["p_value"] < ALPHA
    lower = significant and test["median_difference"] < 0
    higher = significant and test["median_difference"] > 0
    p = f"Wilcoxon p = {test['p_value']:.3g} on {test['pairs']} pairs"
    runs = f"{t['completed']} vs {s['completed']} of {s['runs']} completed"
    if t["completed"] >= s["completed"] and lower and t["p90_rms_e"] < s["p90_rms_e"]:
        return "better", f"{runs}; RMS ‖e‖ lower ({p}), p90 lower"
    if t["completed"] < s["completed"]:
        return "worse", f"{runs}"
    if higher and t["completed"] == s["completed"]:
        return "worse", f"{runs}; RMS ‖e‖ higher ({p})"
    if higher:
        return "mixed", f"{runs}, but RMS ‖e‖ higher ({p})"
    if lower:
        return (
            "not distinguishable",
            f"{runs}; RMS ‖e‖ lower ({p}) but p90 not lower",
        )
    return "not distinguishable", f"{runs}; RMS ‖e‖ not different at p < {ALPHA} ({p})"


def _fmt(x: float | None, digits: int = 4) -> str:
    if x is None:
        return "–"
    return "–" if isinstance(x, float) and math.isnan(x) else f"{x:.{digits}g}"


def markdown(comp: Mapping[str, Any]) -> list[str]:
    """The validation section of the tuner's summary.md."""
    n = comp["scenarios"]
    w, c = comp["wilcoxon"], comp["completion_pairs"]
    lines = [
        f"**Verdict: {comp['verdict']}.** Tuned against starting gains on the {n} validation scenarios: "
        f"{comp['reason']}.",
        "",
        f"| {n} unseen scenarios | completed | median RMS ‖e‖ | p90 RMS ‖e‖ | max ‖e‖ | C5 held "
        "| C4 after the transient |",
        "|---|---|---|---|---|---|---|",
    ]
    for side in SIDES:
        s = comp[side]
        c5 = "n/a" if s["c5_held"] is None else f"{s['c5_held']}/{s['runs']}"
        lines.append(
            f"| {LABELS[side]} | {s['completed']}/{s['runs']} | {_fmt(s['median_rms_e'])} "
            f"| {_fmt(s['p90_rms_e'])} | {_fmt(s['max_max_e'])} | {c5} "
            f"| {s['c4_after_transient']}/{s['completed']} |"
        )
    lines += [
        "",
        f"RMS and max ‖e‖ over the {w['pairs']} scenarios both completed (max ‖e‖: the largest); C5 over every "
        "run (a run that stopped did not hold it), C4 over each side's completed runs. Wilcoxon signed-rank "
        f"on the paired RMS ‖e‖: p = {_fmt(w['p_value'], 3)}, median tuned − starting = "
        f"{_fmt(w['median_difference'], 3)}. Only the starting gains completed {c['only_start_completed']} "
        f"scenario(s), only the tuned gains {c['only_tuned_completed']} (sign test p = "
        f"{_fmt(c['sign_test_p_value'], 3)}).",
    ]
    return lines


def halves(
    comp: Mapping[str, Any],
    points: Sequence[Mapping[str, float]],
    splits: Mapping[str, float],
) -> list[dict[str, Any]]:
    """Completions per side below (≤) and above each split: ``points[i]`` = pair i's value of each split field."""
    pairs = comp["pairs"]
    if len(points) != len(pairs):
        raise ValueError(
            f"halves: {len(points)} points for {len(pairs)} validation pairs; give one per pair, in order"
        )
    rows = []
    for name, split in splits.items():
        row: dict[str, Any] = {"field": name, "split": split}
        below = [float(x[name]) <= split for x in points]
        for half, want in (("below", True), ("above", False)):
            sel = [p for p, b in zip(pairs, below, strict=True) if b is want]
            row[half] = {"scenarios": len(sel)} | {
                side: sum(p[f"{side}_status"] == "completed" for p in sel) for side in SIDES
            }  # fmt: skip
        rows.append(row)
    return rows


def halves_markdown(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The completions by range, as the summary's table: starting → tuned gains completed of the scenarios."""
    lines = [
        "| range | split | ≤ split: completed, starting → tuned | > split: completed, starting → tuned |",
        "|---|---|---|---|",
    ]
    for r in rows:
        cells = [
            f"{r[h]['start']} → {r[h]['tuned']} of {r[h]['scenarios']}"
            for h in ("below", "above")
        ]
        lines.append(f"| {r['field']} | {r['split']:.4g} | {cells[0]} | {cells[1]} |")
    return lines


def table(comp: Mapping[str, Any]) -> pa.Table:
    pairs = comp["pairs"]
    fields = sorted({k for p in pairs for k in p["scenario"]})
    cols: dict[str, list[Any]] = {
        f"sc.{f}": [p["scenario"].get(f) for p in pairs] for f in fields
    }
    for k in pairs[0] if pairs else ():
        if k != "scenario":
            cols[k] = [p[k] for p in pairs]
    return pa.table(cols)


def write(d: Path, comp: Mapping[str, Any]) -> list[Path]:
    """validation.parquet and validation_rms.png in ``d``."""
    pq.write_table(table(comp), d / "validation.parquet")
    return [figure(d / "validation_rms.png", comp)]


def figure(path: Path, comp: Mapping[str, Any]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pairs = comp["pairs"]
    a = np.array([p["start_rms_e"] for p in pairs], dtype=float)
    b = np.array([p["tuned_rms_e"] for p in pairs], dtype=float)
    finite = np.concatenate([a[np.isfinite(a)], b[np.isfinite(b)]])
    lo, hi = (finite.min() * 0.8, finite.max() * 1.25) if finite.size else (0.01, 1.0)
    top = hi * 1.15  # where a run that did not complete is drawn
    fig, ax = plt.subplots(figsize=(5.5, 5))
    both = np.isfinite(a) & np.isfinite(b)
    ax.scatter(
        a[both], b[both], s=22, c="tab:blue", label=f"both completed ({both.sum()})"
    )
    only_a = np.isfinite(a) & ~np.isfinite(b)
    only_b = ~np.isfinite(a) & np.isfinite(b)
    neither = ~np.isfinite(a) & ~np.isfinite(b)
    ax.scatter(
        a[only_a],
        np.full(only_a.sum(), top),
        marker="v",
        c="tab:red",
        s=30,
        label=f"tuned did not complete ({only_a.sum()})",
    )
    ax.scatter(
        np.full(only_b.sum(), top),
        b[only_b],
        marker="<",
        c="tab:green",
        s=30,
        label=f"starting did not complete ({only_b.sum()})",
    )
    if neither.any():
        ax.scatter(
            [top],
            [top],
            marker="x",
            c="black",
            s=40,
            label=f"neither completed ({neither.sum()})",
        )
    ax.plot([lo, hi], [lo, hi], color="0.5", lw=1, ls="--", label="tuned = starting")
    ax.axhline(top, color="0.85", lw=0.8)
    ax.axvline(top, color="0.85", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, top * 1.1)
    ax.set_ylim(lo, top * 1.1)
    ax.set_xlabel("RMS ‖e‖, starting gains (m)")
    ax.set_ylabel("RMS ‖e‖, tuned gains (m)")
    w = comp["wilcoxon"]
    ax.set_title(f"{comp['controller']}: {comp['verdict']} (Wilcoxon p = {_fmt(w['p_value'], 2)}, "
                 f"{comp['scenarios']} unseen scenarios)", fontsize=9)  # fmt: skip
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
