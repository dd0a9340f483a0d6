"""What every result record shares: rendering itself as JSON and formatting a value for the markdown summary."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from typing import ClassVar

import numpy as np


class JsonRecord:
    """Mixin for result dataclasses: ``to_json()`` is a dict in field order, nested records rendered in turn.

    Fields named in ``OPTIONAL`` are left out while None: a metric the log could not give (no funnel columns, no
    total thrust) is absent from ``summary.json`` rather than null, as it always was."""

    OPTIONAL: ClassVar[frozenset[str]] = frozenset()

    def to_json(self) -> dict[str, object]:
        if not is_dataclass(self):
            raise TypeError(
                f"{type(self).__name__} is a JsonRecord but not a dataclass"
            )
        out: dict[str, object] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None and f.name in self.OPTIONAL:
                continue
            out[f.name] = to_json(value)
        return out


def to_json(value: object) -> object:
    """Records, mappings and sequences of them as plain JSON values (numpy scalars as Python numbers)."""
    if isinstance(value, JsonRecord):
        return value.to_json()
    if isinstance(value, Mapping):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_json(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def finite_or_none(x: object) -> object:
    """JSON has no NaN/Inf: they become null (and the markdown shows "—")."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, Mapping):
        return {str(k): finite_or_none(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [finite_or_none(v) for v in x]
    if isinstance(x, np.generic):
        return finite_or_none(x.item())
    return x


def fmt(x: object, digits: int = 4) -> str:
    """A value for the markdown summary: "—" for missing or non-finite, yes/no for booleans."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return "—" if not math.isfinite(x) else f"{x:.{digits}g}"
    return str(x)
