"""What the tuner minimises: one value per objective over a candidate's runs, and the constraints it must meet.

```toml
objectives = [
  { metric = "rms_e", aggregate = "cvar", alpha = 0.25 },   # mean of the worst 25 % of the scenarios
  { metric = "max_e", aggregate = "worst" },                 # the largest over the set
  "rms_user_e",                                              # a bare name: the mean
]                                                            # also { aggregate = "quantile", q = 0.9 }
divergence_penalty = 10.0        # a diverged run's value: penalty × (1 + the fraction of the horizon lost)
[constraints]
completion = 1.0                 # ≥ this fraction of the tuning runs fly the whole horizon
c5 = 1.0                         # ≥ this fraction keep C5 (eᵀMe < η_max − η² at every step; funnel only)
penalty = 100.0                  # cma: added per unit of violation (NSGA-II ranks by violation instead)
```

**Aggregation.** A mean rewards gains that are good on average and fragile at the edge, the opposite of a robust
controller; ``worst``, ``cvar`` (CVaR_α: the mean of the ⌈α n⌉ largest values) and ``quantile`` (numpy's linear
interpolation at q) score the edge instead.

**Lost horizon.** A run that diverged has no honest metric (its log stops where the ball hit the floor), so it
scores ``divergence_penalty × (1 + lost)``, lost = 1 − t_stop / duration: never below the flat penalty (a
diverged run cannot beat a completed one whose metric is below the penalty), and the earlier the failure the
worse, so flying 90 % of the mission ranks above failing at take-off and the optimiser has a slope to descend.

**Constraints** are fractions over the tuning runs, as g = required − achieved (≤ 0 met), the form NSGA-II's
constraint domination takes (pymoo: a feasible candidate beats every infeasible one, infeasible ones by their
total violation). CMA-ES has no constraints: it minimises f + ``penalty`` × Σ max(g, 0). A candidate
the FMU refuses violates every constraint fully (g = 1) and scores ``infeasible_penalty``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.campaign.spec import SpecError, unknown_keys
from sim.campaign.summary import c5_held

METRICS = (
    "rms_e",
    "max_e",
    "l2_e",
    "rms_user_e",
    "saturated_fraction",
    "max_rope_tension",
)
AGGREGATES = ("mean", "worst", "cvar", "quantile")
CONSTRAINTS = ("completion", "c5")


@dataclass(frozen=True)
class Objective:
    metric: str
    aggregate: str = "mean"
    level: float | None = None
    """α of ``cvar``, q of ``quantile``."""

    @property
    def label(self) -> str:
        """Its column in history.parquet: the bare metric for a mean (as before aggregates existed)."""
        if self.aggregate == "mean":
            return self.metric
        if self.aggregate == "worst":
            return f"{self.metric}.worst"
        assert self.level is not None
        tag = "cvar" if self.aggregate == "cvar" else "q"
        return f"{self.metric}.{tag}{100 * self.level:g}"

    def reduce(self, values: Sequence[float]) -> float:
        v = np.sort(np.asarray(values, dtype=float))
        if self.aggregate == "mean":
            return float(np.mean(v))
        if self.aggregate == "worst":
            return float(v[-1])
        assert self.level is not None
        if self.aggregate == "cvar":
            return float(np.mean(v[-max(1, math.ceil(self.level * v.size)) :]))
        return float(np.quantile(v, self.level))


def parse_objectives(where: str, value: Any) -> list[Objective]:
    if not isinstance(value, list) or not value:
        raise SpecError(
            f"{where} = {value!r}: allowed a non-empty list of metric names or "
            "{ metric = …, aggregate = … } tables"
        )
    out = []
    for i, item in enumerate(value):
        w = f"{where}[{i}]"
        spec = {"metric": item} if isinstance(item, str) else item
        if not isinstance(spec, dict):
            raise SpecError(f"{w} = {item!r}: allowed a metric name or a table")
        unknown_keys(w, spec, {"metric", "aggregate", "alpha", "q"})
        metric = spec.get("metric")
        if metric not in METRICS:
            raise SpecError(f"{w}.metric = {metric!r}: allowed {', '.join(METRICS)}")
        agg = spec.get("aggregate", "mean")
        if agg not in AGGREGATES:
            raise SpecError(f"{w}.aggregate = {agg!r}: allowed {', '.join(AGGREGATES)}")
        key = {"cvar": "alpha", "quantile": "q"}.get(agg)
        for k in ("alpha", "q"):
            if k in spec and k != key:
                raise SpecError(
                    f"{w}.{k}: applies to aggregate = "
                    f"'{'cvar' if k == 'alpha' else 'quantile'}', not {agg!r}"
                )
        level = None
        if key is not None:
            level = spec.get(key)
            if (
                isinstance(level, bool)
                or not isinstance(level, int | float)
                or not 0 < level <= 1
            ):
                raise SpecError(f"{w}.{key} = {level!r}: {agg} needs {key} in (0, 1]")
            level = float(level)
        out.append(Objective(metric, agg, level))
    labels = [o.label for o in out]
    if len(set(labels)) != len(labels):
        raise SpecError(f"{where}: an objective is listed twice ({labels})")
    return out


@dataclass(frozen=True)
class Constraints:
    completion: float | None = None
    c5: float | None = None
    penalty: float = 100.0

    @property
    def names(self) -> list[str]:
        return [n for n in CONSTRAINTS if getattr(self, n) is not None]

    def values(self, runs: Sequence[Mapping[str, Any]]) -> list[float]:
        """g = required − achieved fraction for each active constraint (≤ 0: met)."""
        n = max(1, len(runs))
        achieved = {
            "completion": sum(r["status"] == "completed" for r in runs) / n,
            "c5": sum(c5_held(r) for r in runs) / n,
        }
        return [float(getattr(self, k)) - achieved[k] for k in self.names]


def parse_constraints(where: str, doc: Any, controller: str) -> Constraints:
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise SpecError(f"{where} must be a table ([constraints]), got {doc!r}")
    unknown_keys(where, doc, {*CONSTRAINTS, "penalty"})
    vals: dict[str, float] = {}
    for k, v in doc.items():
        if k == "penalty":
            continue
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v <= 1:
            raise SpecError(
                f"{where}.{k} = {v!r}: allowed a fraction of the tuning runs in (0, 1]"
            )
        vals[k] = float(v)
    if "c5" in vals and controller != "funnel":
        raise SpecError(
            f"{where}.c5: C5 is the funnel's constraint; the {controller} controller has no funnel to hold"
        )
    penalty = doc.get("penalty", 100.0)
    if (
        isinstance(penalty, bool)
        or not isinstance(penalty, int | float)
        or not (math.isfinite(penalty) and penalty >= 0)
    ):
        raise SpecError(f"{where}.penalty = {penalty!r}: allowed a number ≥ 0")
    return Constraints(vals.get("completion"), vals.get("c5"), float(penalty))


def run_value(row: Mapping[str, Any], metric: str, divergence_penalty: float) -> float:
    """One run's value of ``metric``: itself when the run completed, the lost-horizon penalty when it did not."""
    if row["status"] == "completed":
        v = row[metric]
        if v is not None and math.isfinite(float(v)):
            return float(v)
        return divergence_penalty  # completed without the metric (e.g. no rope, no tension): as before
    return divergence_penalty * (1.0 + lost_fraction(row))


def lost_fraction(row: Mapping[str, Any]) -> float:
    """1 − t_stop / duration, in [0, 1] (1 when the stop time is unknown)."""
    t, d = row.get("stop_time"), row.get("sc.duration")
    if t is None or d is None or not math.isfinite(float(t)) or float(d) <= 0:
        return 1.0
    return min(1.0, max(0.0, 1.0 - float(t) / float(d)))


def score(
    objectives: Sequence[Objective],
    constraints: Constraints,
    runs: Sequence[Mapping[str, Any]],
    divergence_penalty: float,
    infeasible_penalty: float,
) -> dict[str, Any]:
    """A candidate's objectives, constraint values and counts from its runs over the tuning set."""
    refused = [r for r in runs if r["status"] == "error"]
    counts = {
        "diverged": sum(r["status"] == "diverged" for r in runs),
        "completed": sum(r["status"] == "completed" for r in runs),
    }
    if refused:
        g = [1.0] * len(constraints.names)
        return {
            "objectives": [infeasible_penalty] * len(objectives),
            "constraints": g,
            "violation": float(sum(g)),
            "feasible": False,
            **counts,
            "message": str(refused[0]["message"])[:500],
        }
    f = [
        o.reduce([run_value(r, o.metric, divergence_penalty) for r in runs])
        for o in objectives
    ]
    g = constraints.values(runs)
    return {
        "objectives": f,
        "constraints": g,
        "violation": float(sum(max(0.0, x) for x in g)),
        "feasible": True,
        **counts,
        "message": "",
    }
