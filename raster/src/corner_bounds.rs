//! The query boxes' corners as hierarchical z's rectangle test reads them
//! (`Rasterizer::hidden_by_tile_bounds`): every corner transformed to clip space
//! ([`Aabb::clip_corners`]' sums), and from them the least and greatest normalised device
//! coordinates, the least clip coordinates and whether every coordinate is finite.
//!
//! Every query runs this, eight corners a box, each with a division of four lanes. glam's
//! own vector code is off (its `scalar-math` feature, so that figures do not depend on the
//! CPU's architecture), which makes that division four, so on x86-64 the loop runs in SSE
//! lanes (part of the architecture's baseline, nothing to detect; the corners from
//! `aabb::lanes`) beside its scalar twin: the same IEEE products, sums, quotients
//! and compares, lane by lane.

use crate::Aabb;
use glam::{Mat4, Vec4};

/// The bounds of a query's corners.
#[derive(Clone, Copy, Debug)]
pub struct CornerBounds {
    /// Every coordinate of every corner is finite.
    pub finite: bool,
    /// The least clip-space coordinates (meaningful where `finite`).
    pub clip_lo: Vec4,
    /// The least and greatest coordinates divided by w. Meaningful where `finite` and
    /// `clip_lo.w > 0`, the only case the rectangle test reads them: then no quotient is
    /// NaN, and the twins' minima and maxima agree (they differ in which operand a NaN
    /// lane returns, and may differ in the sign of a zero, which the rectangle test's
    /// arithmetic does not tell apart).
    pub lo: Vec4,
    pub hi: Vec4,
}

/// The bounds of the corners of `boxes` transformed by `m` (`view_proj`).
pub fn corner_bounds(boxes: &[Aabb], m: &Mat4) -> CornerBounds {
    // SAFETY: SSE is part of x86-64's baseline.
    #[cfg(target_arch = "x86_64")]
    return unsafe { sse::corner_bounds(boxes, m) };
    #[cfg(not(target_arch = "x86_64"))]
    return corner_bounds_scalar(boxes, m);
}

/// The scalar twin of [`corner_bounds`].
pub fn corner_bounds_scalar(boxes: &[Aabb], m: &Mat4) -> CornerBounds {
    let (mut lo, mut hi) = (Vec4::splat(f32::INFINITY), Vec4::splat(f32::NEG_INFINITY));
    // p · 0 is ±0 for a finite lane and NaN otherwise, and a sum keeps a NaN.
    let (mut clip_lo, mut not_finite) = (Vec4::splat(f32::INFINITY), Vec4::ZERO);
    for b in boxes {
        for p in b.clip_corners_scalar(m) {
            not_finite += p * 0.0;
            clip_lo = clip_lo.min(p);
            let ndc = p / Vec4::splat(p.w);
            lo = lo.min(ndc);
            hi = hi.max(ndc);
        }
    }
    CornerBounds { finite: not_finite == Vec4::ZERO, clip_lo, lo, hi }
}

#[cfg(target_arch = "x86_64")]
mod sse {
    use super::*;
    use crate::aabb::lanes::{columns, corners, store};
    use std::arch::x86_64::*;

    #[target_feature(enable = "sse")]
    pub fn corner_bounds(boxes: &[Aabb], m: &Mat4) -> CornerBounds {
        let c = columns(m);
        let zero = _mm_setzero_ps();
        let (mut lo, mut hi) = (_mm_set1_ps(f32::INFINITY), _mm_set1_ps(f32::NEG_INFINITY));
        let (mut clip_lo, mut not_finite) = (_mm_set1_ps(f32::INFINITY), zero);
        for b in boxes {
            for p in corners(b, c) {
                not_finite = _mm_add_ps(not_finite, _mm_mul_ps(p, zero));
                clip_lo = _mm_min_ps(clip_lo, p);
                let ndc = _mm_div_ps(p, _mm_shuffle_ps::<0xff>(p, p));
                lo = _mm_min_ps(lo, ndc);
                hi = _mm_max_ps(hi, ndc);
            }
        }
        // Unordered compares are true, so a NaN lane counts as not zero.
        let finite = _mm_movemask_ps(_mm_cmpneq_ps(not_finite, zero)) == 0;
        CornerBounds { finite, clip_lo: store(clip_lo), lo: store(lo), hi: store(hi) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_lanes_match_the_scalar_twin() {
        let mut rng = crate::test_rng::Lcg::new(11);
        let mut next = |scale: f32| (rng.unit() as f32 - 0.5) * scale;
        let (mut read, mut declined) = (0, 0);
        for case in 0..4000 {
            // Perspective-like matrices (w from the depth) and arbitrary ones, boxes
            // in front, around and behind the eye, and some coordinates not finite.
            let mut cols: [f32; 16] = std::array::from_fn(|_| next(4.0));
            if case % 2 == 0 {
                cols[3] = 0.0;
                cols[7] = 0.0;
                cols[11] = -1.0;
                cols[15] = 0.0;
            }
            if case % 97 == 0 {
                cols[case % 16] = [f32::NAN, f32::INFINITY, f32::MAX][case % 3];
            }
            let m = Mat4::from_cols_array(&cols);
            let boxes: Vec<Aabb> = (0..1 + case % 3)
                .map(|_| {
                    let c = Vec3::new(next(20.0), next(20.0), next(20.0) - 10.0);
                    let h = Vec3::new(next(4.0).abs(), next(4.0).abs(), next(4.0).abs());
                    Aabb::new(c - h, c + h)
                })
                .collect();
            let (want, got) = (corner_bounds_scalar(&boxes, &m), corner_bounds(&boxes, &m));
            assert_eq!(want.finite, got.finite, "{m:?} {boxes:?}");
            if !want.finite {
                declined += 1;
                continue;
            }
            assert_eq!(want.clip_lo, got.clip_lo, "{m:?} {boxes:?}");
            if want.clip_lo.w > 0.0 {
                read += 1;
                assert_eq!((want.lo, want.hi), (got.lo, got.hi), "{m:?} {boxes:?}");
            }
        }
        // Both branches of the test were reached.
        assert!(read > 500 && declined > 10, "{read} read, {declined} not finite");
    }
}
