//! How the explorer writes numbers.

/// `x` with about three significant digits, without an exponent in 0.001..1e6.
pub fn three_digits(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{x:.2e}")
    } else {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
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
    }
}
