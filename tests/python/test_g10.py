"""sim.g10 writes every value byte for byte as CPython's ``%.10g`` (what the CSVs always held)."""

from __future__ import annotations

import numpy as np
import pytest

from sim.g10 import FORMAT, format_rows


def _cpython(rows: np.ndarray) -> bytes:
    line = ",".join([FORMAT] * rows.shape[1]) + "\n"
    return ((line * rows.shape[0]) % tuple(rows.ravel().tolist())).encode()


def _near_ties(rng: np.random.Generator, n: int) -> np.ndarray:
    """Decimal halfway points of the 10th digit and their binary neighbours, at every exponent %.10g prints
    in fixed-point style and just outside it."""
    digits = rng.integers(10**9, 10**10, size=n).astype(np.float64) + 0.5
    exps = rng.integers(-16, 4, size=n)
    ties = digits * 10.0 ** exps.astype(np.float64)
    return np.concatenate(
        [ties, np.nextafter(ties, np.inf), np.nextafter(ties, -np.inf)]
    )


def _boundaries() -> np.ndarray:
    """Powers of ten, the roundings that carry into the next power, and their neighbours."""
    p = 10.0 ** np.arange(-30, 31).astype(np.float64)
    # 9.9999999995e…: rounds up to the next power (or stays, by a hair)
    carry = p * (1 - 5e-11)
    base = np.concatenate([p, carry, p * (1 - 4e-11), p * (1 - 6e-11)])
    out = [base]
    for direction in (np.inf, -np.inf):
        step = base.copy()
        for _ in range(3):
            step = np.nextafter(step, direction)
            out.append(step)
    return np.concatenate(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_kind_of_value_is_written_as_cpython_writes_it(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 60_000
    logmag = rng.uniform(-25.0, 25.0, size=n)
    values = np.concatenate(
        [
            rng.choice([-1.0, 1.0], size=n) * 10.0**logmag,
            rng.standard_normal(n),
            np.round(rng.standard_normal(n) * 1e4),  # integers
            np.round(rng.standard_normal(n) * 1e6) / 1e3,  # short decimals
            _near_ties(rng, n // 3),
            -_near_ties(rng, n // 3),
            _boundaries(),
            -_boundaries(),
            [0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 5e-324, -5e-324],
            [1.7976931348623157e308, 2.2250738585072014e-308, 9999999999.5, 0.5],
            [1e-4, 9.9999999995e-5, 9.99999999949e-5, 999999999.95, 9999999999.4],
            [0.1 + 0.2, 1 / 3, 2 / 3, 123456789012.0, 1e10, 1e-5],
        ]
    )
    rng.shuffle(values)
    cols = 13
    values = values[: values.size // cols * cols].reshape(-1, cols)
    for block in (values[:1], values[:7], values):
        assert format_rows(block) == _cpython(block)


def test_one_column_and_no_rows() -> None:
    col = np.array([[1.5], [-0.0], [np.nan], [1e-7]])
    assert format_rows(col) == b"1.5\n-0\nnan\n1e-07\n"
    assert format_rows(np.zeros((0, 5))) == b""
