//! Hierarchical z: the nearest and farthest depth of a tile, the bounds that let whole
//! triangles and query boxes be rejected (or accepted) per tile. Refreshed often, so it
//! has an AVX2 kernel beside its scalar twin (the compiler does not vectorise the
//! scalar fold on baseline x86-64).

/// The scalar twin of [`depth_range`].
pub fn depth_range_scalar(depth: &[f32]) -> (f32, f32) {
    depth.iter().fold((f32::INFINITY, 0.0), |(lo, hi), &d| (lo.min(d), hi.max(d)))
}

/// The scalar twin of [`farthest`].
pub fn farthest_scalar(depth: &[f32], clear: f32) -> f32 {
    let mut hi = 0.0f32;
    for &d in depth {
        if d == clear {
            return clear;
        }
        hi = hi.max(d);
    }
    hi
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    pub unsafe fn farthest(depth: &[f32], clear: f32) -> f32 {
        // No depth exceeds `clear`, so the maximum reaches it exactly when a sample is
        // at it: tested once per 64 samples, not per load.
        let (mut hi, target) = ([_mm256_setzero_ps(); 2], _mm256_set1_ps(clear));
        let runs = depth.chunks_exact(64);
        let rest = super::farthest_scalar(runs.remainder(), clear);
        if rest == clear {
            return clear;
        }
        for run in runs {
            let p = run.as_ptr();
            for k in (0..8).step_by(2) {
                hi[0] = _mm256_max_ps(hi[0], _mm256_loadu_ps(p.add(8 * k)));
                hi[1] = _mm256_max_ps(hi[1], _mm256_loadu_ps(p.add(8 * k + 8)));
            }
            if _mm256_movemask_ps(_mm256_cmp_ps(_mm256_max_ps(hi[0], hi[1]), target, _CMP_EQ_OQ)) != 0 {
                return clear;
            }
        }
        let mut h = [0f32; 8];
        _mm256_storeu_ps(h.as_mut_ptr(), _mm256_max_ps(hi[0], hi[1]));
        h.iter().fold(rest, |a, &b| a.max(b))
    }

    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    pub unsafe fn depth_range(depth: &[f32]) -> (f32, f32) {
        let (mut lo, mut hi) = (_mm256_set1_ps(f32::INFINITY), _mm256_setzero_ps());
        let chunks = depth.chunks_exact(8);
        let rest = super::depth_range_scalar(chunks.remainder());
        for c in chunks {
            let v = _mm256_loadu_ps(c.as_ptr());
            lo = _mm256_min_ps(lo, v);
            hi = _mm256_max_ps(hi, v);
        }
        let (mut l, mut h) = ([0f32; 8], [0f32; 8]);
        _mm256_storeu_ps(l.as_mut_ptr(), lo);
        _mm256_storeu_ps(h.as_mut_ptr(), hi);
        let near = l.iter().fold(rest.0, |a, &b| a.min(b));
        (near, h.iter().fold(rest.1, |a, &b| a.max(b)))
    }
}

/// The nearest and farthest of `depth` (`(∞, 0)` when empty); depths are never NaN.
pub fn depth_range(depth: &[f32]) -> (f32, f32) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above.
        return unsafe { avx2::depth_range(depth) };
    }
    depth_range_scalar(depth)
}

/// The farthest of `depth` (0 when empty), where no depth exceeds `clear`: the scan stops
/// soon after the first sample still at `clear`, which a tile not yet covered has early.
pub fn farthest(depth: &[f32], clear: f32) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above.
        return unsafe { avx2::farthest(depth, clear) };
    }
    farthest_scalar(depth, clear)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vector_kernel_matches_its_scalar_twin() {
        let mut seed = 5u32;
        // Lengths beyond a few runs of 64 too, where the vector kernel tests per run.
        for len in (0..100usize).chain([128, 191, 256, 300]) {
            let v: Vec<f32> = (0..len)
                .map(|_| {
                    seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
                    (seed >> 8) as f32 / (1 << 24) as f32
                })
                .collect();
            assert_eq!(depth_range(&v), depth_range_scalar(&v), "length {len}");
            assert_eq!(farthest(&v, 1.0), farthest_scalar(&v, 1.0), "length {len}");
            assert_eq!(farthest(&v, 1.0), depth_range_scalar(&v).1, "length {len}");
            for at in [0, len / 2, len.saturating_sub(1)] {
                let mut cleared = v.clone();
                if let Some(d) = cleared.get_mut(at) {
                    *d = 1.0;
                    assert_eq!(farthest(&cleared, 1.0), 1.0, "length {len}, clear at {at}");
                    assert_eq!(farthest_scalar(&cleared, 1.0), 1.0, "length {len}, clear at {at}");
                }
            }
        }
    }
}
