"""The issue's speed targets, checked against the figures of one benchmark run. A target is never relaxed here:
a figure that misses it is reported as MISS."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from bench.stats import log_log_slope

C_ABI_STEP_NS_MAX = 1500.0
OFFNOMINAL_RTF_MIN = 20.0
FMU_SHARE_MAX = 0.25
C_ABI_INSTRUCTIONS_MAX = 12_000.0
GET_REAL_INSTRUCTIONS_MAX = 1_000.0
LOGGING_SHARE_MAX = 0.05
MISSION_OVER_BARE_PLANT_MAX = 1.25
PLANT_SLOPE_MAX = 1.1
"""Linear growth is slope 1; the 0.1 is for timing noise (about ±5 % per median over a doubling of elements)."""


@dataclass(frozen=True)
class Check:
    name: str
    figure: str
    target: str
    passed: bool | None
    """None: the figure could not be measured (not run, or the run diverged), which is not a pass."""

    @property
    def verdict(self) -> str:
        return {True: "PASS", False: "MISS", None: "N/A"}[self.passed]

    def as_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "figure": self.figure,
            "target": self.target,
            "pass": self.passed,
            "verdict": self.verdict,
        }


def plant_scaling(plant: Mapping[str, Mapping[str, float]]) -> dict[str, Any] | None:
    """Growth of the median plant step with rope elements, as log-log slopes (1 = linear).

    The check uses the steepest segment between consecutive sizes: a fixed overhead flattens a whole-range fit,
    so only the local slopes show where growth turns superlinear.
    """
    sizes = sorted(int(k.split("_")[1]) for k in plant if k.startswith("offnominal_"))
    if len(sizes) < 2:
        return None
    cost = [plant[f"offnominal_{n}"]["median"] for n in sizes]
    segments = {
        f"{a}->{b}": log_log_slope([a, b], [ca, cb])
        for a, b, ca, cb in zip(sizes, sizes[1:], cost, cost[1:], strict=False)
    }
    steepest = max(segments, key=segments.__getitem__)
    return {
        "elements": sizes,
        "segment_slopes": segments,
        "max_slope": segments[steepest],
        "max_slope_segment": steepest,
        "fit_slope": log_log_slope(sizes, cost),
        "ratio_last_first": cost[-1] / cost[0],
        "elements_ratio_last_first": sizes[-1] / sizes[0],
    }


def evaluate(doc: Mapping[str, Any]) -> list[Check]:
    checks: list[Check] = []
    c_abi = doc.get("c_abi_step_ns") or {}
    for kind in ("funnel", "classical"):
        s = c_abi.get(kind)
        checks.append(
            Check(
                f"C-ABI step ({kind})",
                "—" if s is None else f"{s['median']:.0f} ns",
                f"≤ {C_ABI_STEP_NS_MAX:.0f} ns",
                None if s is None else s["median"] <= C_ABI_STEP_NS_MAX,
            )
        )
    missions = doc.get("missions") or {}
    for run_id in ("offnominal/funnel", "offnominal/classical"):
        m = missions.get(run_id) or {}
        rtf = m.get("rtf")
        checks.append(
            Check(
                f"RTF {run_id} (1 core)",
                "—" if rtf is None else f"{rtf['median']:.2f}",
                f"≥ {OFFNOMINAL_RTF_MIN:g}",
                None if rtf is None else rtf["median"] >= OFFNOMINAL_RTF_MIN,
            )
        )
    for run_id in (
        "nominal/funnel",
        "nominal/classical",
        "offnominal/funnel",
        "offnominal/classical",
    ):
        m = missions.get(run_id) or {}
        share = m.get("share_fmu")
        ok = (
            None
            if share is None or not math.isfinite(share)
            else share <= FMU_SHARE_MAX
        )
        checks.append(
            Check(
                f"FMU+fmpy share {run_id}",
                "—" if share is None else f"{100 * share:.1f} %",
                f"≤ {100 * FMU_SHARE_MAX:.0f} %",
                ok,
            )
        )
    for run_id in (
        "nominal/funnel",
        "nominal/classical",
        "offnominal/funnel",
        "offnominal/classical",
    ):
        share = (missions.get(run_id) or {}).get("share_logging")
        if share is not None and math.isfinite(share):
            checks.append(
                Check(
                    f"logging share {run_id}",
                    f"{100 * share:.1f} %",
                    f"≤ {100 * LOGGING_SHARE_MAX:.0f} %",
                    share <= LOGGING_SHARE_MAX,
                )
            )
    counts = doc.get("instructions_per_tick") or {}
    for kind in ("funnel", "classical"):
        c = counts.get(kind)
        if not isinstance(c, Mapping):
            continue  # callgrind not installed: no figure, no check
        for key, label, limit in (
            ("c_abi_tick", "instructions/tick C-ABI", C_ABI_INSTRUCTIONS_MAX),
            (
                "fmi2GetReal",
                "instructions fmi2GetReal (all Reals)",
                GET_REAL_INSTRUCTIONS_MAX,
            ),
        ):
            n = float(c[key])
            checks.append(
                Check(f"{label} ({kind})", f"{n:.0f}", f"≤ {limit:.0f}", n <= limit)
            )
    ratio = doc.get("mission_over_bare_plant")
    if ratio is not None or "plant_replay" in doc:
        checks.append(
            Check(
                "mission ÷ bare plant (offnominal/funnel)",
                "—" if ratio is None else f"{ratio:.3f}",
                f"≤ {MISSION_OVER_BARE_PLANT_MAX:g}",
                None if ratio is None else ratio <= MISSION_OVER_BARE_PLANT_MAX,
            )
        )
    loops = doc.get("plant_loop") or {}
    for key, label in (
        (
            "plant_scaling",
            f"plant cost vs rope elements ({loops.get('default', 'default')} loop)",
        ),
        (
            "plant_scaling_other_loop",
            f"plant cost vs rope elements ({loops.get('other', 'other')} loop)",
        ),
    ):
        scaling = doc.get(key)
        if scaling is None and key == "plant_scaling_other_loop":
            continue
        checks.append(
            Check(
                label,
                "—"
                if scaling is None
                else f"max slope {scaling['max_slope']:.2f} ({scaling['max_slope_segment']})",
                f"every segment's log-log slope ≤ {PLANT_SLOPE_MAX:g} (linear = 1)",
                None if scaling is None else scaling["max_slope"] <= PLANT_SLOPE_MAX,
            )
        )
    return checks
