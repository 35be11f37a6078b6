//! A log's `float` fields widened to f64 as a CSV export of the log writes them.

/// An `f32` as the f64 its shortest decimal is (what a CSV export that prints the float32
/// holds: `ulog2csv` writes `str(numpy.float32)`), so both paths give the same numbers.
///
/// The shortest decimal is the one Ryū writes (numpy's Dragon4 writes the same): the decimal
/// with the fewest significant digits that reads back as `x`, the nearest to `x` of those. A log
/// holds millions of floats, so it is found in f64 arithmetic ([`shortest_scaled`]) for the
/// magnitudes a sensor logs, and only the rest go through Ryū's digits read back
/// ([`via_ryu`]).
pub(crate) fn f32_as_written(x: f32) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return f64::from(x);
    }
    shortest_scaled(x).unwrap_or_else(|| via_ryu(x))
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

/// Whether the decimal `c`·10⁻ᵏ reads back as `v` (= |x|, x an f32): `Some(Some(its f64))` or
/// `Some(None)`; `None` when its f64 is a rounded value that falls exactly halfway between two
/// f32, where rounding twice (decimal → f64 → f32) could differ from rounding once.
fn reads_back(c: f64, k: i32, v: f32) -> Option<Option<f64>> {
    let d = scaled(c, k);
    // An f32 halfway point, in f64: the 29 bits below the f32's last bit are 1 then 28 zeros.
    // It is the decimal itself when the scaling was exact: an integer below 2⁵³ (k ≤ 0), or
    // c/10ᵏ with 5ᵏ dividing c (a binary fraction of fewer bits than c).
    if d.to_bits() & 0x1FFF_FFFF == 0x1000_0000 {
        let exact = if k <= 0 {
            d < 9.0e15
        } else {
            5u64.checked_pow(k.unsigned_abs())
                .is_some_and(|p| (c as u64) % p == 0)
        };
        if !exact {
            return None;
        }
    }
    Some((d as f32 == v).then_some(d))
}

/// The f64 of `x`'s shortest decimal, for 1e-12 ≤ |x| < 1e12; `None` outside, or in the rare
/// case this arithmetic cannot decide (a near tie between two candidates, a halfway point).
///
/// The decimals of a grid 10⁻ᵏ are the integers `c` times 10⁻ᵏ; each grid holds the coarser
/// ones, so if a grid has a decimal that reads back as `x` (one inside `x`'s rounding
/// interval), every finer one does. The shortest decimal lies on the coarsest such grid, and
/// is the nearer of the two grid points around `x`, ⌊y⌋ and ⌊y⌋ + 1 with y = |x|·10ᵏ (or the
/// other, when the nearer is outside the interval: the interval is lopsided at a power of
/// two). The search starts at a grid finer than the interval is long (a sure hit; finer still
/// if not), then coarsens while a grid still hits.
fn shortest_scaled(x: f32) -> Option<f64> {
    let v = x.abs();
    let w = f64::from(v);
    if !(1e-12..1e12).contains(&w) {
        return None;
    }
    // x's ulp is 2^q; its rounding interval is at least ¾ of it long, so a grid 10⁻ᵏ with
    // 10⁻ᵏ ≤ ¾·2^q hits: k ≥ 0.125 − q·log10(2).
    let q = ((v.to_bits() >> 23) & 0xFF) as i32 - 150;
    let mut k = (0.125 - f64::from(q) * std::f64::consts::LOG10_2).ceil() as i32;
    let hit = |k: i32| -> Option<Option<f64>> {
        if k.unsigned_abs() > 22 {
            return None;
        }
        // |x|·10ᵏ, one correctly rounded operation as a grid point's value is.
        let y = scaled(w, -k);
        let f = y.floor();
        if f >= 9.0e15 {
            return None;
        }
        let below = y - f;
        let (near, far) = if below < 0.5 {
            (f, f + 1.0)
        } else {
            (f + 1.0, f)
        };
        if let Some(d) = reads_back(near, k, v)? {
            // Both read back and y is too near their midpoint to say which is nearer: y is off
            // by at most 2⁻⁵³ of itself (one rounding), 1e-15 of it leaves a margin of 9.
            if (below - 0.5).abs() <= y * 1e-15 && reads_back(far, k, v)?.is_some() {
                // An exact tie (y is exact when 10ᵏ has at most 12 factors of 5: with x's 24
                // bits that is under 2⁵³) goes to the even one, as Ryū and numpy break it.
                if (0..=12).contains(&k) && below == 0.5 {
                    let even = if f % 2.0 == 0.0 { f } else { f + 1.0 };
                    return Some(Some(scaled(even, k)));
                }
                return None;
            }
            return Some(Some(d));
        }
        reads_back(far, k, v)
    };
    let mut best = loop {
        match hit(k)? {
            Some(d) => break d,
            None if k < 22 => k += 1,
            None => return None,
        }
    };
    while let Some(d) = hit(k - 1)? {
        best = d;
        k -= 1;
    }
    Some(if x < 0.0 { -best } else { best })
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

    /// The f64 arithmetic gives Ryū's decimal, on every 97th bit pattern of the magnitudes it
    /// takes (both signs, every exponent from 1e-12 to 1e12), and it takes the values a sensor
    /// logs (Ryū is left for the rare undecided case).
    #[test]
    fn scaled_search_gives_ryus_decimal() {
        let (mut n, mut undecided) = (0u64, 0u64);
        for bits in (0x2B8C_BCCC_u32..0x5368_D4A5).step_by(97) {
            for x in [f32::from_bits(bits), -f32::from_bits(bits)] {
                n += 1;
                match shortest_scaled(x) {
                    Some(d) => assert_eq!(d.to_bits(), via_ryu(x).to_bits(), "{x:e}"),
                    None => undecided += 1,
                }
            }
        }
        assert!(
            n > 13_000_000 && undecided < n / 100_000,
            "{n} values, {undecided} left to Ryū"
        );
        for x in [
            1002.97_f32,
            0.1,
            -9.80665,
            101_325.0,
            35.5,
            1.0,
            0.25,
            5000.0,
            1.5e-12,
            9.9e11,
        ] {
            assert_eq!(shortest_scaled(x), Some(via_ryu(x)), "{x:e}");
        }
        assert_eq!(shortest_scaled(1e-13), None);
        assert_eq!(shortest_scaled(1e13), None);
    }

    /// [`scaled_search_gives_ryus_decimal`] on every f32 (run by hand, with `--release`: the
    /// test profile leaves Ryū unoptimised).
    #[test]
    #[ignore]
    fn scaled_search_gives_ryus_decimal_everywhere() {
        let mut undecided = 0u64;
        for bits in 0..=u32::MAX {
            let x = f32::from_bits(bits);
            if !x.is_finite() || x == 0.0 {
                continue;
            }
            match shortest_scaled(x) {
                Some(d) => assert_eq!(d.to_bits(), via_ryu(x).to_bits(), "{x:e}"),
                None => undecided += 1,
            }
        }
        println!("{undecided} values left to Ryū");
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
