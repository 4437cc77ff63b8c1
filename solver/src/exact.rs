//! [`ExactSum`]: the exact sum of `f64` values, rounded once at the end, so the
//! result is the same whatever order the values come in and however they are
//! split into partial sums (threads, MPI ranks, chunks). The energies and
//! works of a step are summed this way: an element's or a node's share is then
//! the same number wherever it is computed, and the totals have the same bits
//! on any partition (issue "scale-out": one rank or many).
//!
//! A value `m 2^e` (`m` its 53-bit integer significand) is added as integer
//! digits into 32-bit limbs of a fixed-point number that spans every finite
//! `f64`, from `2^-1074` up, each limb an `i64` so carries can wait: 2^30
//! additions between carry passes leave room to spare. Rounding to nearest,
//! ties to even, happens once, in [`ExactSum::value`].

/// Limbs of 32 bits: 2098 bits of finite doubles, 84 for a shifted significand,
/// and headroom for the carries of the top limb.
pub const LIMBS: usize = 68;
/// Additions (or merged partial sums' worth of them) between carry passes.
const CARRY_EVERY: u32 = 1 << 30;

/// An exact, order-independent sum of `f64` values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactSum {
    /// The sum of the finite values: `sum limbs[i] 2^(32 i - 1074)`.
    limbs: [i64; LIMBS],
    /// Additions since the last carry pass.
    pending: u32,
    /// Infinities and NaNs seen: 0, or their plain sum (itself order-independent:
    /// `inf`, `-inf` or NaN).
    special: f64,
}

impl Default for ExactSum {
    fn default() -> Self {
        ExactSum { limbs: [0; LIMBS], pending: 0, special: 0.0 }
    }
}

impl ExactSum {
    /// An empty sum (0).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `x` exactly.
    #[inline]
    pub fn add(&mut self, x: f64) {
        if x == 0.0 {
            return;
        }
        if !x.is_finite() {
            self.special += x;
            return;
        }
        let bits = x.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as i64;
        let fraction = bits & ((1 << 52) - 1);
        // x = significand 2^(position - 1074), position >= 0.
        let (significand, position) = if exponent == 0 { (fraction, 0) } else { (fraction | 1 << 52, exponent - 1) };
        let (q, r) = ((position / 32) as usize, position % 32);
        let wide = (significand as u128) << r;
        let sign = if bits >> 63 == 1 { -1 } else { 1 };
        for k in 0..3 {
            self.limbs[q + k] += sign * ((wide >> (32 * k)) as u64 & 0xffff_ffff) as i64;
        }
        self.pending += 1;
        if self.pending >= CARRY_EVERY {
            self.carry();
        }
    }

    /// Adds another partial sum.
    pub fn merge(&mut self, other: &ExactSum) {
        if self.pending.saturating_add(other.pending) >= CARRY_EVERY {
            self.carry();
        }
        for (a, b) in self.limbs.iter_mut().zip(&other.limbs) {
            *a += b;
        }
        // A carried limb counts as one addition; `other`'s may not be carried.
        self.pending += other.pending.max(1);
        self.special += other.special;
    }

    /// Carries so every limb but the top one is in `[0, 2^32)`; the top one
    /// takes the sign.
    fn carry(&mut self) {
        for i in 0..LIMBS - 1 {
            let c = self.limbs[i] >> 32;
            self.limbs[i] -= c << 32;
            self.limbs[i + 1] += c;
        }
        self.pending = 1;
    }

    /// The limbs with carries done, for summing partial sums elsewhere (an MPI
    /// reduction adds them as integers; [`Self::from_limbs`] takes the result).
    /// Each is below `2^32` in magnitude, so up to `2^30` of them add without
    /// overflow. The infinities and NaNs are apart: [`Self::special`].
    pub fn limbs(&self) -> [i64; LIMBS] {
        let mut s = *self;
        s.carry();
        s.limbs
    }

    /// The sum of partial sums whose [`Self::limbs`] were added limb by limb,
    /// and whose [`Self::special`] values were added.
    pub fn from_limbs(limbs: [i64; LIMBS], special: f64) -> Self {
        ExactSum { limbs, pending: CARRY_EVERY - 1, special }
    }

    /// The infinities and NaNs added (0 when there were none).
    pub fn special(&self) -> f64 {
        self.special
    }

    /// The sum, correctly rounded (to nearest, ties to even); `inf` past the
    /// largest double, NaN or an infinity if one was added. An empty or
    /// cancelling sum is `+0`.
    pub fn value(&self) -> f64 {
        if self.special != 0.0 {
            return self.special;
        }
        let mut s = *self;
        s.carry();
        let negative = s.limbs[LIMBS - 1] < 0;
        if negative {
            for l in &mut s.limbs {
                *l = -*l;
            }
            s.carry();
        }
        let Some(top) = s.limbs.iter().rposition(|&l| l != 0) else {
            return 0.0;
        };
        // The top three limbs (below the lowest, a sticky bit), as
        // `wide 2^(32 (top - 2) - 1074)`.
        let limb = |i: isize| if i >= 0 { s.limbs[i as usize] as u128 } else { 0 };
        let t = top as isize;
        let wide = limb(t) << 64 | limb(t - 1) << 32 | limb(t - 2);
        let sticky = t >= 3 && s.limbs[..top - 2].iter().any(|&l| l != 0);
        let mut scale = 32 * (t as i64 - 2) - 1074;
        let bits = 128 - wide.leading_zeros() as i64;
        let mut significand = if bits > 53 {
            let shift = bits - 53;
            let kept = wide >> shift;
            let rest = wide & ((1u128 << shift) - 1);
            let half = 1u128 << (shift - 1);
            scale += shift;
            let up = rest > half || (rest == half && (sticky || kept & 1 == 1));
            kept + u128::from(up)
        } else {
            wide
        };
        if significand >> 53 != 0 {
            significand >>= 1;
            scale += 1;
        }
        let magnitude = compose(significand as u64, scale);
        if negative { -magnitude } else { magnitude }
    }
}

/// `significand 2^scale` for a significand below `2^53` that makes the value
/// exact in `f64` when it is below the normal range (the sum of multiples of
/// `2^-1074` is one), `inf` past the largest double.
fn compose(significand: u64, scale: i64) -> f64 {
    debug_assert!(significand != 0 && significand >> 53 == 0);
    // Normalise to exactly 53 bits.
    let lead = 63 - significand.leading_zeros() as i64;
    let (m, e) = (significand << (52 - lead), scale - (52 - lead));
    // value = m 2^e with m in [2^52, 2^53): biased exponent e + 52 + 1023.
    let biased = e + 52 + 1023;
    if biased >= 0x7ff {
        f64::INFINITY
    } else if biased >= 1 {
        f64::from_bits((biased as u64) << 52 | (m & ((1 << 52) - 1)))
    } else {
        // Subnormal: m 2^e = (m >> (1 - biased)) 2^-1074, exactly.
        f64::from_bits(m >> (1 - biased))
    }
}

/// The exact sum of `values`, rounded once.
pub fn exact_sum(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut s = ExactSum::new();
    values.into_iter().for_each(|x| s.add(x));
    s.value()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64: reproducible pseudo-random bits.
    fn rng(seed: u64) -> impl FnMut() -> u64 {
        let mut state = seed;
        move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
    }

    #[test]
    fn cancellation_is_exact_in_any_order() {
        for v in [[1e16, 1.0, -1e16], [1.0, -1e16, 1e16], [-1e16, 1e16, 1.0]] {
            assert_eq!(exact_sum(v), 1.0);
        }
        assert_eq!(exact_sum([1e308, 1e308, -1e308, -1e308, 0.5]), 0.5);
        // The doubles 0.1 + 0.2 exceed the double 0.3 by exactly 2^-55.
        assert_eq!(exact_sum([0.1, 0.2, -0.3]), 2f64.powi(-55));
        assert_eq!(exact_sum([]), 0.0);
        assert_eq!(exact_sum([2.5, -2.5]).to_bits(), 0.0f64.to_bits());
    }

    /// Integers times a power of two sum exactly in `i128`; Rust's `i128 as
    /// f64` rounds to nearest, ties to even, so it is the reference.
    #[test]
    fn agrees_with_integer_arithmetic_and_rounds_to_nearest_even() {
        let mut next = rng(7);
        for case in 0..200 {
            let n = 1 + (next() % 300) as usize;
            let shift = (next() % 64) as i32 - 40;
            let ints: Vec<i64> = (0..n).map(|_| (next() >> 4) as i64 - (1 << 59)).collect();
            let scale = 2f64.powi(shift);
            let exact: i128 = ints.iter().map(|&i| i as i128).sum();
            let expected = exact as f64 * scale;
            let got = exact_sum(ints.iter().map(|&i| i as f64 * scale));
            // i64 values up to 2^59 are not all doubles: sum the doubles' values.
            let exact_f: i128 = ints.iter().map(|&i| (i as f64) as i128).sum();
            let expected_f = exact_f as f64 * scale;
            assert_eq!(got.to_bits(), expected_f.to_bits(), "case {case}: {got:e} vs {expected_f:e} ({expected:e})");
        }
        // Ties: 2^53 + 1 is halfway between 2^53 and 2^53 + 2, and goes to even.
        assert_eq!(exact_sum([9007199254740992.0, 1.0]), 9007199254740992.0);
        assert_eq!(exact_sum([9007199254740994.0, 1.0]), 9007199254740996.0);
        // A sticky bit far below breaks the tie upwards.
        assert_eq!(exact_sum([9007199254740992.0, 1.0, 1e-300]), 9007199254740994.0);
        assert_eq!(exact_sum([-9007199254740992.0, -1.0, -1e-300]), -9007199254740994.0);
    }

    #[test]
    fn order_and_splitting_do_not_change_the_bits() {
        let mut next = rng(11);
        let values: Vec<f64> = (0..5000)
            .map(|_| {
                let m = (next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                m * 2f64.powi((next() % 120) as i32 - 60)
            })
            .collect();
        let whole = exact_sum(values.iter().copied());
        let mut shuffled = values.clone();
        for i in (1..shuffled.len()).rev() {
            shuffled.swap(i, (next() % (i as u64 + 1)) as usize);
        }
        assert_eq!(exact_sum(shuffled.iter().copied()).to_bits(), whole.to_bits());
        // Partial sums of three unequal pieces, merged, and through the limbs.
        let (mut a, mut b, mut c) = (ExactSum::new(), ExactSum::new(), ExactSum::new());
        for (i, &x) in shuffled.iter().enumerate() {
            [&mut a, &mut b, &mut c][i % 7 % 3].add(x);
        }
        let mut merged = c;
        merged.merge(&a);
        merged.merge(&b);
        assert_eq!(merged.value().to_bits(), whole.to_bits());
        let mut limbs = [0i64; LIMBS];
        for part in [&a, &b, &c] {
            for (l, p) in limbs.iter_mut().zip(part.limbs()) {
                *l += p;
            }
        }
        assert_eq!(ExactSum::from_limbs(limbs, 0.0).value().to_bits(), whole.to_bits());
        // A plain sum in another order differs in the last bits: the point.
        let naive: f64 = values.iter().sum();
        assert!((naive - whole).abs() <= 1e-12 * values.iter().map(|x| x.abs()).sum::<f64>());
    }

    #[test]
    fn extremes_subnormals_and_specials() {
        let tiny = f64::from_bits(1);
        assert_eq!(exact_sum([tiny, tiny]), f64::from_bits(2));
        assert_eq!(exact_sum([f64::MIN_POSITIVE, -tiny]), f64::MIN_POSITIVE - tiny);
        assert_eq!(exact_sum([f64::MAX, f64::MAX]), f64::INFINITY);
        assert_eq!(exact_sum([f64::MAX, f64::MAX, -f64::MAX]), f64::MAX);
        assert_eq!(exact_sum([-f64::MAX, -f64::MAX]), f64::NEG_INFINITY);
        assert_eq!(exact_sum([1.0, f64::INFINITY]), f64::INFINITY);
        assert!(exact_sum([f64::INFINITY, 1.0, f64::NEG_INFINITY]).is_nan());
        assert!(exact_sum([f64::NAN, 1.0]).is_nan());
        // A long run of equal values crosses the carry passes.
        let mut s = ExactSum::new();
        for _ in 0..100_000 {
            s.add(0.1);
        }
        // 0.1 is 3602879701896397 2^-55: the exact sum, rounded once.
        assert_eq!(0.1f64.to_bits(), (3602879701896397.0 * 2f64.powi(-55)).to_bits());
        assert_eq!(s.value(), (3602879701896397i128 * 100_000) as f64 * 2f64.powi(-55));
        assert_eq!(s.value(), 10000.0);
    }
}
