//! Low-discrepancy numbers shared by the AO kernels (thesis 5.2.1) and the visibility
//! sampling of view cell construction (3.2.1, a 5D Halton sequence).

/// The radical inverse of `i` in `base`: the digits of `i` mirrored about the point.
pub fn radical_inverse(base: u32, mut i: u32) -> f32 {
    let inv = 1.0 / base as f64;
    let (mut f, mut r) = (inv, 0.0f64);
    while i > 0 {
        r += f * (i % base) as f64;
        i /= base;
        f *= inv;
    }
    r as f32
}

/// The first primes, the bases of the Halton dimensions.
pub const PRIMES: [u32; 8] = [2, 3, 5, 7, 11, 13, 17, 19];

/// Point `i` of the `D`-dimensional Halton sequence (D ≤ 8).
pub fn halton<const D: usize>(i: u32) -> [f32; D] {
    std::array::from_fn(|d| radical_inverse(PRIMES[d], i))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radical_inverse_mirrors_digits() {
        assert_eq!(radical_inverse(2, 1), 0.5);
        assert_eq!(radical_inverse(2, 6), 0.375); // 110₂ → 0.011₂
        assert!((radical_inverse(3, 5) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-6); // 12₃ → 0.21₃
        assert_eq!(halton::<3>(1), [0.5, 1.0 / 3.0, 0.2]);
    }
}
