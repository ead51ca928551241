//! The inner loop of the rasterizer: one row span of a triangle inside a tile, written
//! without branches so the compiler vectorises it.
//!
//! Each kernel is one `#[inline(always)]` body compiled twice: plainly (the scalar twin,
//! used everywhere and compared against in tests) and inside a function with AVX2
//! enabled, chosen at run time by feature detection. Both compute the same integer edge
//! functions and the same f64 depth expression, so their results are bit-identical.

/// A row span: edge values at its first pixel, their steps per pixel, and the depth
/// plane's slope and row constant (see `Plane::at`).
#[derive(Clone, Copy, Debug)]
pub struct Span {
    pub edges: [i64; 3],
    pub steps: [i64; 3],
    /// x of the first pixel centre.
    pub x: f64,
    pub z_slope: f64,
    pub z_row: f64,
}

/// What a span did: samples covered and samples that passed the depth test.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SpanCount {
    pub covered: u32,
    pub passed: u32,
}

#[inline(always)]
fn depth_body<const IDS: bool>(s: &Span, depth: &mut [f32], ids: &mut [u32], id: u32) -> SpanCount {
    let (mut covered, mut passed) = (0u32, 0u32);
    let [mut e0, mut e1, mut e2] = s.edges;
    let [d0, d1, d2] = s.steps;
    let mut x = s.x;
    for i in 0..depth.len() {
        let inside = (e0 | e1 | e2) >= 0;
        let z = (s.z_slope * x + s.z_row) as f32;
        (e0, e1, e2, x) = (e0 + d0, e1 + d1, e2 + d2, x + 1.0);
        let old = depth[i];
        let pass = inside & (z < old);
        depth[i] = if pass { z } else { old };
        if IDS {
            ids[i] = if pass { id } else { ids[i] };
        }
        covered += inside as u32;
        passed += pass as u32;
    }
    SpanCount { covered, passed }
}

#[inline(always)]
fn count_body(s: &Span, depth: &[f32]) -> SpanCount {
    let (mut covered, mut passed) = (0u32, 0u32);
    let [mut e0, mut e1, mut e2] = s.edges;
    let [d0, d1, d2] = s.steps;
    let mut x = s.x;
    for &old in depth {
        let inside = (e0 | e1 | e2) >= 0;
        let z = (s.z_slope * x + s.z_row) as f32;
        (e0, e1, e2, x) = (e0 + d0, e1 + d1, e2 + d2, x + 1.0);
        covered += inside as u32;
        passed += (inside & (z < old)) as u32;
    }
    SpanCount { covered, passed }
}

/// The scalar twin of [`depth_span`].
pub fn depth_span_scalar(s: &Span, depth: &mut [f32], ids: Option<(&mut [u32], u32)>) -> SpanCount {
    match ids {
        Some((ids, id)) => depth_body::<true>(s, depth, ids, id),
        None => depth_body::<false>(s, depth, &mut [], 0),
    }
}

/// The scalar twin of [`count_span`].
pub fn count_span_scalar(s: &Span, depth: &[f32]) -> SpanCount {
    count_body(s, depth)
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! Four pixels per step: edge functions in i64 lanes (their sign bits give coverage),
    //! depth in f64 lanes with the same multiply-then-add as the scalar twin, rounded to
    //! f32 and blended into the depth (and id) buffer under the combined mask.
    use super::*;
    use std::arch::x86_64::*;

    /// 32-bit lane masks for each 4-bit pixel mask.
    const LANES: [[i32; 4]; 16] = {
        let mut t = [[0; 4]; 16];
        let mut m = 0;
        while m < 16 {
            let mut l = 0;
            while l < 4 {
                t[m][l] = if m & (1 << l) != 0 { -1 } else { 0 };
                l += 1;
            }
            m += 1;
        }
        t
    };

    /// Coverage bits of four pixels and their depths, then the state for the next four.
    #[inline(always)]
    unsafe fn step(
        e: &mut [__m256i; 3],
        d: &[__m256i; 3],
        x: &mut __m256d,
        dx: __m256d,
        slope: __m256d,
        row: __m256d,
    ) -> (i32, __m128) {
        let or = _mm256_or_si256(_mm256_or_si256(e[0], e[1]), e[2]);
        let outside = _mm256_movemask_pd(_mm256_castsi256_pd(or));
        let z = _mm256_cvtpd_ps(_mm256_add_pd(_mm256_mul_pd(slope, *x), row));
        for k in 0..3 {
            e[k] = _mm256_add_epi64(e[k], d[k]);
        }
        *x = _mm256_add_pd(*x, dx);
        (!outside & 0xf, z)
    }

    #[inline(always)]
    unsafe fn setup(s: &Span) -> ([__m256i; 3], [__m256i; 3], __m256d, __m256d, __m256d, __m256d) {
        // A loop, not `array::from_fn`: see `block::avx2::lanes`.
        let (mut e, mut d) = ([_mm256_setzero_si256(); 3], [_mm256_setzero_si256(); 3]);
        for k in 0..3 {
            let (v, step) = (s.edges[k], s.steps[k]);
            e[k] = _mm256_set_epi64x(v + 3 * step, v + 2 * step, v + step, v);
            d[k] = _mm256_set1_epi64x(4 * step);
        }
        let x = _mm256_set_pd(s.x + 3.0, s.x + 2.0, s.x + 1.0, s.x);
        (e, d, x, _mm256_set1_pd(4.0), _mm256_set1_pd(s.z_slope), _mm256_set1_pd(s.z_row))
    }

    /// The tail of a span after its last full group of four, done by the scalar body.
    fn tail(s: &Span, done: usize) -> Span {
        let k = done as i64;
        Span { edges: std::array::from_fn(|i| s.edges[i] + k * s.steps[i]), x: s.x + done as f64, ..*s }
    }

    /// # Safety
    /// The CPU must support AVX2 (checked by the caller).
    #[target_feature(enable = "avx2")]
    pub unsafe fn depth_span(s: &Span, depth: &mut [f32], mut ids: Option<(&mut [u32], u32)>) -> SpanCount {
        let (mut e, d, mut x, dx, slope, row) = setup(s);
        let groups = depth.len() / 4;
        let mut c = SpanCount::default();
        let id = ids.as_ref().map_or(0, |v| v.1);
        let idv = _mm_set1_epi32(id as i32);
        for g in 0..groups {
            let (covered, z) = step(&mut e, &d, &mut x, dx, slope, row);
            if covered == 0 {
                continue;
            }
            let p = depth.as_mut_ptr().add(4 * g);
            let old = _mm_loadu_ps(p);
            let pass = covered & _mm_movemask_ps(_mm_cmplt_ps(z, old));
            c.covered += covered.count_ones();
            if pass == 0 {
                continue;
            }
            c.passed += pass.count_ones();
            let mask = _mm_loadu_si128(LANES[pass as usize].as_ptr() as *const __m128i);
            _mm_storeu_ps(p, _mm_blendv_ps(old, z, _mm_castsi128_ps(mask)));
            if let Some((ids, _)) = ids.as_mut() {
                let q = ids.as_mut_ptr().add(4 * g) as *mut __m128i;
                _mm_storeu_si128(q, _mm_blendv_epi8(_mm_loadu_si128(q), idv, mask));
            }
        }
        let done = 4 * groups;
        let rest = match ids {
            Some((ids, id)) => depth_body::<true>(&tail(s, done), &mut depth[done..], &mut ids[done..], id),
            None => depth_body::<false>(&tail(s, done), &mut depth[done..], &mut [], 0),
        };
        SpanCount { covered: c.covered + rest.covered, passed: c.passed + rest.passed }
    }

    /// # Safety
    /// The CPU must support AVX2 (checked by the caller).
    #[target_feature(enable = "avx2")]
    pub unsafe fn count_span(s: &Span, depth: &[f32]) -> SpanCount {
        let (mut e, d, mut x, dx, slope, row) = setup(s);
        let groups = depth.len() / 4;
        let mut c = SpanCount::default();
        for g in 0..groups {
            let (covered, z) = step(&mut e, &d, &mut x, dx, slope, row);
            if covered != 0 {
                let old = _mm_loadu_ps(depth.as_ptr().add(4 * g));
                c.covered += covered.count_ones();
                c.passed += (covered & _mm_movemask_ps(_mm_cmplt_ps(z, old))).count_ones();
            }
        }
        let done = 4 * groups;
        let rest = count_body(&tail(s, done), &depth[done..]);
        SpanCount { covered: c.covered + rest.covered, passed: c.passed + rest.passed }
    }
}

/// Depth-tests and writes the span over `depth` (and `ids`, when given, with `id`).
/// `ids` must be as long as `depth`.
#[inline]
pub fn depth_span(s: &Span, depth: &mut [f32], ids: Option<(&mut [u32], u32)>) -> SpanCount {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above.
        return unsafe { avx2::depth_span(s, depth, ids) };
    }
    depth_span_scalar(s, depth, ids)
}

/// Counts the span's covered samples and those that pass the depth test, writing nothing.
#[inline]
pub fn count_span(s: &Span, depth: &[f32]) -> SpanCount {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above.
        return unsafe { avx2::count_span(s, depth) };
    }
    count_span_scalar(s, depth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_kernels_match_their_scalar_twins() {
        let mut rng = crate::test_rng::Lcg::new(1);
        let mut next = || rng.high();
        for case in 0..500 {
            let len = (next() % 70) as usize;
            let s = Span {
                edges: [next() % 20000 - 10000, next() % 20000 - 10000, next() % 20000 - 10000],
                steps: [next() % 2000 - 1000, next() % 2000 - 1000, next() % 2000 - 1000],
                x: (next() % 500) as f64 + 0.5,
                z_slope: (next() % 1000 - 500) as f64 * 1e-5,
                z_row: (next() % 1000) as f64 * 1e-3,
            };
            let base: Vec<f32> = (0..len).map(|_| (next() % 1000) as f32 * 1e-3).collect();
            let (mut a, mut b) = (base.clone(), base.clone());
            let (mut ia, mut ib) = (vec![7u32; len], vec![7u32; len]);
            let ra = depth_span(&s, &mut a, Some((&mut ia, 3)));
            let rb = depth_span_scalar(&s, &mut b, Some((&mut ib, 3)));
            assert_eq!((ra, &a, &ia), (rb, &b, &ib), "case {case}");
            assert_eq!(count_span(&s, &base), count_span_scalar(&s, &base), "case {case}");
            assert_eq!(count_span(&s, &base), ra, "case {case}");
        }
    }
}
