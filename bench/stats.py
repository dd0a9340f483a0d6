"""Median/min/max summaries of repeated measurements."""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Summary:
    """A figure measured ``n`` times: the median is the figure, min and max its spread."""

    median: float
    min: float
    max: float
    n: int

    @classmethod
    def of(cls, samples: Iterable[float]) -> Summary:
        values = [float(x) for x in samples]
        if not values:
            raise ValueError("a summary needs at least one sample")
        bad = [x for x in values if not math.isfinite(x)]
        if bad:
            raise ValueError(f"non-finite samples {bad[:3]} among {len(values)}")
        return cls(
            median=statistics.median(values),
            min=min(values),
            max=max(values),
            n=len(values),
        )

    def scaled(self, factor: float) -> Summary:
        return Summary(
            self.median * factor, self.min * factor, self.max * factor, self.n
        )

    def as_dict(self) -> dict[str, float | int]:
        return {"median": self.median, "min": self.min, "max": self.max, "n": self.n}

    def text(self, fmt: str = ".3g") -> str:
        return f"{self.median:{fmt}} [{self.min:{fmt}}, {self.max:{fmt}}]"


def log_log_slope(xs: Sequence[float], ys: Sequence[float]) -> float:
    """Least-squares slope of log y against log x: 1 = linear growth, 2 = quadratic."""
    if len(xs) != len(ys) or len(xs) < 2:
        raise ValueError("a slope needs at least two (x, y) pairs")
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    sxx = sum((a - mx) ** 2 for a in lx)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly, strict=True)) / sxx
