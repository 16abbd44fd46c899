//! Numbers as the files print them.

/// Shortest text that parses back to exactly `x` (Rust's round-trip float
/// formatting): plain decimals for ordinary magnitudes, exponent form for
/// very small or very large ones.
pub fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.05,
            0.1 + 0.2,
            -0.002635084790134526,
            1e-300,
            5e-324,
            1.7976931348623157e308,
            123456.789,
            3e-6,
        ] {
            let s = fmt_f64(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.len() < 30, "{s}");
        }
    }
}
