"""The tuner's decision vector ↔ a gains JSON the FMU loads through ``gains_file``.

Each tuned entry is a dotted path into the gains JSON, with ``[i]`` for one element: every number of the file can
be tuned, the outer loop (``outer.k_p``, ``outer.q``), the funnel (``funnel.eta_max``, ``funnel.q_m``), the inner
(rotational) loop — its PI and rate gains, reference model, adaptation rates Γ (``inner.gamma_x``), dead zone and
projection bounds (``inner.projection.semi_axis_kx``) — and the yaw loop, which is the third (z) component of the
inner loop's vectors (``inner.k_p_rate[2]``, ``inner.k_p_angle[2]``; ``inner.gamma_theta`` orders its six entries
as the core does). Switches (``safety.enabled``), names and ``null`` (``funnel.e_min`` computed from eq. 11) are
refused: they are not gains. :func:`numeric_paths` lists a file's tunable paths. An entry is one of three kinds
(by default the value's shape says which: a number, a list, a square matrix):

* ``scalar`` / ``vector``: ``scale = "log"`` (default) tunes a multiplier exp(x) of the starting value, x within
  [ln lo, ln hi] (``range = [lo, hi]``, e.g. [0.5, 2]: halve to double; the sign of a gain never flips); ``scale =
  "linear"`` tunes the value itself within ``range`` (for entries that start at 0, e.g. ν).
* ``spd``: a symmetric positive-definite matrix through its log-Cholesky factor: M = L Lᵀ with
  L_ii = L0_ii exp(d_i), d_i ∈ [ln lo, ln hi], and L_ij = L0_ij + o_ij √(L0_ii L0_jj), o_ij ∈ [−offdiag, offdiag]
  (L0 = chol of the starting matrix). Every point of the box is SPD by construction, so the optimiser never
  proposes an indefinite M or Q; the remaining conditions of Theorem IV.1 are left to the core's own validation.
* ``uniform = true`` (a vector or an spd matrix): one log multiplier for the whole entry, its shape kept — one
  decision variable instead of n (or n(n+1)/2), what a tuner with a small budget can afford.
"""

from __future__ import annotations

import copy
import difflib
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

KINDS = ("scalar", "vector", "spd")


class GainsSpecError(ValueError):
    """A tuned entry that cannot be encoded (named path and what is wrong)."""


def _parts(path: str) -> list[str | int]:
    """``inner.k_p_rate[2]`` → ["inner", "k_p_rate", 2]."""
    out: list[str | int] = []
    for part in path.split("."):
        m = _PART.fullmatch(part)
        if m is None:
            raise GainsSpecError(
                f"{path!r} is not a gains path: allowed dotted names with optional [i] "
                "indices, e.g. 'funnel.eta_max' or 'inner.k_p_rate[2]'"
            )
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")


def _get(doc: Mapping[str, Any], path: str) -> Any:
    node: Any = doc
    for part in _parts(path):
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                what = (
                    f"a list of {len(node)}" if isinstance(node, list) else "not a list"
                )
                raise GainsSpecError(
                    f"gains have no entry {path!r} (index [{part}]: {what})"
                )
        elif not isinstance(node, Mapping) or part not in node:
            close = difflib.get_close_matches(path, [p for p, _ in numeric_paths(doc)])
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise GainsSpecError(
                f"gains have no entry {path!r} (missing {part!r}){hint}"
            )
        node = node[part]
    return node


def _set(doc: dict[str, Any], path: str, value: Any) -> None:
    parts = _parts(path)
    node: Any = doc
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]] = value


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _shape(v: Any) -> str | None:
    """The kind a value can be tuned as (``scalar``, ``vector``, ``spd`` for a square matrix), None if none."""
    if _is_number(v):
        return "scalar"
    if isinstance(v, list) and v and all(_is_number(x) for x in v):
        return "vector"
    if (
        isinstance(v, list)
        and v
        and all(isinstance(r, list) and len(r) == len(v) for r in v)
        and all(_is_number(x) for r in v for x in r)
    ):
        return "spd"
    return None


def numeric_paths(doc: Mapping[str, Any], prefix: str = "") -> list[tuple[str, str]]:
    """Every tunable (path, kind) of a gains document, in file order (switches, names and nulls left out)."""
    out: list[tuple[str, str]] = []
    for k, v in doc.items():
        path = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out += numeric_paths(v, f"{path}.")
        elif (kind := _shape(v)) is not None:
            out.append((path, kind))
    return out


def _refuse_non_numeric(where: str, path: str, value: Any) -> None:
    if isinstance(value, bool):
        what = "a switch (true/false)"
    elif value is None:
        what = (
            "null (the core computes it, e.g. funnel.e_min from eq. 11; "
            "write a number into the starting gains to tune it)"
        )
    elif isinstance(value, str):
        what = f"a name ({value!r})"
    elif isinstance(value, Mapping):
        what = f"a section (tune one of its entries: {', '.join(f'{path}.{k}' for k in value)})"
    else:
        what = "not a number, a list of numbers or a square matrix"
    raise GainsSpecError(f"{where}: {path} is {what}, not a numeric gain")


@dataclass(frozen=True)
class Entry:
    path: str
    kind: str
    base: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    scale: str = "log"
    chol: NDArray[np.float64] | None = None
    uniform: bool = False
    """One multiplier for every element (the vector's or matrix's shape kept, its size tuned)."""

    @property
    def size(self) -> int:
        return int(self.lo.size)

    def decode(self, x: NDArray[np.float64]) -> Any:
        if self.uniform:
            return (self.base * math.exp(float(x[0]))).tolist()
        if self.kind == "spd":
            assert self.chol is not None
            n = self.chol.shape[0]
            low = np.tril_indices(n, -1)
            d0 = np.diag(self.chol)
            ell = self.chol.copy()
            ell[np.diag_indices(n)] = d0 * np.exp(x[:n])
            ell[low] = self.chol[low] + x[n:] * np.sqrt(d0[low[0]] * d0[low[1]])
            m = ell @ ell.T
            return ((m + m.T) / 2.0).tolist()
        v = self.base * np.exp(x) if self.scale == "log" else np.asarray(x, dtype=float)
        return float(v[0]) if self.kind == "scalar" else v.tolist()


def make_entry(doc: Mapping[str, Any], spec: Mapping[str, Any], where: str) -> Entry:
    allowed = {"path", "kind", "range", "scale", "offdiag", "uniform"}
    extra = sorted(set(spec) - allowed)
    if extra:
        raise GainsSpecError(
            f"{where}: unknown key(s) {extra}; allowed {sorted(allowed)}"
        )
    path = spec.get("path")
    if not isinstance(path, str):
        raise GainsSpecError(
            f"{where}.path must be a dotted gains path such as 'funnel.eta_max', got {path!r}"
        )
    try:
        value = _get(doc, path)
    except GainsSpecError as exc:
        raise GainsSpecError(f"{where}.path: {exc}") from None
    shape = _shape(value)
    if shape is None:
        _refuse_non_numeric(where, path, value)
    kind = spec.get("kind", shape)
    if kind not in KINDS:
        raise GainsSpecError(f"{where}.kind = {kind!r}: allowed {', '.join(KINDS)}")
    scale = spec.get("scale", "log")
    if scale not in ("log", "linear") or (kind == "spd" and scale != "log"):
        raise GainsSpecError(
            f"{where}.scale = {scale!r}: allowed 'log' or 'linear' ('log' only for spd)"
        )
    rng = spec.get("range", [0.5, 2.0])
    if (
        not isinstance(rng, list)
        or len(rng) != 2
        or not all(isinstance(r, int | float) and not isinstance(r, bool) for r in rng)
        or not rng[0] < rng[1]
        or (scale == "log" and rng[0] <= 0)
    ):
        raise GainsSpecError(
            f"{where}.range = {rng!r}: allowed [lo, hi] with lo < hi (and lo > 0 for a log scale)"
        )
    uniform = spec.get("uniform", False)
    if not isinstance(uniform, bool) or (
        uniform and (kind == "scalar" or scale != "log")
    ):
        raise GainsSpecError(
            f"{where}.uniform = {uniform!r}: allowed true or false; true scales a vector or "
            "matrix by one multiplier (log scale)"
        )
    if uniform:
        if "offdiag" in spec:
            raise GainsSpecError(
                f"{where}.offdiag: a uniform scale keeps the matrix's shape; no off-diagonal steps"
            )
        base = np.asarray(value, dtype=float)
        if kind == "spd" and np.linalg.eigvalsh((base + base.T) / 2.0)[0] <= 0:
            raise GainsSpecError(
                f"{where}: the starting {path} is not positive definite"
            )
        if not np.any(base):
            raise GainsSpecError(
                f"{where}: {path} is all 0; a multiplier leaves it 0 (tune its entries on a linear scale)"
            )
        lo, hi = np.array([math.log(rng[0])]), np.array([math.log(rng[1])])
        return Entry(path, kind, base, lo, hi, "log", uniform=True)
    if kind == "spd":
        m = np.asarray(value, dtype=float)
        if m.ndim != 2 or m.shape[0] != m.shape[1]:
            raise GainsSpecError(f"{where}: {path} is not a square matrix")
        try:
            chol = np.linalg.cholesky((m + m.T) / 2.0)
        except np.linalg.LinAlgError:
            raise GainsSpecError(
                f"{where}: the starting {path} is not positive definite"
            ) from None
        off = spec.get("offdiag", 0.2)
        if not isinstance(off, int | float) or not 0 <= off <= 1:
            raise GainsSpecError(
                f"{where}.offdiag = {off!r}: allowed a number in [0, 1]"
            )
        n = m.shape[0]
        k = n * (n - 1) // 2
        lo = np.concatenate([np.full(n, math.log(rng[0])), np.full(k, -float(off))])
        hi = np.concatenate([np.full(n, math.log(rng[1])), np.full(k, float(off))])
        return Entry(path, kind, m, lo, hi, "log", chol)
    base = np.atleast_1d(np.asarray(value, dtype=float))
    if base.ndim != 1 or (kind == "scalar" and base.size != 1):
        raise GainsSpecError(f"{where}: {path} is not a {kind}")
    if scale == "log":
        if np.any(base == 0):
            raise GainsSpecError(
                f"{where}: {path} starts at 0; use scale = 'linear' with an absolute range"
            )
        lo, hi = (
            np.full(base.size, math.log(rng[0])),
            np.full(base.size, math.log(rng[1])),
        )
    else:
        lo, hi = np.full(base.size, float(rng[0])), np.full(base.size, float(rng[1]))
    return Entry(path, kind, base, lo, hi, scale)


class GainsCodec:
    def __init__(self, doc: Mapping[str, Any], entries: Sequence[Entry]) -> None:
        for a in entries:
            for b in entries:
                if a is not b and (
                    a.path == b.path or b.path.startswith((f"{a.path}.", f"{a.path}["))
                ):
                    raise GainsSpecError(
                        f"parameters {a.path!r} and {b.path!r} overlap: one would overwrite "
                        "the other; tune the whole entry or its parts, not both"
                    )
        self.doc = dict(doc)
        self.entries = list(entries)
        self.lower = np.concatenate([e.lo for e in entries])
        self.upper = np.concatenate([e.hi for e in entries])

    @property
    def dim(self) -> int:
        return int(self.lower.size)

    def start(self) -> NDArray[np.float64]:
        """The starting gains' point (0 in log coordinates, the value itself for linear ones), clipped to the box."""
        parts = [
            np.zeros(e.size) if e.scale == "log" else e.base.copy()
            for e in self.entries
        ]
        return np.clip(np.concatenate(parts), self.lower, self.upper)

    def decode(self, x: Sequence[float] | NDArray[np.float64]) -> dict[str, Any]:
        v = np.asarray(x, dtype=float)
        doc = copy.deepcopy(self.doc)
        i = 0
        for e in self.entries:
            _set(doc, e.path, e.decode(v[i : i + e.size]))
            i += e.size
        return doc

    def to_bytes(self, x: Sequence[float]) -> bytes:
        return (json.dumps(self.decode(x), indent=2) + "\n").encode()
