//! A log's `float` fields widened to f64 as a CSV export of the log writes them.

/// An `f32` as the f64 its shortest decimal is (what a CSV export that prints the float32
/// holds: `ulog2csv` writes `str(numpy.float32)`), so both paths give the same numbers.
///
/// The shortest decimal is the one Ryū writes (numpy's Dragon4 writes the same): the decimal
/// with the fewest significant digits that reads back as `x`, the nearest to `x` of those. A log
/// holds millions of floats, so it is found in integer arithmetic ([`shortest_exact`]) for the
/// magnitudes a sensor logs, and only the rest go through Ryū's digits read back
/// ([`via_ryu`]).
pub(crate) fn f32_as_written(x: f32) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return f64::from(x);
    }
    shortest_exact(x).unwrap_or_else(|| via_ryu(x))
}

/// Ryū's shortest decimal of `x`, read back by Clinger's fast path when that is exact (at most
/// 9 digits, so the digits are an exact f64, times or over an exact power of ten up to 1e22:
/// one correctly rounded operation), else by the standard library's parser.
fn via_ryu(x: f32) -> f64 {
    let mut buf = ryu::Buffer::new();
    let s = buf.format_finite(x);
    decimal_fast_path(s.as_bytes())
        .or_else(|| s.parse::<f64>().ok())
        .unwrap_or(f64::from(x))
}

/// Powers of ten exact in f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `c`·10⁻ᵏ as the nearest f64 when `c` is an exact integer below 2⁵³ (|k| ≤ 22: one correctly
/// rounded operation on exact operands).
fn scaled(c: f64, k: i32) -> f64 {
    let p = POW10[k.unsigned_abs() as usize];
    if k >= 0 {
        c / p
    } else {
        c * p
    }
}

/// 5ᵏ for the grids [`shortest_exact`] searches with a factor 5ᵏ (k ≤ 13: 5¹³·2²⁷ < 2⁵⁸).
const POW5: [u64; 14] = [
    1,
    5,
    25,
    125,
    625,
    3125,
    15_625,
    78_125,
    390_625,
    1_953_125,
    9_765_625,
    48_828_125,
    244_140_625,
    1_220_703_125,
];

/// The f64 of `x`'s shortest decimal, found in exact integer arithmetic, for 2⁻¹⁹ ≤ |x| < 2²⁵
/// (about 1.9e-6 to 3.4e7: the magnitudes a sensor logs); `None` outside.
///
/// With x = m·2ᵉ (m the 24-bit significand), x's rounding interval is (4m − 2, 4m + 2)·2ᵉ⁻²
/// (4m − 1 below a power of two, where the f32 below is nearer), its ends included when m is
/// even (they round to it). On the coarsest grid 10⁻ᵏ at least as fine as ¾ of x's ulp
/// ([`GRID`]), the integers a..=b whose decimals c·10⁻ᵏ lie in the interval are found with one
/// multiplication by 5ᵏ and a shift. The interval is then 1⅓ to 13⅓ grid steps long, so it
/// holds at most one multiple of 100 and at most two of 10, and the shortest decimal is:
/// - the multiple of 100, when there is one (every coarser decimal in the interval is it);
/// - else the multiple of 10, or of the two the nearer to y = |x|·10ᵏ;
/// - else the integer nearer to y, ⌊y⌋ or ⌊y⌋ + 1, of those inside the interval
///
/// (the candidates of one length have the same leading digit: a power of ten in the interval
/// is a multiple of 100 there), the even one at an exact tie, as Ryū and numpy break it. Only
/// divisions by the constants 10 and 100: no loop, no division by a variable.
fn shortest_exact(x: f32) -> Option<f64> {
    let bits = x.to_bits() & 0x7FFF_FFFF;
    let biased = (bits >> 23) as i32;
    // Below 2⁻¹⁹, 5ᵏ no longer fits beside the numerators in u64; from 2²⁵ (e ≥ 2) the
    // interval is no longer a fraction over a power of two.
    if !(GRID_FROM..GRID_FROM + GRID.len() as i32).contains(&biased) {
        return None;
    }
    let fraction = bits & 0x7F_FFFF;
    let m = u64::from(fraction | 0x80_0000);
    let e = biased - 150;
    let inclusive = m % 2 == 0;
    let low = 4 * m - if fraction == 0 { 1 } else { 2 };
    let k = i32::from(GRID[(biased - GRID_FROM) as usize]);
    let p = *POW5.get(usize::try_from(k).ok()?)?;
    // The interval times 10ᵏ is (numerator · 5ᵏ) / 2^shift, x·10ᵏ = y / 2^shift.
    let shift = u32::try_from(2 - e - k).ok().filter(|&s| s > 0 && s < 40)?;
    let (lo, hi, y) = (low * p, (4 * m + 2) * p, 4 * m * p);
    let below = |n: u64| n >> shift;
    let (a, b) = if inclusive {
        (
            below(lo) + u64::from(lo & ((1 << shift) - 1) != 0),
            below(hi),
        )
    } else {
        (below(lo) + 1, below(hi - 1))
    };
    // a..=b hold x·10ᵏ's neighbours, below 2²⁸: u32 (a 64-bit division is several times as
    // slow in wasm).
    let (a, b) = (u32::try_from(a).ok()?, u32::try_from(b).ok()?);
    if a > b {
        return None;
    }
    // Of the grid points n and n + 1 (in steps of `unit` = 1 or 10 grid steps), the nearer to
    // y, the even one at an exact tie: y against their midpoint (n + ½)·unit·2^shift.
    let nearer = |n: u32, unit: u32| {
        let mid = u64::from(2 * n * unit + unit) << (shift - 1);
        match y.cmp(&mid) {
            std::cmp::Ordering::Less => n,
            std::cmp::Ordering::Greater => n + 1,
            std::cmp::Ordering::Equal => n + n % 2,
        }
    };
    let (c, k) = if (b / 100) * 100 >= a {
        (b / 100, k - 2)
    } else if a.div_ceil(10) <= b / 10 {
        let (first, last) = (a.div_ceil(10), b / 10);
        (
            if first == last {
                first
            } else {
                nearer(first, 10)
            },
            k - 1,
        )
    } else {
        let f = u32::try_from(below(y)).ok()?;
        let c = nearer(f, 1);
        // One of ⌊y⌋ and ⌊y⌋ + 1 is inside: the interval holds y and an integer.
        let c = if (a..=b).contains(&c) {
            c
        } else if c == f {
            f + 1
        } else {
            f
        };
        (c, k)
    };
    // c < 2²⁸, so c·10⁻ᵏ is one correctly rounded operation on exact operands.
    let v = scaled(f64::from(c), k);
    Some(if x < 0.0 { -v } else { v })
}

/// The biased f32 exponent of [`GRID`]'s first entry (2⁻¹⁹).
const GRID_FROM: i32 = 108;

/// For each biased exponent from [`GRID_FROM`] (e = biased − 150, from −42 to 1), the grid
/// [`shortest_exact`] starts on: the smallest k with 10⁻ᵏ ≤ ¾·2ᵉ, that is 3·10ᵏ ≥ 2²⁻ᵉ.
const GRID: [u8; 44] = grid();

const fn grid() -> [u8; 44] {
    let mut t = [0u8; 44];
    let mut i = 0;
    while i < t.len() {
        let e = i as i32 + GRID_FROM - 150;
        let need = 1u64 << (2 - e);
        let (mut k, mut p) = (0u8, 3u64);
        while p < need {
            p *= 10;
            k += 1;
        }
        t[i] = k;
        i += 1;
    }
    t
}

/// `[-]digits[.digits][e[-]digits]` as the nearest f64, when Clinger's fast path is exact
/// (fewer than 16 digits, a decimal exponent within ±22); `None` otherwise.
fn decimal_fast_path(s: &[u8]) -> Option<f64> {
    let (neg, mut s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    let (mut m, mut digits, mut exp) = (0u64, 0u32, 0i32);
    let mut seen_point = false;
    while let Some((&c, rest)) = s.split_first() {
        match c {
            b'0'..=b'9' => {
                m = m * 10 + u64::from(c - b'0');
                digits += 1;
                if digits > 15 {
                    return None;
                }
                if seen_point {
                    exp -= 1;
                }
            }
            b'.' if !seen_point => seen_point = true,
            b'e' | b'E' => {
                let e: i32 = std::str::from_utf8(rest).ok()?.parse().ok()?;
                exp = exp.checked_add(e)?;
                s = &[];
                break;
            }
            _ => return None,
        }
        s = rest;
    }
    if digits == 0 || !s.is_empty() {
        return None;
    }
    if exp.unsigned_abs() as usize >= POW10.len() {
        return None;
    }
    let v = scaled(m as f64, -exp);
    Some(if neg { -v } else { v })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bit patterns [`shortest_exact`] takes: 2⁻¹⁹ ≤ |x| < 2²⁵, positive.
    const EXACT: std::ops::Range<u32> = 0x3600_0000..0x4C00_0000;

    /// The integer search gives Ryū's decimal on every 97th bit pattern of the magnitudes it
    /// takes, both signs, and decides every one of them; outside them it declines.
    #[test]
    fn exact_search_gives_ryus_decimal() {
        let mut n = 0u64;
        for bits in EXACT.step_by(97).chain([EXACT.end - 1]) {
            for x in [f32::from_bits(bits), -f32::from_bits(bits)] {
                n += 1;
                let d = shortest_exact(x).unwrap_or_else(|| panic!("{x:e} undecided"));
                assert_eq!(d.to_bits(), via_ryu(x).to_bits(), "{x:e}");
            }
        }
        assert!(n > 3_900_000, "{n} values");
        for x in [
            1002.97_f32,
            0.1,
            -9.80665,
            101_325.0,
            35.5,
            1.0,
            0.25,
            5000.0,
            3.0e7,
            1.0e-5,
        ] {
            assert_eq!(shortest_exact(x), Some(via_ryu(x)), "{x:e}");
        }
        // Exact ties of two shortest decimals go to the even one, as Ryū breaks them:
        // 5.97265625 lies halfway between 5.9726562 and 5.9726563.
        assert_eq!(
            shortest_exact(f32::from_bits(0x40BF_2000)),
            Some(5.972_656_2)
        );
        let below = f32::from_bits(EXACT.start - 1);
        let above = f32::from_bits(EXACT.end);
        assert_eq!((shortest_exact(below), shortest_exact(above)), (None, None));
    }

    /// [`exact_search_gives_ryus_decimal`] on every f32 it takes, both signs (run by hand, with
    /// `--release`: the test profile leaves Ryū unoptimised).
    #[test]
    #[ignore]
    fn exact_search_gives_ryus_decimal_everywhere() {
        for bits in EXACT {
            for x in [f32::from_bits(bits), -f32::from_bits(bits)] {
                let d = shortest_exact(x).unwrap_or_else(|| panic!("{x:e} undecided"));
                assert_eq!(d.to_bits(), via_ryu(x).to_bits(), "{x:e}");
            }
        }
    }

    #[test]
    fn floats_widen_as_written() {
        assert_eq!(f32_as_written(1002.97), 1002.97);
        assert_eq!(f32_as_written(0.1), 0.1);
        assert_eq!(f32_as_written(-9.80665), -9.80665);
        assert_eq!(f32_as_written(1e-30), 1e-30);
        assert!(f32_as_written(f32::NAN).is_nan());
    }

    /// The significant digits of a decimal (no sign, point, exponent or leading zeros).
    fn digits(s: &str) -> String {
        let mantissa = s.split(['e', 'E']).next().unwrap_or_default();
        let d: String = mantissa.chars().filter(char::is_ascii_digit).collect();
        d.trim_start_matches('0').trim_end_matches('0').to_owned()
    }

    #[test]
    fn floats_widen_as_numpy_writes_them() {
        // numpy 2.4's `str(numpy.float32(x))` (what ulog2csv writes) of an exact tie between two
        // 8-digit decimals: the even one. The standard library's formatter writes 5.9726563.
        // 5.97265625 exactly, halfway between 5.9726562 and 5.9726563.
        assert_eq!(f32_as_written(f32::from_bits(0x40BF_2000)), 5.972_656_2);
        // Every 997th bit pattern (all exponents, both signs, subnormals included), then the
        // ends, against the standard library's shortest decimal (Grisu, Dragon fallback) read
        // back by its parser: equal, except at an exact tie of two shortest decimals, which
        // numpy (Dragon4) and Ryū break to even and the standard library does not.
        let (mut n, mut ties) = (0, 0);
        for bits in (0..u32::MAX)
            .step_by(997)
            .chain([1, 0x007F_FFFF, 0x0080_0000, 0x7F7F_FFFF])
        {
            let x = f32::from_bits(bits);
            if !x.is_finite() || x == 0.0 {
                continue;
            }
            n += 1;
            let std = format!("{x:e}");
            let fast = f32_as_written(x);
            if fast.to_bits() == std.parse::<f64>().map(f64::to_bits).unwrap_or(0) {
                continue;
            }
            let ryu = ryu::Buffer::new().format_finite(x).to_owned();
            let (a, b) = (digits(&ryu), digits(&std));
            let last = |d: &str| d.bytes().last().map_or(0, |c| c - b'0');
            let (la, lb) = (last(&a), last(&b));
            assert!(
                a.len() == b.len()
                    && a[..a.len() - 1] == b[..b.len() - 1]
                    && la.abs_diff(lb) == 1
                    && la % 2 == 0,
                "{x:e}: {ryu} vs {std}"
            );
            ties += 1;
        }
        assert!(n > 4_000_000 && ties < n / 100, "{n} values, {ties} ties");
    }
}
