"""summary.md, summary.json and figures of a campaign, from its stored rows only (so ``sweep`` can be re-run to
refresh them, and a partial campaign summarises what it has).

The paper's comparisons, generalised over the scenarios: for every scenario flown by both controllers, does funnel
beat classical on RMS ‖e‖ (C1/C2's metric) and on L2; over the funnel runs, did C5 (eᵀMe < η_max − η² at every
step) hold; per controller, did the requested thrust stay in the band (C4) and how often did the run diverge.
Plant failures (the exudyn plant could not go on, sim/campaign/worker.py) are counted apart: they are not the
controller's, and a scenario with one is in no comparison.

A campaign that varies the loop's latency (:data:`LATENCY_FIELDS`) also gets its delay margin (:func:`latency_margins`):
per controller, condition and compensation, the largest true latency up to which every run still flies the mission,
and every run whose declared latency is not the true one beside the runs that declared it right and not at all.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sim.report.html_page import markdown_page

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
    "plant_failure": ("^", "tab:orange"),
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
            "plant_failure": sum(r["status"] == "plant_failure" for r in rs),
            "plant_retries": sum(int(r.get("plant_retries") or 0) for r in rs),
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
        "plant_failures": sum(r["status"] == "plant_failure" for r in rows),
        "per_controller": per_ctrl,
    }


LATENCY_FIELDS = (
    "delay_steps",
    "actuator_delay_steps",
    "actuator_latency",
    "declared_latency",
)
"""The scenario fields that make up a run's true latency (the first three) and the latency declared to the FMU."""
RMS_FACTOR = 2.0
"""A latency still "flies" only with RMS ‖e‖ ≤ this × the same controller's and condition's zero-latency run."""
_CONDITION_SKIP = frozenset({*(f"sc.{f}" for f in LATENCY_FIELDS), "sc.seed"})
_TIME_TOL = 1e-9


def true_latency(r: dict[str, Any]) -> float:
    """s from the measured instant to the thrust acting: measurement and actuator delay (a null column is 0)."""
    step = _num(r.get("sc.step"))
    ticks = (r.get("sc.delay_steps") or 0) + (r.get("sc.actuator_delay_steps") or 0)
    return float(ticks * step + (r.get("sc.actuator_latency") or 0.0))


def declared_latency(r: dict[str, Any]) -> float:
    return float(r.get("sc.declared_latency") or 0.0)


def _condition(r: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    """What a run flew besides its latency: every scenario column but the latency fields and the seed."""
    return tuple(
        sorted((k, r[k]) for k in r if k.startswith("sc.") and k not in _CONDITION_SKIP)
    )


def _condition_labels(keys: Sequence[tuple[tuple[str, Any], ...]]) -> dict[Any, str]:
    """Each condition named by the scenario fields that differ between the conditions (``ball_mass 0.53`` …), those
    at 0 left out unless all of them are (``ball_mass 0``: the X8 alone; not a list of every noise field at 0)."""
    varying = [
        k
        for k in dict.fromkeys(k for key in keys for k, _ in key)
        if len({dict(o).get(k) for o in keys}) > 1
    ]

    def text(k: str, v: Any) -> str:
        return f"{k[3:]} {v:g}" if isinstance(v, float | int) else f"{k[3:]} {v}"

    out = {}
    for key in keys:
        d = dict(key)
        shown = [k for k in varying if d.get(k)] or varying[:1]
        out[key] = ", ".join(text(k, d.get(k)) for k in shown) or "as in [base]"
    return out


def true_rms(r: dict[str, Any]) -> float:
    """RMS ‖e‖ of the vehicle's true state (``rms_true_e``, :func:`sim.report.metrics.true_error`), which a latency
    verdict is made on: the controller's own ``rms_e`` is of the state it was given or predicted. Rows stored before
    that column existed fall back to ``rms_e``."""
    v = _num(r.get("rms_true_e"))
    return v if math.isfinite(v) else _num(r["rms_e"])


def _c5_held(r: dict[str, Any]) -> bool:
    return bool(r["c5_violations"] == 0 and _num(r["c5_margin_min"]) > 0)


def _verdict(r: dict[str, Any], reference: dict[str, Any] | None) -> tuple[bool, str]:
    """Does this run still fly the mission (completed; C5 held for the funnel; RMS ‖e‖ ≤ RMS_FACTOR × the
    zero-latency run's), and if not, why."""
    if r["status"] != "completed":
        return False, f"{r['status']} {_num(r['stop_time']):.3g} s ({r['cause']})"
    if r["controller"] == "funnel" and not _c5_held(r):
        return False, "C5 violated"
    if reference is None or reference["status"] != "completed":
        return False, "no completed zero-latency run to compare with"
    ratio = true_rms(r) / true_rms(reference)
    if not ratio <= RMS_FACTOR:
        return False, f"RMS ‖e‖ {ratio:.2f}× the zero-latency run's"
    return True, ""


def delay_kind(r: dict[str, Any]) -> str:
    """Where the run's latency sits: ``measurement``, ``actuator``, ``measurement + actuator`` or ``none``."""
    meas = bool(r.get("sc.delay_steps"))
    act = bool(r.get("sc.actuator_delay_steps") or r.get("sc.actuator_latency"))
    return {
        (False, False): "none",
        (True, False): "measurement",
        (False, True): "actuator",
    }.get((meas, act), "measurement + actuator")


def latency_margins(rows: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    """The delay margin of each controller, condition and delay kind (:func:`delay_kind`), uncompensated (declared
    0) and compensated (declared = true latency), and every run that declared a wrong latency; None when the
    campaign varies no latency.

    The margin is the largest flown true latency up to which *every* flown latency flies (:func:`_verdict`): a run
    that flies again beyond the first failure does not extend it (it is listed, ``flies_beyond``). A plant failure
    is a latency not flown (it stays in the series, with its cause), not the controller's failure."""
    rows = [r for r in rows if r["status"] != "error"]
    if not any(true_latency(r) > 0 or declared_latency(r) > 0 for r in rows):
        return None
    conditions = sorted({_condition(r) for r in rows}, key=repr)
    label = _condition_labels(conditions)
    reference: dict[tuple[str, Any], dict[str, Any]] = {}
    by_key: dict[tuple[Any, ...], dict[str, Any]] = {}
    for r in rows:
        key = (r["controller"], _condition(r))
        if true_latency(r) == 0.0 and declared_latency(r) == 0.0:
            reference[key] = r
        by_key[
            (
                *key,
                delay_kind(r),
                round(true_latency(r), 9),
                round(declared_latency(r), 9),
            )
        ] = r
    margins: list[dict[str, Any]] = []
    kinds = sorted({delay_kind(r) for r in rows} - {"none"})
    for ctrl in sorted({r["controller"] for r in rows}):
        for cond in conditions:
            ref = reference.get((ctrl, cond))
            for kind in kinds:
                for mode in ("uncompensated", "compensated"):
                    series = sorted(
                        (
                            r
                            for r in rows
                            if r["controller"] == ctrl
                            and _condition(r) == cond
                            and delay_kind(r) in (kind, "none")
                            and (
                                declared_latency(r) == 0.0
                                if mode == "uncompensated"
                                else abs(declared_latency(r) - true_latency(r))
                                < _TIME_TOL
                            )
                        ),
                        key=true_latency,
                    )
                    if not any(true_latency(r) > 0 for r in series):
                        continue
                    margins.append(_margin(ctrl, label[cond], kind, mode, series, ref))
    wrong: list[dict[str, Any]] = []
    for r in rows:
        tau, dec = true_latency(r), declared_latency(r)
        if dec == 0.0 or abs(dec - tau) < _TIME_TOL:
            continue
        near = (r["controller"], _condition(r), delay_kind(r), round(tau, 9))
        ref = reference.get((r["controller"], _condition(r)))
        ok, why = _verdict(r, ref)
        wrong.append(
            {
                "controller": r["controller"],
                "condition": label[_condition(r)],
                "delay": delay_kind(r),
                "declared": dec,
                "true": tau,
                "flies": ok,
                "why": why,
                **_latency_run(r, ref),
                "declared_right": _run_rms(by_key.get((*near, round(tau, 9)))),
                "declared_none": _run_rms(by_key.get((*near, 0.0))),
            }
        )
    wrong.sort(
        key=lambda w: (
            w["controller"],
            w["condition"],
            w["delay"],
            w["true"],
            w["declared"],
        )
    )
    return {"rms_factor": RMS_FACTOR, "margins": margins, "declared_wrong": wrong}


def _latency_run(r: dict[str, Any], ref: dict[str, Any] | None) -> dict[str, Any]:
    """What the latency tables show of one run: how it ended and its errors, RMS against the zero-latency run's."""
    return {
        "status": r["status"],
        "rms_e": true_rms(r),
        "rms_controller_e": _num(r["rms_e"]),
        "rms_mission_e": _num(r.get("rms_mission_e")),
        "rms_ratio": true_rms(r) / true_rms(ref) if ref else math.nan,
        "c5_held": _c5_held(r) if r["status"] == "completed" else False,
    }


def _margin(
    ctrl: str,
    condition: str,
    kind: str,
    mode: str,
    series: Sequence[dict[str, Any]],
    ref: dict[str, Any] | None,
) -> dict[str, Any]:
    margin: float | None = None
    first_fail: dict[str, Any] | None = None
    beyond: list[float] = []
    points = []
    for r in series:
        ok, why = _verdict(r, ref)
        tau = true_latency(r)
        if r["status"] == "plant_failure":
            pass  # the plant, not the controller, could not go on: a latency not flown neither ends nor extends it
        elif first_fail is None and ok:
            margin = tau
        elif first_fail is None:
            first_fail = {"latency": tau, "why": why}
        elif ok:
            beyond.append(tau)
        points.append(
            {
                "latency": tau,
                **_latency_run(r, ref),
                "flies": ok,
                "why": why,
            }
        )
    return {
        "controller": ctrl,
        "condition": condition,
        "delay": kind,
        "mode": mode,
        "step": _num(series[0]["sc.step"]),
        "margin": margin,
        "largest_flown": true_latency(series[-1]),
        "first_failure": first_fail,
        "flies_beyond": beyond,
        "zero_latency_rms_e": true_rms(ref) if ref else math.nan,
        "series": points,
    }


def _run_rms(r: dict[str, Any] | None) -> str:
    """A neighbour run for the wrong-declaration table: its RMS ‖e‖, or how it ended."""
    if r is None:
        return "not flown"
    if r["status"] != "completed":
        return f"{r['status']} {_num(r['stop_time']):.3g} s"
    return f"{true_rms(r):.4g}"


def _ms(t: float | None) -> str:
    return "—" if t is None else f"{1e3 * t:.0f}"


def _margin_text(m: dict[str, Any]) -> str:
    """The margin in ms; with the grid's end or its next point when the grid says no more (coarser than 1 ms)."""
    margin = _ms(m["margin"])
    if m["first_failure"] is None:
        return f"≥ {margin} (all flown)"
    lost = m["first_failure"]["latency"]
    if m["margin"] is not None and lost - m["margin"] > 1e-3 + _TIME_TOL:
        return f"≥ {margin}, < {_ms(lost)}"
    return margin


def _at_ticks(m: dict[str, Any], n: int) -> str:
    """RMS ‖e‖ over the zero-latency run's at a latency of n communication steps, or how that run ended."""
    for p in m["series"]:
        if abs(p["latency"] - n * m["step"]) < _TIME_TOL:
            if p["status"] != "completed" or p["why"] == "C5 violated":
                return str(p["why"])
            return f"{p['rms_ratio']:.2f}"
    return "—"


def _latency_markdown(lat: dict[str, Any]) -> list[str]:
    lines = [
        "",
        "## Latency: the delay margin",
        "",
        f"The largest true latency (measurement + actuator delay, ms) up to which every run flew the whole mission: "
        f"completed, C5 held (funnel), RMS ‖e‖ ≤ {lat['rms_factor']:g}× the zero-latency run's. Uncompensated: "
        "`declared_latency` = 0; compensated: the FMU's `latency` = the true latency. ‖e‖ here is the vehicle's "
        "true error (`rms_true_e`: its state when the tick's thrust starts to act against the reference the tick "
        "tracked), not the controller's `error.norm` of the state it was given or predicted.",
        "",
        "| controller | condition | delay | compensation | margin (ms) | first failure (ms): why "
        "| flies again at (ms) | zero-latency RMS ‖e‖ | RMS ‖e‖ × at 1 tick | at 2 ticks |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for m in lat["margins"]:
        margin = _margin_text(m)
        fail = "—"
        if m["first_failure"] is not None:
            fail = f"{_ms(m['first_failure']['latency'])}: {m['first_failure']['why']}"
        beyond = ", ".join(_ms(t) for t in m["flies_beyond"]) or "—"
        lines.append(
            f"| {m['controller']} | {m['condition']} | {m['delay']} | {m['mode']} | {margin} | {fail} | {beyond} "
            f"| {m['zero_latency_rms_e']:.4g} | {_at_ticks(m, 1)} | {_at_ticks(m, 2)} |"
        )
    if lat["declared_wrong"]:
        lines += [
            "",
            "## Declared ≠ true latency: what a wrong `latency` does",
            "",
            "Each run that declared a latency other than the true one, beside the same condition declared right "
            "and not declared at all (RMS ‖e‖, or how the run ended).",
            "",
            "| controller | condition | delay | declared (ms) | true (ms) | flies | RMS ‖e‖ | × zero-latency | C5 "
            "| declared right | not declared |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for w in lat["declared_wrong"]:
            flies = "yes" if w["flies"] else f"no: {w['why']}"
            c5 = "—" if w["controller"] != "funnel" or w["status"] != "completed" else (
                "held" if w["c5_held"] else "violated")  # fmt: skip
            lines.append(
                f"| {w['controller']} | {w['condition']} | {w['delay']} | {_ms(w['declared'])} | {_ms(w['true'])} "
                f"| {flies} | {w['rms_e']:.4g} | {w['rms_ratio']:.2f} | {c5} | {w['declared_right']} "
                f"| {w['declared_none']} |"
            )
    return lines


def _latency_figure(lat: dict[str, Any], fig_dir: Path) -> Path | None:
    """RMS ‖e‖ over its zero-latency value against the true latency: one panel per condition (rows) and delay
    kind (columns), a line per controller and compensation; a run lost without completing is an × in a band above
    the plot (one row per controller), one that completed but no longer flies an × on its line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conditions = list(dict.fromkeys(m["condition"] for m in lat["margins"]))
    kinds = list(dict.fromkeys(m["delay"] for m in lat["margins"]))
    if not conditions:
        return None
    fig_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(len(conditions), len(kinds), figsize=(6.5 * len(kinds), 4.2 * len(conditions)),
                             squeeze=False)  # fmt: skip
    band = {c: RMS_FACTOR * 4.0 * 1.5**i for i, c in enumerate(COLORS)}
    top = max(band.values()) * 1.5
    for (r, cond), (c, kind) in itertools.product(
        enumerate(conditions), enumerate(kinds)
    ):
        ax = axes[r, c]
        if not any(
            (m["condition"], m["delay"]) == (cond, kind) for m in lat["margins"]
        ):
            ax.set_axis_off()  # this delay kind was not flown in this condition
            continue
        for m in lat["margins"]:
            if (m["condition"], m["delay"]) != (cond, kind):
                continue
            xs = np.array([1e3 * p["latency"] for p in m["series"]])
            ys = np.array(
                [
                    p["rms_ratio"] if p["status"] == "completed" else np.nan
                    for p in m["series"]
                ]
            )
            color = COLORS.get(m["controller"])
            margin = f"{_margin_text(m)} ms"
            ax.plot(xs, np.minimum(ys, top), "-" if m["mode"] == "uncompensated" else "--", marker="o", ms=3,
                    color=color, label=f"{m['controller']}, {m['mode']}: margin {margin}")  # fmt: skip
            lost = [
                (x, y)
                for x, y, p in zip(xs, ys, m["series"], strict=True)
                if not p["flies"]
            ]
            ax.scatter([x for x, _ in lost], [min(y, top) if np.isfinite(y) else band.get(m["controller"], top)
                       for _, y in lost], marker="x", color=color, s=30)  # fmt: skip
        ax.axhline(RMS_FACTOR, color="black", lw=0.8, ls=":")
        ax.set_yscale("log")
        ax.set_ylim(0.8, top * 1.2)
        ax.set_xlabel(f"true latency (ms), {kind} delay")
        ax.set_ylabel("RMS ‖e‖ / zero-latency RMS ‖e‖")
        ax.set_title(cond, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(
        f"delay margin: × = the run no longer flies (on the line: C5 violated or RMS above {RMS_FACTOR:g}×, "
        "dotted; in the top band: lost before the end)",
        fontsize=10,
    )
    fig.tight_layout()
    path = fig_dir / "latency_margin.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
        "| controller | runs | completed | diverged | plant failure | error | C4 (requested thrust in band) "
        "| C4 after the transient | median RMS ‖e‖ | median max ‖e‖ |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    for c, s in comp["per_controller"].items():
        lines.append(
            f"| {c} | {s['runs']} | {s['completed']} | {s['diverged']} | {s['plant_failure']} | {s['error']} | "
            f"{_pct(s['c4_in_band'], s['completed'])} "
            f"| {_pct(s['c4_in_band_after_transient'], s['completed'])} "
            f"| {s['median_rms_e']:.4g} | {s['median_max_e']:.4g} |"
        )
    retries = sum(s["plant_retries"] for s in comp["per_controller"].values())
    lines += [
        "",
        f"Plant failures (the exudyn plant could not go on; not the controller's): {comp['plant_failures']}. "
        f"Failed plant steps rescued by a restart or a looser tolerance: {retries}.",
    ]
    if comp.get("latency"):
        lines += _latency_markdown(comp["latency"])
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
    lat = latency_margins(rows)
    if lat is not None:
        comp["latency"] = lat
        fig = _latency_figure(lat, directory / "figures") if figures else None
        if fig is not None:
            figs.insert(0, fig)
    md = directory / "summary.md"
    md.write_text(_markdown(name, rows, comp, swept, figs))
    markdown_page(md)  # report.html: the same, self-contained (figures embedded)
    (directory / "summary.json").write_text(
        json.dumps(comp, indent=2, default=str) + "\n"
    )
    return md, comp
