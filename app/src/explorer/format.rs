//! How the explorer writes numbers.

/// `x` with about three significant digits, without an exponent in 0.001..1e6.
pub fn three_digits(x: f64) -> String {
    significant(x, 3)
}

/// `x` with `digits` (at least 1) significant digits, without an exponent in
/// 0.001..1e6 (more digits there for large values: 12345, not 1.23e4).
pub fn significant(x: f64, digits: usize) -> String {
    let a = x.abs();
    let digits = digits.max(1);
    if a == 0.0 {
        "0".into()
    } else if !a.is_finite() {
        x.to_string()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{x:.*e}", digits - 1)
    } else {
        let decimals = (digits as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn three_digits_reads_well_at_every_size() {
        assert_eq!(super::three_digits(0.0), "0");
        assert_eq!(super::three_digits(0.01234), "0.0123");
        assert_eq!(super::three_digits(0.1234), "0.123");
        assert_eq!(super::three_digits(5.678), "5.68");
        assert_eq!(super::three_digits(568.8), "569");
        assert_eq!(super::three_digits(12345.0), "12345");
        assert_eq!(super::three_digits(2.5e-5), "2.50e-5");
        assert_eq!(super::significant(252.34, 4), "252.3");
        assert_eq!(super::significant(0.0030712, 4), "0.003071");
        assert_eq!(super::significant(-3.14159e8, 4), "-3.142e8");
        assert_eq!(super::significant(f64::NAN, 4), "NaN");
    }
}
