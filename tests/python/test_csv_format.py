"""Both CSV formatters, the compiled ``flight-csv`` and sim.run.g10 (numpy), write every value byte for byte as
CPython's ``%.10g`` (what the CSVs always held)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from sim.run import csv_writer
from sim.run.g10 import FORMAT, format_rows

Formatter = Callable[[NDArray[np.float64]], bytes]


def _flight_csv(tmp: Path) -> Formatter:
    exe = csv_writer.program()
    if exe is None:
        pytest.fail(f"{csv_writer.BUILT_PROGRAM} is not built (make flight-csv)")

    def run(rows: NDArray[np.float64]) -> bytes:
        names = [f"c{i}" for i in range(rows.shape[1])]
        out = tmp / "rows.csv"
        csv_writer.write(out, names, rows)
        return out.read_bytes().split(b"\n", 1)[1]

    return run


@pytest.fixture(params=["flight-csv", "g10"])
def formatter(request: pytest.FixtureRequest, tmp_path: Path) -> Formatter:
    return _flight_csv(tmp_path) if request.param == "flight-csv" else format_rows


def _cpython(rows: np.ndarray) -> bytes:
    line = ",".join([FORMAT] * rows.shape[1]) + "\n"
    text: str = (line * rows.shape[0]) % tuple(rows.ravel().tolist())
    return text.encode()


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
def test_every_kind_of_value_is_written_as_cpython_writes_it(
    seed: int, formatter: Formatter
) -> None:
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
        assert formatter(block) == _cpython(block)


def test_one_column_and_no_rows(formatter: Formatter) -> None:
    col = np.array([[1.5], [-0.0], [np.nan], [1e-7]])
    assert formatter(col) == b"1.5\n-0\nnan\n1e-07\n"
    assert formatter(np.zeros((0, 5))) == b""


def test_random_bit_patterns_are_written_as_cpython_writes_them(
    formatter: Formatter,
) -> None:
    bits = np.random.default_rng(5).integers(0, 2**64, size=65_000, dtype=np.uint64)
    values = bits.view(np.float64).reshape(-1, 13)
    assert formatter(values) == _cpython(values)
