"""CSV text of a float64 matrix with every value exactly as printf ``%.10g`` writes it, vectorised in numpy: the
fallback of :mod:`sim.run.csv_writer` where the compiled ``flight-csv`` (≈ 10× faster, the same scheme) is not built.

CPython's ``%`` costs ≈ 250 ns per value (≈ 0.08 s for a mission's 335 400 values). Here (≈ 150 ns a value) most
values never become Python objects:

* the 10 significant digits come from one scaling by an exact power of ten and ``rint``: x·10^k with 10^k exact
  (k ≤ 22) is rounded once, so the scaled value is within 2⁻²⁰ of the exact decimal product (it is < 10¹⁰ < 2³⁴);
  unless that product lies within :data:`_TIE_GUARD` of a rounding tie, ``rint`` rounds it as the exact
  (correctly rounded, ties-to-even) conversion of printf does. Values that close to a tie go to CPython.
* the fixed-point text (the ``%g`` style for decimal exponents −4 ≤ X < 10) is assembled from 4-digit chunks
  looked up in small tables (leading zeros, trailing zeros stripped as ``%g`` does), into a fixed-width byte matrix
  whose padding (NUL bytes) is dropped at the end.
* everything else — the exponent style (|x| < 1e-4 or ≥ 1e10 after rounding), ±Inf, values near a tie — is
  formatted by CPython's ``%`` one value at a time; NaN is written ``nan`` (as CPython writes every NaN).

``tests/python/test_csv_format.py`` checks the bytes of both writers against CPython on millions of values.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FORMAT = "%.10g"
_DIGITS = 10
_TIE_GUARD = 1e-5
"""Distance from .5 (in units of the 10th digit) below which a value is left to CPython: the scaled value's
error is at most 2⁻²⁰ ≈ 9.5e-7 (one rounding of a product < 2³⁴), so the guard has a 10× margin."""
_FALLBACK_WIDTH = 24
"""Bytes reserved for a value CPython formats: the longest ``%.10g`` is 17 (``-1.234567891e-308``)."""
_X_MIN, _X_MAX = -4, _DIGITS - 1
"""Decimal exponents (after rounding) that ``%.10g`` prints in fixed-point style."""

_CHUNK = 4
_CHUNK_N = 10**_CHUNK


def _tables() -> NDArray[np.uint8]:
    """Rows of 4 ASCII bytes for every chunk 0000..9999 in three spellings, then one blank row (NUL = dropped):
    KEEP (every digit), LEAD (leading zeros dropped, 0 → "0"), STRIP (trailing zeros dropped, 0 → blank)."""
    text = np.array([f"{i:04d}" for i in range(_CHUNK_N)], dtype="S4")
    keep = text.view(np.uint8).reshape(_CHUNK_N, _CHUNK).copy()
    lead, strip = keep.copy(), keep.copy()
    for i in range(_CHUNK_N):
        s = f"{i:04d}"
        n_lead = len(s) - len(s.lstrip("0")) if i else _CHUNK - 1
        lead[i, :n_lead] = 0
        n_trail = len(s) - len(s.rstrip("0")) if i else _CHUNK
        strip[i, _CHUNK - n_trail :] = 0
    blank = np.zeros((1, _CHUNK), dtype=np.uint8)
    return np.concatenate([keep, lead, strip, blank])


_TABLE = _tables()
_KEEP, _LEAD, _STRIP, _BLANK = 0, _CHUNK_N, 2 * _CHUNK_N, 3 * _CHUNK_N
_POW10 = 10.0 ** np.arange(0, 23)  # exact in binary64 up to 10^22
_IPOW10 = 10 ** np.arange(0, 19, dtype=np.int64)


def _significand(
    a: NDArray[np.float64],
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """For positive finite ``a``: (r, X, exact) with r·10^(X−9) = a rounded to 10 significant digits, r in
    [10⁹, 10¹⁰), and ``exact`` False where the vector path cannot vouch for the rounding (those go to CPython).

    Only scalings by 10^k, 0 ≤ k ≤ 22 (exact powers) are tried: larger values print in exponent style anyway."""
    k = np.clip((_DIGITS - 1) - np.floor(np.log10(a)), 0, 22).astype(np.intp)
    m = a * _POW10.take(k)
    bad = np.flatnonzero((m < 1e9) | (m >= 1e10))
    usable = np.ones(a.shape, dtype=bool)
    if bad.size:
        # log10 is off by one next to a power of ten; values out of range stay out of range
        kb, ab = k[bad], a[bad]
        for _ in range(2):
            mb = ab * _POW10.take(kb)
            kb = np.clip(kb + (mb < 1e9) - (mb >= 1e10), 0, 22)
        mb = ab * _POW10.take(kb)
        ok = (mb >= 1e9) & (mb < 1e10)
        k[bad], m[bad], usable[bad] = kb, np.where(ok, mb, 1e9), ok
    r = np.rint(m)
    exact = usable & (np.abs(m - r) <= 0.5 - _TIE_GUARD)
    carry = r >= 1e10
    r[carry] = 1e9
    return r.astype(np.int64), (_DIGITS - 1) - k + carry, exact


def _chunks(value: NDArray[np.int64], n: int) -> list[NDArray[np.int64]]:
    """The n base-10⁴ digits of ``value`` (< 10^(4n)), most significant first."""
    out = []
    for _ in range(n - 1):
        q = value // _CHUNK_N
        out.append(value - q * _CHUNK_N)
        value = q
    out.append(value)
    return out[::-1]


def _word(text: bytes) -> int:
    """4 bytes as the native-order uint32 the cell words are made of."""
    return int(np.frombuffer(text.ljust(4, b"\0"), dtype=np.uint32)[0])


_TABLE32 = _TABLE.view(np.uint32).ravel()
_MINUS, _POINT, _COMMA, _NEWLINE = (_word(c) for c in (b"-", b".", b",", b"\n"))
_NAN = _word(b"nan")


def format_rows(rows: NDArray[np.float64]) -> bytes:
    """``rows`` as CSV lines: the values of a row ``%.10g``, joined by ",", each row ended by "\\n"."""
    n_rows, n_cols = int(rows.shape[0]), int(rows.shape[1])
    if n_rows == 0 or n_cols == 0:
        return b"\n" * n_rows
    v = np.ascontiguousarray(rows, dtype=np.float64).ravel()
    a = np.abs(v)
    nonzero = (a > 0.0) & (a < np.inf)  # finite and not zero (NaN compares False)
    r, x, exact = _significand(np.where(nonzero, a, 1.0))
    fixed = exact & (x >= _X_MIN) & (x <= _X_MAX)
    # zeros print "0" / "-0" through the fixed path
    fixed = np.where(nonzero, fixed, a == 0.0)
    r = np.where(nonzero & fixed, r, 0)
    x_lo = int(np.where(fixed, x, _X_MAX).min())
    x_hi = int(np.where(fixed, x, _X_MIN).max())
    # x_lo for the cells overwritten below keeps their scalings within int64
    x = np.where(fixed & nonzero, x, x_lo)
    # r·10^(X−9) = I + F·10^−(9−X): integer part I, 9−X fractional digits F.
    # In float64 (exact: every operand is an integer < 2^34, and q·10^j ≤ r bounds the quotient's rounding far
    # from the next integer); numpy divides int64 by an array without libdivide, ≈ 10× slower.
    rf = r.astype(np.float64)
    div = _POW10.take((_DIGITS - 1) - x)
    integer_f = np.floor(rf / div)
    integer = integer_f.astype(np.int64)
    frac = (rf - integer_f * div).astype(np.int64)
    n_int = max(1, -(-(max(x_hi, 0) + 1) // _CHUNK))
    n_frac = max(0, -(-((_DIGITS - 1) - x_lo) // _CHUNK))
    # the fractional digits left-aligned in n_frac chunks: F · 10^(4·n_frac − (9 − X))
    frac_aligned = frac * _IPOW10[_CHUNK * n_frac - (_DIGITS - 1) + x]

    # one cell = words [sign][integer chunks][point][fraction chunks][separator]; NUL bytes are dropped at the end.
    # Built word-major (one contiguous row per word position), transposed once at the end.
    n_words = max(3 + n_int + n_frac, _FALLBACK_WIDTH // 4 + 1)
    words = np.zeros((n_words, v.size), dtype=np.uint32)
    np.copyto(words[0], _MINUS, where=np.signbit(v) & fixed)
    # a more significant integer chunk is nonzero (None: no chunk seen yet)
    higher: NDArray[np.bool_] | None = None
    for j, c in enumerate(_chunks(integer, n_int)):
        if j == n_int - 1:
            row = c + _LEAD if higher is None else np.where(higher, c, c + _LEAD)
        else:
            lead = np.where(c == 0, _BLANK, c + _LEAD)
            row = lead if higher is None else np.where(higher, c, lead)
            higher = c != 0 if higher is None else higher | (c != 0)
        np.take(_TABLE32, row, out=words[1 + j])
    col = 1 + n_int
    if n_frac:
        np.copyto(words[col], _POINT, where=frac != 0)
        # a less significant fraction chunk is nonzero (None: no chunk seen yet)
        lower: NDArray[np.bool_] | None = None
        for j, c in reversed(list(enumerate(_chunks(frac_aligned, n_frac)))):
            row = c + _STRIP if lower is None else np.where(lower, c, c + _STRIP)
            np.take(_TABLE32, row, out=words[col + 1 + j])
            lower = c != 0 if lower is None else lower | (c != 0)
    words[-1] = _COMMA
    words[-1, n_cols - 1 :: n_cols] = _NEWLINE
    cells = np.ascontiguousarray(words.T)

    nan = np.flatnonzero(np.isnan(v))
    if nan.size:
        cells[nan, :-1] = 0
        cells[nan, 0] = _NAN
    fallback = np.flatnonzero(~fixed & ~np.isnan(v))
    if fallback.size:
        width = 4 * (n_words - 1)
        by_cpython = [FORMAT % f for f in v[fallback].tolist()]
        raw = np.array(by_cpython, dtype=f"S{width}").view(np.uint32)
        cells[fallback, :-1] = raw.reshape(-1, n_words - 1)
    # bytes.translate deletes the padding in one C loop: ≈ 0.6× the time of numpy's boolean indexing
    return cells.tobytes().translate(None, b"\0")
