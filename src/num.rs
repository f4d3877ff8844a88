//! Numbers as text: the shortest decimal that reads back to the same f64, with an
//! exponent where that is clearly shorter (`1e-20`, not twenty zeros; `0.25`, not
//! `2.5e-1`; `0.002`, not `2e-3`).

/// Formats `x` as its shortest round-trip text; NaN as `NaN`, infinities as `inf`/`-inf`.
pub fn fmt(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    // Both forms print the shortest digits that read back exactly.
    let plain = format!("{x}");
    let exp = format!("{x:e}");
    // An exponent only when it saves more than two characters: 0.002 stays as it is.
    if exp.len() + 2 < plain.len() {
        exp
    } else {
        plain
    }
}

/// `x` rounded to `digits` significant digits, as [`fmt`] writes it (for messages:
/// `20.1`, not `20.099999999999998`).
pub fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() || x == 0.0 {
        return fmt(x);
    }
    let r: f64 = format!("{:.*e}", digits.saturating_sub(1), x).parse().unwrap_or(x);
    fmt(r)
}

#[cfg(test)]
mod tests {
    use super::{fmt, sig};

    #[test]
    fn shortest_round_trip_with_an_exponent_where_shorter() {
        assert_eq!(fmt(f64::EPSILON), "2.220446049250313e-16");
        assert_eq!(fmt(1e300), "1e300");
        assert_eq!(fmt(0.25), "0.25");
        assert_eq!(fmt(1.0), "1");
        assert_eq!(fmt(-0.001), "-0.001");
        assert_eq!(fmt(0.0001), "0.0001");
        assert_eq!(fmt(0.00001), "1e-5");
        assert_eq!(fmt(0.002), "0.002");
        assert_eq!(sig(20.099999999999998, 10), "20.1");
        assert_eq!(sig(3.0235542368980794e-15, 4), "3.024e-15");
        assert_eq!(fmt(123456.0), "123456");
        assert_eq!(fmt(f64::NAN), "NaN");
        for x in [0.1, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 5e-324, f64::MAX, 31.5, 0.0015] {
            assert_eq!(fmt(x).parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x}");
        }
    }
}
