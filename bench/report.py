"""build/bench.json (schema and writer) and the printed table of figures, targets and verdicts."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.instructions import LATENCY_TICKS, latency_key
from bench.targets import Check, evaluate
from sim.run.master import LOOP_PARTS

SUMMARY_KEYS = ("median", "min", "max")
REQUIRED: Mapping[str, Sequence[str]] = {
    "core_step_ns": ("funnel", "classical"),
    "c_abi_step_ns": ("funnel", "classical"),
    "fmpy_step_us": (),
    "plant_step_us": (
        "nominal",
        "offnominal_4",
        "offnominal_10",
        "offnominal_20",
        "offnominal_40",
    ),
    "missions": (
        "nominal/funnel",
        "nominal/classical",
        "offnominal/funnel",
        "offnominal/classical",
    ),
}
MISSION_KEYS = (
    "wall_s",
    "rtf",
    "share_fmu",
    "share_plant",
    "share_logging",
    "share_master",
)


def _is_summary(x: object) -> bool:
    return isinstance(x, Mapping) and all(
        isinstance(x.get(k), int | float) for k in SUMMARY_KEYS
    )


def schema_problems(doc: Mapping[str, Any]) -> list[str]:
    """What build/bench.json lacks of the issue's required keys (empty when complete)."""
    problems: list[str] = []
    for key, subkeys in REQUIRED.items():
        if key not in doc:
            problems.append(f"missing {key}")
            continue
        value = doc[key]
        if not subkeys:
            if not _is_summary(value):
                problems.append(f"{key} is not {{median, min, max}}")
            continue
        for sub in subkeys:
            item = value.get(sub) if isinstance(value, Mapping) else None
            if item is None:
                problems.append(f"missing {key}.{sub}")
            elif key == "missions":
                for mk in MISSION_KEYS:
                    v = item.get(mk)
                    ok = (
                        _is_summary(v)
                        if mk in ("wall_s", "rtf")
                        else isinstance(v, float | int)
                    )
                    if not ok:
                        problems.append(f"missions.{sub}.{mk} missing or malformed")
            elif not _is_summary(item):
                problems.append(f"{key}.{sub} is not {{median, min, max}}")
    return problems


@dataclass(frozen=True)
class Row:
    figure: str
    unit: str
    median: float | None
    low: float | None
    high: float | None
    check: Check | None = None


def _summary_row(
    figure: str, unit: str, s: Mapping[str, float] | None, check: Check | None = None
) -> Row:
    if s is None:
        return Row(figure, unit, None, None, None, check)
    return Row(figure, unit, s["median"], s["min"], s["max"], check)


def rows(doc: Mapping[str, Any], checks: Sequence[Check]) -> list[Row]:
    by_name = {c.name: c for c in checks}
    out: list[Row] = []
    for kind in ("funnel", "classical"):
        out.append(
            _summary_row(
                f"core step {kind}", "ns", (doc.get("core_step_ns") or {}).get(kind)
            )
        )
    for kind in ("funnel", "classical"):
        out.append(
            _summary_row(
                f"C-ABI step {kind}",
                "ns",
                (doc.get("c_abi_step_ns") or {}).get(kind),
                by_name.get(f"C-ABI step ({kind})"),
            )
        )
    for kind in ("funnel", "classical"):
        s = (doc.get("c_abi_step_ns_thrusts_only") or {}).get(kind)
        if s is not None:
            out.append(
                _summary_row(f"C-ABI step {kind}, 8 thrusts read (info)", "ns", s)
            )
    for kind, r in (doc.get("c_abi_over_core") or {}).items():
        out.append(Row(f"C-ABI ÷ core step {kind} (medians)", "×", r, r, r))
    for kind, r in (doc.get("c_abi_over_core_instructions") or {}).items():
        out.append(Row(f"C-ABI ÷ core step {kind} (callgrind)", "×", r, r, r))
    # The FMU must compute what the core computes, or its timing means nothing: 0 is expected.
    diffs = (doc.get("c_abi_detail") or {}).get("max_thrust_diff_vs_core_N") or {}
    for kind in ("funnel", "classical"):
        if kind in diffs:
            d = float(diffs[kind])
            out.append(Row(f"C-ABI thrust vs core max |Δ| {kind}", "N", d, d, d))
    counts = doc.get("instructions_per_tick") or {}
    instruction_checks = {
        (key, kind): by_name.get(f"{label} ({kind})")
        for key, label in (
            ("c_abi_tick", "instructions/tick C-ABI"),
            ("fmi2GetReal", "instructions fmi2GetReal (all Reals)"),
        )
        for kind in ("funnel", "classical")
    }
    for kind in ("funnel", "classical"):
        c = counts.get(kind)
        if isinstance(c, dict):
            for key, label in (
                ("core_step", "core"),
                ("c_abi_tick", "C-ABI"),
                ("fmi2GetReal", "fmi2GetReal"),
            ):
                n = float(c[key])
                out.append(
                    Row(
                        f"instructions/tick {label} {kind} (callgrind)",
                        "instr",
                        n,
                        n,
                        n,
                        instruction_checks.get((key, kind)),
                    )
                )
    # Latency compensation's cost (no target of its own: the ≤ 12 000 is for the paper's controller).
    for ticks in LATENCY_TICKS:
        c = counts.get(latency_key(ticks))
        if isinstance(c, dict):
            for key, label in (("core_step", "core"), ("c_abi_tick", "C-ABI")):
                n = float(c[key])
                out.append(
                    Row(
                        f"instructions/tick {label} {latency_key(ticks)} (callgrind)",
                        "instr",
                        n,
                        n,
                        n,
                    )
                )
    out.append(
        _summary_row("fmpy step (master's ctypes path)", "µs", doc.get("fmpy_step_us"))
    )
    out.append(
        _summary_row("fmpy step (list API)", "µs", doc.get("fmpy_step_us_list_api"))
    )
    plant = doc.get("plant_step_us") or {}
    for name in REQUIRED["plant_step_us"]:
        out.append(_summary_row(f"plant step {name}", "µs", plant.get(name)))
    loops = doc.get("plant_loop") or {}
    other_plant = doc.get(f"plant_step_us_{loops.get('other')}_loop") or {}
    for name in REQUIRED["plant_step_us"]:
        if name in other_plant:
            out.append(
                _summary_row(
                    f"plant step {name} (--plant-loop {loops['other']})",
                    "µs",
                    other_plant[name],
                )
            )
    for c in checks:
        if c.name.startswith("plant cost vs rope elements"):
            out.append(
                Row(
                    c.name.replace("plant cost", "plant growth"),
                    "",
                    None,
                    None,
                    None,
                    c,
                )
            )
    missions = doc.get("missions") or {}
    for run_id in REQUIRED["missions"]:
        m = missions.get(run_id) or {}
        out.append(_summary_row(f"{run_id} wall", "s", m.get("wall_s")))
        out.append(
            _summary_row(
                f"{run_id} RTF",
                "×",
                m.get("rtf"),
                by_name.get(f"RTF {run_id} (1 core)"),
            )
        )
        if "rtf_cpu" in m:
            out.append(
                _summary_row(f"{run_id} RTF on CPU time (info)", "×", m["rtf_cpu"])
            )
        shares = m.get("shares") or {}
        for part in LOOP_PARTS:
            s = shares.get(part)
            pct = None if s is None else {k: 100 * s[k] for k in SUMMARY_KEYS}
            check = {
                "fmu": by_name.get(f"FMU+fmpy share {run_id}"),
                "logging": by_name.get(f"logging share {run_id}"),
            }.get(part)
            out.append(_summary_row(f"{run_id} share {part}", "%", pct, check))
        if m.get("diverged"):
            out.append(
                Row(f"{run_id} DIVERGED ×{len(m['diverged'])}", "", None, None, None)
            )
    replay = doc.get("plant_replay") or {}
    if "wall_s" in replay:
        run_id = replay["run_id"]
        out.append(
            _summary_row(
                f"{run_id} bare plant replay wall ({replay['plant_loop']} loop)",
                "s",
                replay["wall_s"],
            )
        )
        out.append(_summary_row(f"{run_id} bare plant replay RTF", "×", replay["rtf"]))
        out.append(
            _summary_row(
                f"{run_id} mission ÷ bare plant",
                "×",
                replay["mission_over_bare_plant"],
                by_name.get(f"mission ÷ bare plant ({run_id})"),
            )
        )
        out.append(
            _summary_row(
                f"{run_id} mission ÷ bare plant on CPU time (info)",
                "×",
                replay["mission_over_bare_plant_cpu"],
            )
        )
    tuner = doc.get("tune") or {}
    for key, label in (("one_worker", "1 worker"), ("two_workers", "2 workers")):
        rate = (tuner.get(key) or {}).get("runs_per_minute")
        if rate is not None:
            out.append(Row(f"tuner throughput, {label}", "runs/min", rate, rate, rate))
    if "speedup" in tuner:
        r = tuner["speedup"]
        out.append(Row("tuner speed-up 2 ÷ 1 workers", "×", r, r, r))
    return out


def _num(x: float | None) -> str:
    if x is None:
        return "—"
    return f"{x:.4g}" if abs(x) < 1e4 else f"{x:.0f}"


def table(doc: Mapping[str, Any], checks: Sequence[Check]) -> str:
    """Plain-text table: figure, median [min, max], and where a target applies the target and PASS/MISS."""
    header = ("figure", "unit", "median", "min", "max", "target", "verdict")
    body = [
        (
            r.figure,
            r.unit,
            _num(r.median),
            _num(r.low),
            _num(r.high),
            "" if r.check is None else r.check.target,
            "" if r.check is None else f"{r.check.verdict} ({r.check.figure})",
        )
        for r in rows(doc, checks)
    ]
    widths = [
        max(len(str(line[i])) for line in [header, *body]) for i in range(len(header))
    ]
    fmt = "  ".join(
        f"{{:{'<' if i in (0, 1, 5, 6) else '>'}{w}}}" for i, w in enumerate(widths)
    )
    lines = [fmt.format(*header), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*line) for line in body]
    return "\n".join(line.rstrip() for line in lines)


def finish(doc: dict[str, Any], out: Path) -> tuple[str, list[Check]]:
    """Adds the checks to ``doc``, writes it to ``out`` and returns the table and the checks."""
    checks = evaluate(doc)
    doc["targets"] = [c.as_dict() for c in checks]
    doc["schema_problems"] = schema_problems(doc)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2, ensure_ascii=False) + "\n")
    tmp.replace(out)
    text = table(doc, checks)
    out.with_suffix(".txt").write_text(text + "\n")
    return text, checks
