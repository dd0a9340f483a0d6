"""summary.md, summary.json and figures of a campaign, from its stored rows only (so ``sweep`` can be re-run to
refresh them, and a partial campaign summarises what it has).

The paper's comparisons, generalised over the scenarios: for every scenario flown by both controllers, does funnel
beat classical on RMS ‖e‖ (C1/C2's metric) and on L2; over the funnel runs, did C5 (eᵀMe < η_max − η² at every
step) hold; per controller, did the requested thrust stay in the band (C4) and how often did the run diverge.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

METRICS: tuple[tuple[str, str], ...] = (
    ("rms_e", "RMS ‖e‖"),
    ("max_e", "max ‖e‖"),
    ("rms_user_e", "RMS user error"),
    ("min_H", "min H"),
    ("saturated_fraction", "requested thrust out of band (fraction of steps)"),
    ("max_rope_tension", "max rope tension (N)"),
)
COLORS = {"funnel": "tab:blue", "classical": "tab:red", "baseline": "tab:gray"}
STATUS_MARK = {
    "completed": ("o", "tab:green"),
    "diverged": ("x", "tab:red"),
    "error": ("s", "black"),
}


def _num(v: Any) -> float:
    return float(v) if v is not None else math.nan


def _pct(a: int, b: int) -> str:
    return f"{100.0 * a / b:.0f} % ({a}/{b})" if b else "n/a (0 pairs)"


def c5_held(r: Mapping[str, Any]) -> bool:
    """C5 (eᵀMe < η_max − η² at every step) over the whole horizon: a run that stopped early did not hold it."""
    return bool(
        r["status"] == "completed"
        and r["c5_violations"] == 0
        and _num(r["c5_margin_min"]) > 0
    )


def c4_after_transient(r: Mapping[str, Any]) -> bool:
    """C4 after the take-off transient: every requested thrust in the band from then on."""
    return _num(r.get("saturated_fraction_after_transient")) == 0.0


def comparisons(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    by: dict[tuple[str, str], dict[str, Any]] = {
        (r["scenario_id"], r["controller"]): r for r in rows
    }
    scen = sorted({r["scenario_id"] for r in rows})
    pairs = [
        (by[(s, "funnel")], by[(s, "classical")])
        for s in scen
        if (s, "funnel") in by and (s, "classical") in by
    ]
    both = [
        (f, c)
        for f, c in pairs
        if f["status"] == "completed" and c["status"] == "completed"
    ]
    rms_wins = sum(_num(f["rms_e"]) < _num(c["rms_e"]) for f, c in both)
    l2_wins = sum(_num(f["l2_e"]) < _num(c["l2_e"]) for f, c in both)
    only_funnel = sum(
        f["status"] == "completed" and c["status"] == "diverged" for f, c in pairs
    )
    only_classical = sum(
        c["status"] == "completed" and f["status"] == "diverged" for f, c in pairs
    )
    funnel = [r for r in rows if r["controller"] == "funnel" and r["status"] != "error"]
    c5 = [r for r in funnel if c5_held(r)]
    per_ctrl: dict[str, Any] = {}
    for ctrl in sorted({r["controller"] for r in rows}):
        rs = [r for r in rows if r["controller"] == ctrl]
        ok = [r for r in rs if r["status"] == "completed"]
        per_ctrl[ctrl] = {
            "runs": len(rs),
            "completed": len(ok),
            "diverged": sum(r["status"] == "diverged" for r in rs),
            "error": sum(r["status"] == "error" for r in rs),
            "c4_in_band": sum(_num(r["saturated_fraction"]) == 0.0 for r in ok),
            "c4_in_band_after_transient": sum(c4_after_transient(r) for r in ok),
            "median_rms_e": float(np.nanmedian([_num(r["rms_e"]) for r in ok]))
            if ok
            else math.nan,
            "median_max_e": float(np.nanmedian([_num(r["max_e"]) for r in ok]))
            if ok
            else math.nan,
        }
    return {
        "pairs": len(pairs),
        "pairs_both_completed": len(both),
        "funnel_beats_classical_rms": rms_wins,
        "funnel_beats_classical_l2": l2_wins,
        "only_funnel_completed": only_funnel,
        "only_classical_completed": only_classical,
        "funnel_runs": len(funnel),
        "c5_held": len(c5),
        "per_controller": per_ctrl,
    }


def _markdown(
    name: str,
    rows: Sequence[dict[str, Any]],
    comp: dict[str, Any],
    swept: Sequence[str],
    figs: Sequence[Path],
) -> str:
    lines = [f"# Campaign `{name}`", ""]
    lines.append(f"{len(rows)} runs; swept: {', '.join(swept) or '(none)'}.")
    lines.append("")
    lines.append("## The paper's comparisons, generalised")
    lines.append("")
    b = comp["pairs_both_completed"]
    lines.append(
        f"- funnel beats classical on RMS ‖e‖ in {_pct(comp['funnel_beats_classical_rms'], b)}"
        " of the scenarios both completed"
    )
    lines.append(
        f"- funnel beats classical on L2 of ‖e‖ in {_pct(comp['funnel_beats_classical_l2'], b)}"
    )
    lines.append(
        f"- of {comp['pairs']} paired scenarios, only funnel completed in {comp['only_funnel_completed']}, "
        f"only classical in {comp['only_classical_completed']}"
    )
    lines.append(
        f"- C5 (eᵀMe < η_max − η² at every step) held in "
        f"{_pct(comp['c5_held'], comp['funnel_runs'])} of the funnel runs"
    )
    lines.append("")
    lines.append(
        "| controller | runs | completed | diverged | error | C4 (requested thrust in band) "
        "| C4 after the transient | median RMS ‖e‖ | median max ‖e‖ |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for c, s in comp["per_controller"].items():
        lines.append(
            f"| {c} | {s['runs']} | {s['completed']} | {s['diverged']} | {s['error']} | "
            f"{_pct(s['c4_in_band'], s['completed'])} "
            f"| {_pct(s['c4_in_band_after_transient'], s['completed'])} "
            f"| {s['median_rms_e']:.4g} | {s['median_max_e']:.4g} |"
        )
    bad = [r for r in rows if r["status"] != "completed"]
    if bad:
        lines += [
            "",
            "## Runs that did not complete",
            "",
            "| controller | point | status | cause | t (s) | message |",
            "|---|---|---|---|---|---|",
        ]
        for r in bad[:40]:
            msg = (r["message"] or "").splitlines()[0][:120] if r["message"] else ""
            lines.append(
                f"| {r['controller']} | {r['point']} | {r['status']} | {r['cause']} "
                f"| {_num(r['stop_time']):.3g} | {msg} |"
            )
        if len(bad) > 40:
            lines.append(f"| … {len(bad) - 40} more in runs.parquet | | | | | |")
    if figs:
        lines += ["", "## Figures", ""] + [
            f"![{p.stem}](figures/{p.name})" for p in figs
        ]
    return "\n".join(lines) + "\n"


def _figures(
    rows: Sequence[dict[str, Any]], swept: Sequence[str], fig_dir: Path
) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir.mkdir(parents=True, exist_ok=True)
    out: list[Path] = []
    ctrls = sorted({r["controller"] for r in rows})
    for fld in swept:
        col = f"sc.{fld}"
        fig, axes = plt.subplots(2, 3, figsize=(13, 7), squeeze=False)
        for ax, (metric, label) in zip(axes.flat, METRICS, strict=True):
            for c in ctrls:
                rs = [
                    r
                    for r in rows
                    if r["controller"] == c and r["status"] == "completed"
                ]
                xs = np.array([_num(r[col]) for r in rs])
                ys = np.array([_num(r[metric]) for r in rs])
                if xs.size == 0:
                    continue
                levels = np.unique(xs)
                if levels.size > 8:  # continuous design: bins
                    edges = np.linspace(xs.min(), xs.max(), 7)
                    idx = np.clip(np.digitize(xs, edges) - 1, 0, 5)
                    centers = 0.5 * (edges[:-1] + edges[1:])
                    groups = [(centers[i], ys[idx == i]) for i in range(6)]
                else:
                    groups = [(lv, ys[xs == lv]) for lv in levels]
                gx = [g[0] for g in groups if np.isfinite(g[1]).any()]
                stats = [
                    np.nanpercentile(g[1], [25, 50, 75])
                    for g in groups
                    if np.isfinite(g[1]).any()
                ]
                if not gx:
                    continue
                q = np.array(stats)
                ax.plot(gx, q[:, 1], "-o", color=COLORS.get(c), label=c, ms=3)
                ax.fill_between(gx, q[:, 0], q[:, 2], color=COLORS.get(c), alpha=0.2)
            ax.set_xlabel(fld)
            ax.set_title(label, fontsize=9)
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        fig.suptitle(
            f"metrics vs {fld}: median and interquartile range of completed runs"
        )
        fig.tight_layout()
        p = fig_dir / f"metrics_vs_{fld}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        out.append(p)
    if swept:
        fx = swept[0]
        fy = swept[1] if len(swept) > 1 else None
        fig, axes = plt.subplots(
            1, len(ctrls), figsize=(4.5 * len(ctrls), 4), squeeze=False
        )
        for ax, c in zip(axes.flat, ctrls, strict=True):
            for status, (mk, color) in STATUS_MARK.items():
                rs = [r for r in rows if r["controller"] == c and r["status"] == status]
                if not rs:
                    continue
                px = [_num(r[f"sc.{fx}"]) for r in rs]
                py = [_num(r[f"sc.{fy}"]) for r in rs] if fy else [0.0] * len(rs)
                ax.scatter(
                    px, py, marker=mk, c=color, label=f"{status} ({len(rs)})", s=30
                )
            ax.set_title(c)
            ax.set_xlabel(fx)
            ax.set_ylabel(fy or "")
            ax.legend(fontsize=7)
            ax.grid(alpha=0.3)
        fig.suptitle("divergence map")
        fig.tight_layout()
        p = fig_dir / "divergence_map.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        out.append(p)
    return out


def write_summary(
    directory: Path,
    name: str,
    rows: Sequence[dict[str, Any]],
    swept: Sequence[str],
    figures: bool = True,
) -> tuple[Path, dict[str, Any]]:
    import json

    comp = comparisons(rows)
    figs = _figures(rows, swept, directory / "figures") if rows and figures else []
    md = directory / "summary.md"
    md.write_text(_markdown(name, rows, comp, swept, figs))
    (directory / "summary.json").write_text(
        json.dumps(comp, indent=2, default=str) + "\n"
    )
    return md, comp
