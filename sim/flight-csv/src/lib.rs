//! The CSV text of the master's flight log: every value exactly as C's `printf("%.10g")` (and CPython's `%`)
//! writes it, at ≈ 10 ns a value. The flight logs have always been written in that format; in Python the text cost
//! more than the rest of a nominal mission's logging budget (`docs/performance.md`, issue 10).
//!
//! Most values take the fast path: the 10 significant digits from one multiplication (or division) by an exact
//! power of ten and a round to the nearest integer. The product is < 10¹⁰ < 2³⁴, so its one rounding error is at
//! most 2⁻²⁰ of a unit of the 10th digit; unless the exact product lies within [`TIE_GUARD`] of a rounding tie,
//! rounding the computed product gives the correctly rounded (ties-to-even) digits that printf gives. Values that
//! close to a tie, and magnitudes whose power of ten is not exact in binary64 (outside 10^±22), take the exact
//! path: the standard library's exact decimal conversion (`{:.9e}`, correctly rounded, ties to even).

use std::io::{self, BufRead, Read, Write};

/// Significant digits of `%.10g`.
const DIGITS: i32 = 10;
/// Distance from .5 (in units of the 10th digit) below which the fast path does not vouch for its rounding; its
/// error is ≤ 2⁻²⁰ ≈ 9.5e-7, so the guard has a 10× margin.
const TIE_GUARD: f64 = 1e-5;
/// 10^0 ..= 10^22: every one exact in binary64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18,
    1e19, 1e20, 1e21, 1e22,
];
const LOW: f64 = 1e9;
const HIGH: f64 = 1e10;

/// The longest `%.10g` text: `-1.234567891e-308`.
pub const MAX_VALUE_LEN: usize = 17;

/// Room for one value's text: the longest is [`MAX_VALUE_LEN`] bytes; every copy into it has a fixed length (no
/// memcpy call per value), so the longest copy, 10 digits at offset 11, sets the size.
const SCRATCH: usize = 32;

/// `%.10g` of `x` into `text`; returns its length.
#[inline(always)]
fn g10(text: &mut [u8; SCRATCH], x: f64) -> usize {
    if !x.is_finite() {
        let (word, n) = match (x.is_nan(), x > 0.0) {
            (true, _) => (b"nan\0", 3),
            (false, true) => (b"inf\0", 3),
            (false, false) => (b"-inf", 4),
        };
        text[..4].copy_from_slice(word);
        return n;
    }
    let sign = usize::from(x.is_sign_negative());
    text[0] = b'-';
    let a = x.abs();
    if a == 0.0 {
        text[sign] = b'0';
        return sign + 1;
    }
    let (significand, exponent) = fast_significand(a).unwrap_or_else(|| exact_significand(a));
    let body: &mut [u8; SCRATCH - 1] = (&mut text[sign..sign + SCRATCH - 1])
        .try_into()
        .expect("fixed size");
    sign + layout(body, significand, exponent)
}

/// (r, X) with r·10^(X−9) = `a` rounded to 10 significant digits, r in [10⁹, 10¹⁰); None where the fast path
/// cannot vouch for the rounding.
fn fast_significand(a: f64) -> Option<(u64, i32)> {
    // floor(log10 a) or one less, from the binary exponent: 78913 / 2^18 = log10(2) to 6 digits
    let binary_exponent = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let mut exponent = (binary_exponent * 78913) >> 18;
    for _ in 0..2 {
        let m = scaled(a, DIGITS - 1 - exponent)?;
        if m >= HIGH {
            exponent += 1;
        } else if m < LOW {
            exponent -= 1;
        } else {
            // 0 < m < 2^34: truncation is floor (no libm call), and i64's conversion is one instruction
            let whole = m as i64;
            let fraction = m - whole as f64;
            if (fraction - 0.5).abs() < TIE_GUARD {
                return None;
            }
            let r = (whole + i64::from(fraction > 0.5)) as u64;
            return Some(if r == HIGH as u64 {
                // 9.9999999995… carries into the next power of ten
                (LOW as u64, exponent + 1)
            } else {
                (r, exponent)
            });
        }
    }
    None
}

/// a·10^k rounded once, for |k| ≤ 22 (10^|k| exact).
fn scaled(a: f64, k: i32) -> Option<f64> {
    let p = *POW10.get(k.unsigned_abs() as usize)?;
    Some(if k >= 0 { a * p } else { a / p })
}

/// The correctly rounded significand by the standard library's exact conversion: slow (≈ 100 ns), rarely taken.
fn exact_significand(a: f64) -> (u64, i32) {
    let text = format!("{a:.9e}");
    let (mantissa, exponent) = text.split_once('e').expect("{:e} always writes an exponent");
    let digits = mantissa
        .bytes()
        .filter(u8::is_ascii_digit)
        .fold(0u64, |r, d| r * 10 + u64::from(d - b'0'));
    (digits, exponent.parse().expect("{:e} writes a decimal exponent"))
}

/// "00" ..= "99".
const PAIRS: [[u8; 2]; 100] = {
    let mut pairs = [[0u8; 2]; 100];
    let mut i = 0;
    while i < 100 {
        pairs[i] = [b'0' + (i / 10) as u8, b'0' + (i % 10) as u8];
        i += 1;
    }
    pairs
};

/// "0000" ..= "9999": a 10-digit significand is 1 + 4 + 1 + 4 digits, two divisions and two lookups.
static QUADS: [[u8; 4]; 10_000] = {
    let mut quads = [[0u8; 4]; 10_000];
    let mut i = 0;
    while i < 10_000 {
        quads[i] = [
            b'0' + (i / 1000) as u8,
            b'0' + (i / 100 % 10) as u8,
            b'0' + (i / 10 % 10) as u8,
            b'0' + (i % 10) as u8,
        ];
        i += 1;
    }
    quads
};

/// `%g`'s layout of r·10^(X−9) into `text`: fixed point for −4 ≤ X < 10, else d.ddde±XX; trailing zeros dropped.
/// Returns the length written.
#[inline(always)]
fn layout(text: &mut [u8; SCRATCH - 1], r: u64, exponent: i32) -> usize {
    // the 10 digits, then 10 '0' so that a fixed 10-byte window can start at any digit
    let mut digits = [b'0'; 2 * DIGITS as usize];
    let (high, low) = ((r / 100_000) as u32, (r % 100_000) as u32);
    digits[0] = b'0' + (high / 10_000) as u8;
    digits[1..5].copy_from_slice(&QUADS[(high % 10_000) as usize]);
    digits[5] = b'0' + (low / 10_000) as u8;
    digits[6..10].copy_from_slice(&QUADS[(low % 10_000) as usize]);
    // r ≥ 10⁹: the first digit is not 0
    let significant = 1 + digits[..DIGITS as usize]
        .iter()
        .rposition(|&d| d != b'0')
        .unwrap_or(0);
    let window = |from: usize| -> [u8; 10] { digits[from..from + 10].try_into().expect("fixed size") };
    if (-4..DIGITS).contains(&exponent) {
        if exponent < 0 {
            let prefix = (1 - exponent) as usize;
            text[..5].copy_from_slice(b"0.000");
            text[prefix..prefix + 10].copy_from_slice(&window(0));
            prefix + significant
        } else {
            let whole = exponent as usize + 1;
            text[..10].copy_from_slice(&window(0));
            if significant <= whole {
                // the digits past the last significant one are the integer's zeros
                return whole;
            }
            text[whole] = b'.';
            text[whole + 1..whole + 11].copy_from_slice(&window(whole));
            significant + 1
        }
    } else {
        text[0] = digits[0];
        text[1] = b'.';
        text[2..12].copy_from_slice(&window(1));
        let mut n = if significant > 1 { significant + 1 } else { 1 };
        let e = exponent.unsigned_abs() as usize;
        text[n..n + 2].copy_from_slice(if exponent < 0 { b"e-" } else { b"e+" });
        n += 2;
        if e >= 100 {
            text[n] = b'0' + (e / 100) as u8;
            n += 1;
        }
        text[n..n + 2].copy_from_slice(&PAIRS[e % 100]);
        n + 2
    }
}

/// Bytes `format_rows` may need for `values`: every value at its longest with its separator, and room for the
/// last value's fixed-size scratch window.
pub fn text_capacity(values: usize) -> usize {
    values * (MAX_VALUE_LEN + 1) + SCRATCH
}

/// `values` (row-major, `columns` a row) as CSV lines into `text` (at least [`text_capacity`] bytes; what it
/// held is overwritten): values joined by `,`, each line ended by `\n`. Returns the length of the text.
pub fn format_rows(text: &mut [u8], values: &[f64], columns: usize) -> usize {
    assert!(text.len() >= text_capacity(values.len()), "text buffer too small");
    if columns == 0 {
        return 0;
    }
    let mut at = 0;
    for row in values.chunks(columns) {
        for &x in row {
            let scratch: &mut [u8; SCRATCH] = (&mut text[at..at + SCRATCH]).try_into().expect("fixed size");
            at += g10(scratch, x);
            text[at] = b',';
            at += 1;
        }
        text[at - 1] = b'\n';
    }
    at
}

/// Why a log could not be written.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    #[error("the header line is not UTF-8 text ended by a newline")]
    Header,
    #[error("{bytes} bytes of values is not a whole number of rows of {columns} float64 (8 bytes each)")]
    Ragged { bytes: usize, columns: usize },
    #[error("the header names {names} columns, the rows have {columns}")]
    Columns { names: usize, columns: usize },
    #[error(transparent)]
    Io(#[from] io::Error),
}

/// Rows formatted per block: the block's input and text stay small (a few hundred kB, reused), so a mission's log
/// costs no page faults beyond the first block's.
const BLOCK_ROWS: usize = 256;

/// The whole CSV from the master's stream: one header line (the column names, comma-separated, `\n`), then the
/// rows as little-endian float64, row-major. Returns the number of rows written.
pub fn convert(input: impl Read, mut output: impl Write, columns: usize) -> Result<usize, CsvError> {
    let mut input = io::BufReader::with_capacity(1 << 16, input);
    let mut header = Vec::new();
    input.read_until(b'\n', &mut header)?;
    let names = match header.strip_suffix(b"\n").map(std::str::from_utf8) {
        Some(Ok(text)) => text.split(',').count(),
        _ => return Err(CsvError::Header),
    };
    if names != columns {
        return Err(CsvError::Columns { names, columns });
    }
    output.write_all(&header)?;
    let row_bytes = 8 * columns;
    let mut raw = vec![0u8; BLOCK_ROWS * row_bytes];
    let mut values = vec![0f64; BLOCK_ROWS * columns];
    let mut text = vec![0u8; text_capacity(values.len())];
    let (mut rows, mut bytes) = (0, 0);
    loop {
        let filled = read_full(&mut input, &mut raw)?;
        bytes += filled;
        if filled % row_bytes != 0 {
            return Err(CsvError::Ragged { bytes, columns });
        }
        let block = &mut values[..filled / 8];
        for (v, b) in block.iter_mut().zip(raw.chunks_exact(8)) {
            *v = f64::from_le_bytes(b.try_into().expect("chunks of 8"));
        }
        let n = format_rows(&mut text, block, columns);
        output.write_all(&text[..n])?;
        rows += filled / row_bytes;
        if filled < raw.len() {
            break;
        }
    }
    output.flush()?;
    Ok(rows)
}

/// Fills `buf` from `input` unless the stream ends first; returns the bytes read.
fn read_full(input: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match input.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text_of(x: f64) -> String {
        let mut text = [0u8; SCRATCH];
        let n = g10(&mut text, x);
        String::from_utf8(text[..n].to_vec()).unwrap()
    }

    #[test]
    fn layouts_of_g() {
        for (x, text) in [
            (1.5, "1.5"),
            (-0.0, "-0"),
            (0.0, "0"),
            (1e-7, "1e-07"),
            (1e-4, "0.0001"),
            (123456789.0, "123456789"),
            (1234567890.0, "1234567890"),
            (12345678901.0, "1.23456789e+10"),
            (12345678905.0, "1.23456789e+10"),
            (12345678915.0, "1.234567892e+10"),
            (9999999999.5, "1e+10"),
            (0.1 + 0.2, "0.3"),
            (1.0 / 3.0, "0.3333333333"),
            (5e-324, "4.940656458e-324"),
            (1.7976931348623157e308, "1.797693135e+308"),
            (f64::NAN, "nan"),
            (-f64::NAN, "nan"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(text_of(x), text, "{x:e}");
        }
    }

    #[test]
    fn the_fast_path_agrees_with_the_exact_conversion() {
        // a cheap xorshift over raw bit patterns and over the magnitudes a flight log holds
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for _ in 0..200_000 {
            let bits = next();
            let wide = f64::from_bits(bits & !(1 << 63));
            let tame = (bits >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi((next() % 30) as i32 - 15);
            for a in [wide, tame] {
                if a.is_finite() && a > 0.0 {
                    if let Some(fast) = fast_significand(a) {
                        assert_eq!(fast, exact_significand(a), "{a:e}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_stream_becomes_lines() {
        let mut input = b"a,b\n".to_vec();
        for x in [1.0f64, 2.5, -3.0, 1e-9] {
            input.extend_from_slice(&x.to_le_bytes());
        }
        let mut out = Vec::new();
        assert_eq!(convert(&input[..], &mut out, 2).unwrap(), 2);
        assert_eq!(out, b"a,b\n1,2.5\n-3,1e-09\n");
        assert!(matches!(
            convert(&input[..input.len() - 1], &mut out, 2),
            Err(CsvError::Ragged { .. })
        ));
        assert!(matches!(
            convert(&input[..], &mut out, 3),
            Err(CsvError::Columns { names: 2, columns: 3 })
        ));
        assert!(matches!(convert(&b"a,b"[..], &mut out, 2), Err(CsvError::Header)));
    }
}
