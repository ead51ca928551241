//! The setup stage four at a time, in the lanes of AVX2 registers, bit for bit what the
//! scalar functions (the twins) give:
//!
//! - [`transform_classify_project`]: vertices' clip-space positions (glam's
//!   `Mat4 * Vec4`), outcodes ([`outcode`]) and projections ([`project`]), the same f32
//!   products, sums and compares and f64 operations in the same order;
//! - [`setup_projected4`]: triangle setup ([`setup_projected`]) of triangles inside the
//!   viewport's frustum (most of a frame's), whose fixed-point positions are small
//!   non-negative integers: the same integer edge functions and depth plane.

use crate::clip::{outcode, ClipVertex};
use crate::setup::{project, setup_projected, Projected, Rejected, ScreenTri};
use glam::{Mat4, Vec3};

/// Transforms `positions` by `mvp` and appends the clip-space vertices (with zero
/// attributes), their outcodes and their projections for a `width` × `height` viewport
/// to `verts`, `codes` and `projected`.
pub fn transform_classify_project(
    positions: &[Vec3],
    mvp: &Mat4,
    (width, height): (u32, u32),
    verts: &mut Vec<ClipVertex>,
    codes: &mut Vec<u8>,
    projected: &mut Vec<Projected>,
) {
    #[cfg(target_arch = "x86_64")]
    let done = if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above.
        unsafe { avx2::transform_classify_project(positions, mvp, (width, height), verts, codes, projected) }
    } else {
        0
    };
    #[cfg(not(target_arch = "x86_64"))]
    let done = 0;
    for &p in &positions[done..] {
        let v = ClipVertex { pos: *mvp * p.extend(1.0), attr: [0.0; 3] };
        codes.push(outcode(v.pos));
        projected.push(project(&v, width, height));
        verts.push(v);
    }
}

/// Sets up four triangles as [`setup_projected`] does each (`p[lane][corner]`), and
/// appends those it accepts to `out`, in order, as drawn by `object` in draw call
/// `draw`. Returns how many it rejected as back-facing.
pub fn setup_projected4(
    p: [[&Projected; 3]; 4],
    width: u32,
    height: u32,
    cull_back: bool,
    (object, draw): (u32, u32),
    out: &mut Vec<ScreenTri>,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above.
        if let Some(culled) = unsafe { avx2::setup4(&p, width, height, cull_back, (object, draw), out) } {
            return culled;
        }
    }
    p.into_iter().map(|p| setup_appending(p, width, height, cull_back, (object, draw), out) as u32).sum()
}

/// [`setup_projected`] of one triangle, appended to `out` as [`setup_projected4`] does;
/// returns whether it was rejected as back-facing.
pub fn setup_appending(
    p: [&Projected; 3],
    width: u32,
    height: u32,
    cull_back: bool,
    (object, draw): (u32, u32),
    out: &mut Vec<ScreenTri>,
) -> bool {
    match setup_projected(p, width, height, cull_back) {
        Ok(t) => {
            out.push(ScreenTri { object, draw, ..t });
            false
        }
        Err(r) => r == Rejected::BackFacing,
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use crate::clip::NOT_FINITE;
    use crate::setup::{Plane, NEAREST_SLACK};
    use std::arch::x86_64::*;

    /// Positions must lie in `[0, 2^24]` (fixed point) so that differences and their
    /// products are exact in the 32×32 → 64-bit multiplies, and bit shifts need no sign.
    const LIMIT: i64 = 1 << 24;

    /// The lanes of a 64-bit vector.
    #[inline(always)]
    unsafe fn lanes(v: __m256i) -> [i64; 4] {
        let mut out = [0i64; 4];
        _mm256_storeu_si256(out.as_mut_ptr().cast(), v);
        out
    }

    #[inline(always)]
    unsafe fn lanes_pd(v: __m256d) -> [f64; 4] {
        let mut out = [0f64; 4];
        _mm256_storeu_pd(out.as_mut_ptr(), v);
        out
    }

    #[inline(always)]
    unsafe fn load(v: [i64; 4]) -> __m256i {
        _mm256_loadu_si256(v.as_ptr().cast())
    }

    #[inline(always)]
    unsafe fn load_pd(v: [f64; 4]) -> __m256d {
        _mm256_loadu_pd(v.as_ptr())
    }

    /// Fixed-point positions in pixels.
    #[inline(always)]
    unsafe fn to_pixels_of(v: __m256i, to_pixels: __m256d) -> __m256d {
        _mm256_mul_pd(to_f64(v), to_pixels)
    }

    /// Signed 64-bit products of values that fit in 32 bits.
    #[inline(always)]
    unsafe fn mul(a: __m256i, b: __m256i) -> __m256i {
        _mm256_mul_epi32(a, b)
    }

    #[inline(always)]
    unsafe fn min(a: __m256i, b: __m256i) -> __m256i {
        _mm256_blendv_epi8(a, b, _mm256_cmpgt_epi64(a, b))
    }

    #[inline(always)]
    unsafe fn max(a: __m256i, b: __m256i) -> __m256i {
        _mm256_blendv_epi8(b, a, _mm256_cmpgt_epi64(a, b))
    }

    /// |v| of each lane.
    #[inline(always)]
    unsafe fn magnitude(v: __m256d) -> __m256d {
        _mm256_andnot_pd(_mm256_set1_pd(-0.0), v)
    }

    /// The greatest magnitude of three corners' coordinates, and at least `size`.
    #[inline(always)]
    unsafe fn extent(v: [__m256d; 3], size: u32) -> __m256d {
        let m = _mm256_max_pd(_mm256_max_pd(magnitude(v[0]), magnitude(v[1])), magnitude(v[2]));
        _mm256_max_pd(m, _mm256_set1_pd(size as f64))
    }

    /// `Plane::value` of each lane's plane at its point (x, y).
    #[inline(always)]
    unsafe fn plane_value(a: __m256d, b: __m256d, c: __m256d, x: __m256d, y: __m256d) -> __m256d {
        _mm256_add_pd(_mm256_mul_pd(a, x), _mm256_add_pd(_mm256_mul_pd(b, y), c))
    }

    /// Exact f64 values of 64-bit lanes below 2^31.
    #[inline(always)]
    unsafe fn to_f64(v: __m256i) -> __m256d {
        let low = _mm256_permutevar8x32_epi32(v, _mm256_setr_epi32(0, 2, 4, 6, 0, 0, 0, 0));
        _mm256_cvtepi32_pd(_mm256_castsi256_si128(low))
    }

    /// Transforms, classifies and projects the positions in whole fours; returns how
    /// many. The transform is glam's `Mat4 * Vec4` of `(p, 1)` lane by lane:
    /// `((c0·x + c1·y) + c2·z) + c3` (the last product, by 1, is exact).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    pub unsafe fn transform_classify_project(
        positions: &[Vec3],
        mvp: &Mat4,
        (width, height): (u32, u32),
        verts: &mut Vec<ClipVertex>,
        codes: &mut Vec<u8>,
        projected: &mut Vec<Projected>,
    ) -> usize {
        let c = mvp.to_cols_array();
        let m = |k: usize| _mm_set1_ps(c[k]);
        let cols = [
            [m(0), m(4), m(8), m(12)],
            [m(1), m(5), m(9), m(13)],
            [m(2), m(6), m(10), m(14)],
            [m(3), m(7), m(11), m(15)],
        ];
        // Four positions are twelve consecutive floats (glam's `Vec3` is `repr(C)`).
        const _: () = assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4);
        let fours = positions.chunks_exact(4);
        let done = positions.len() - fours.remainder().len();
        for four in fours {
            // Each position as [x, y, z, ·]: loads of four floats from each position's
            // first, the last from one float earlier (so as not to read past the slice),
            // rotated into place.
            let f = four.as_ptr().cast::<f32>();
            let last = _mm_loadu_ps(f.add(8));
            let r = [
                _mm_loadu_ps(f),
                _mm_loadu_ps(f.add(3)),
                _mm_loadu_ps(f.add(6)),
                _mm_shuffle_ps::<0b00_11_10_01>(last, last),
            ];
            let (t0, t1) = (_mm_unpacklo_ps(r[0], r[1]), _mm_unpacklo_ps(r[2], r[3]));
            let (t2, t3) = (_mm_unpackhi_ps(r[0], r[1]), _mm_unpackhi_ps(r[2], r[3]));
            let (px, py, pz) = (_mm_movelh_ps(t0, t1), _mm_movehl_ps(t1, t0), _mm_movelh_ps(t2, t3));
            // Row k of the clip-space positions: glam's order of products and sums.
            let row = |k: usize| -> __m128 {
                let [a, b, c, d] = cols[k];
                _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(a, px), _mm_mul_ps(b, py)), _mm_mul_ps(c, pz)), d)
            };
            let (x, y, z, wc) = (row(0), row(1), row(2), row(3));
            // The vertices, as four clip-space positions (the transpose back).
            let (t0, t1) = (_mm_unpacklo_ps(x, y), _mm_unpacklo_ps(z, wc));
            let (t2, t3) = (_mm_unpackhi_ps(x, y), _mm_unpackhi_ps(z, wc));
            let pos = [_mm_movelh_ps(t0, t1), _mm_movehl_ps(t1, t0), _mm_movelh_ps(t2, t3), _mm_movehl_ps(t3, t2)];
            let first = verts.len();
            verts.extend(pos.map(|p| {
                let mut v = [0.0; 4];
                _mm_storeu_ps(v.as_mut_ptr(), p);
                ClipVertex { pos: glam::Vec4::from_array(v), attr: [0.0; 3] }
            }));
            classify4([x, y, z, wc], &verts[first..], (width, height), codes, projected);
        }
        done
    }

    /// Outcodes and projections of four clip-space vertices, given as the rows of their
    /// coordinates (and the vertices themselves, for lanes the scalar projection takes):
    /// a lane whose fixed-point position is beyond i32 (far outside the guard band, or
    /// NaN) takes the scalar projection, which saturates.
    #[inline(always)]
    unsafe fn classify4(
        [x, y, z, wc]: [__m128; 4],
        four: &[ClipVertex],
        (width, height): (u32, u32),
        codes: &mut Vec<u8>,
        projected: &mut Vec<Projected>,
    ) {
        let (w, h) = (_mm256_set1_pd(width as f64), _mm256_set1_pd(height as f64));
        let (half, one, zero, fixed) =
            (_mm256_set1_pd(0.5), _mm256_set1_pd(1.0), _mm256_setzero_pd(), _mm256_set1_pd(256.0));
        let range = _mm256_set1_pd(2147483647.0);
        let sign = _mm_set1_ps(-0.0);
        // Outcodes: the compares of `outcode`, one bit each.
        let neg_w = _mm_xor_ps(wc, sign);
        let planes = [
            _mm_cmpgt_ps(x, wc),
            _mm_cmpgt_ps(y, wc),
            _mm_cmpgt_ps(z, wc),
            _mm_cmplt_ps(x, neg_w),
            _mm_cmplt_ps(y, neg_w),
            _mm_cmplt_ps(z, _mm_setzero_ps()),
        ];
        let mut code = _mm_setzero_si128();
        for (bit, plane) in planes.iter().enumerate() {
            code = _mm_or_si128(code, _mm_and_si128(_mm_castps_si128(*plane), _mm_set1_epi32(1 << bit)));
        }
        // NaN or infinite: |v| not below infinity (unordered compares true).
        let inf = _mm_set1_ps(f32::INFINITY);
        let huge = |v: __m128| _mm_cmpnlt_ps(_mm_andnot_ps(sign, v), inf);
        let not_finite = _mm_or_ps(_mm_or_ps(huge(x), huge(y)), _mm_or_ps(huge(z), huge(wc)));
        let bit = _mm_set1_epi32(NOT_FINITE as i32);
        code = _mm_or_si128(code, _mm_and_si128(_mm_castps_si128(not_finite), bit));
        let bytes = _mm_cvtsi128_si32(_mm_packus_epi16(_mm_packs_epi32(code, code), code)) as u32;
        codes.extend_from_slice(&bytes.to_le_bytes());
        // Projections: `project`'s f64 operations.
        let inv = _mm256_div_pd(one, _mm256_cvtps_pd(wc));
        let sx = _mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_cvtps_pd(x), inv), half), half), w);
        let sy = _mm256_mul_pd(_mm256_sub_pd(half, _mm256_mul_pd(_mm256_mul_pd(_mm256_cvtps_pd(y), inv), half)), h);
        let (fx, fx_ok) = round(_mm256_mul_pd(sx, fixed), half, zero, range);
        let (fy, fy_ok) = round(_mm256_mul_pd(sy, fixed), half, zero, range);
        let d = _mm256_mul_pd(_mm256_cvtps_pd(z), inv);
        // `clamp`: a NaN stays NaN (both compares are false).
        let d = _mm256_blendv_pd(
            _mm256_blendv_pd(d, zero, _mm256_cmp_pd(d, zero, _CMP_LT_OQ)),
            one,
            _mm256_cmp_pd(d, one, _CMP_GT_OQ),
        );
        let (fx, fy, d) = (lanes(fx), lanes(fy), lanes_pd(d));
        let ok = _mm256_movemask_pd(_mm256_and_pd(fx_ok, fy_ok));
        let mut out = [Projected::default(); 4];
        for l in 0..4 {
            out[l] = if ok >> l & 1 == 1 {
                Projected { fx: fx[l], fy: fy[l], z: d[l] }
            } else {
                project(&four[l], width, height)
            };
        }
        projected.extend_from_slice(&out);
    }

    /// `setup::round` of each lane (half away from zero, then toward zero to an
    /// integer), and the lanes whose result is exact in i32 (all-ones).
    #[inline(always)]
    unsafe fn round(v: __m256d, half: __m256d, zero: __m256d, range: __m256d) -> (__m256i, __m256d) {
        let away = _mm256_blendv_pd(_mm256_sub_pd(v, half), _mm256_add_pd(v, half), _mm256_cmp_pd(v, zero, _CMP_GE_OQ));
        let magnitude = _mm256_andnot_pd(_mm256_set1_pd(-0.0), away);
        let ok = _mm256_cmp_pd(magnitude, range, _CMP_LT_OQ);
        (_mm256_cvtepi32_epi64(_mm256_cvttpd_epi32(away)), ok)
    }

    /// `None`, having appended nothing, when a position is out of the range these lanes
    /// handle (see [`LIMIT`]).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    pub unsafe fn setup4(
        p: &[[&Projected; 3]; 4],
        width: u32,
        height: u32,
        cull_back: bool,
        (object, draw): (u32, u32),
        out: &mut Vec<ScreenTri>,
    ) -> Option<u32> {
        // Arrays written out, not `array::from_fn`: a closure would lose this function's
        // target features (and the intrinsics in it would become calls).
        let corner_x = |c: usize| [p[0][c].fx, p[1][c].fx, p[2][c].fx, p[3][c].fx];
        let corner_y = |c: usize| [p[0][c].fy, p[1][c].fy, p[2][c].fy, p[3][c].fy];
        let corner_z = |c: usize| [p[0][c].z, p[1][c].z, p[2][c].z, p[3][c].z];
        let x = [load(corner_x(0)), load(corner_x(1)), load(corner_x(2))];
        let y = [load(corner_y(0)), load(corner_y(1)), load(corner_y(2))];
        let z = [load_pd(corner_z(0)), load_pd(corner_z(1)), load_pd(corner_z(2))];
        let (zero, limit) = (_mm256_setzero_si256(), _mm256_set1_epi64x(LIMIT));
        let mut outside = zero;
        for v in x.iter().chain(&y) {
            outside =
                _mm256_or_si256(outside, _mm256_or_si256(_mm256_cmpgt_epi64(zero, *v), _mm256_cmpgt_epi64(*v, limit)));
        }
        if width as i64 > LIMIT >> 8
            || height as i64 > LIMIT >> 8
            || _mm256_movemask_pd(_mm256_castsi256_pd(outside)) != 0
        {
            return None;
        }
        let area = _mm256_sub_epi64(
            mul(_mm256_sub_epi64(x[1], x[0]), _mm256_sub_epi64(y[2], y[0])),
            mul(_mm256_sub_epi64(x[2], x[0]), _mm256_sub_epi64(y[1], y[0])),
        );
        let (lo_x, hi_x) = (min(min(x[0], x[1]), x[2]), max(max(x[0], x[1]), x[2]));
        let (lo_y, hi_y) = (min(min(y[0], y[1]), y[2]), max(max(y[0], y[1]), y[2]));
        // Positions are non-negative: `(v − 1/2 + 1 − ε) >> 8` and `((v − 1/2) >> 8) + 1`
        // as logical shifts of non-negative values.
        let (round_up, half) = (_mm256_set1_epi64x(127), _mm256_set1_epi64x(128));
        let min_x = _mm256_srli_epi64(_mm256_add_epi64(lo_x, round_up), 8);
        let min_y = _mm256_srli_epi64(_mm256_add_epi64(lo_y, round_up), 8);
        let max_x = min(_mm256_srli_epi64(_mm256_add_epi64(hi_x, half), 8), _mm256_set1_epi64x(width as i64));
        let max_y = min(_mm256_srli_epi64(_mm256_add_epi64(hi_y, half), 8), _mm256_set1_epi64x(height as i64));
        // The lanes drawn: neither degenerate, nor back-facing (with culling on), nor empty
        // on screen. Back faces are counted whether or not they are also degenerate or
        // offscreen (`setup_projected` tests back faces between the two, but either way
        // nothing is drawn and only back faces are counted). Most fours of a city frame
        // draw nothing (back faces, triangles between pixel centres): those end here,
        // before edges and planes.
        let back = if cull_back { _mm256_cmpgt_epi64(area, zero) } else { zero };
        let on_screen = _mm256_and_si256(_mm256_cmpgt_epi64(max_x, min_x), _mm256_cmpgt_epi64(max_y, min_y));
        let drawn = _mm256_andnot_si256(_mm256_or_si256(_mm256_cmpeq_epi64(area, zero), back), on_screen);
        let (drawn, culled) = (
            _mm256_movemask_pd(_mm256_castsi256_pd(drawn)),
            _mm256_movemask_pd(_mm256_castsi256_pd(back)).count_ones(),
        );
        if drawn == 0 {
            return Some(culled);
        }
        // Counter-clockwise in NDC (negative area) keeps the order, else corners 1 and 2
        // swap, so the inside is where all edge functions are positive.
        let keep = _mm256_cmpgt_epi64(zero, area);
        let xs = [x[0], _mm256_blendv_epi8(x[2], x[1], keep), _mm256_blendv_epi8(x[1], x[2], keep)];
        let ys = [y[0], _mm256_blendv_epi8(y[2], y[1], keep), _mm256_blendv_epi8(y[1], y[2], keep)];
        let mut edges = [[zero; 3]; 3];
        for (k, (i, j)) in [(0, 1), (1, 2), (2, 0)].into_iter().enumerate() {
            let a = _mm256_sub_epi64(ys[j], ys[i]);
            let b = _mm256_sub_epi64(xs[i], xs[j]);
            let top_left = _mm256_or_si256(
                _mm256_cmpgt_epi64(a, zero),
                _mm256_and_si256(_mm256_cmpeq_epi64(a, zero), _mm256_cmpgt_epi64(b, zero)),
            );
            // −a·x − b·y − 1, plus one on top-left edges (whose mask lanes are −1).
            let c = _mm256_sub_epi64(_mm256_sub_epi64(zero, mul(a, xs[i])), mul(b, ys[i]));
            let c = _mm256_sub_epi64(_mm256_sub_epi64(c, _mm256_set1_epi64x(1)), top_left);
            edges[k] = [a, b, c];
        }
        // Small triangles (`block::is_small`): W = (dx >> 8) + 2, H likewise.
        let two = _mm256_set1_epi64x(2);
        let w = _mm256_add_epi64(_mm256_srli_epi64(_mm256_sub_epi64(hi_x, lo_x), 8), two);
        let h = _mm256_add_epi64(_mm256_srli_epi64(_mm256_sub_epi64(hi_y, lo_y), 8), two);
        let cost = _mm256_add_epi64(_mm256_add_epi64(_mm256_slli_epi64(mul(w, h), 1), _mm256_slli_epi64(h, 3)), w);
        let limit = _mm256_set1_epi64x(32000);
        let large = _mm256_or_si256(
            _mm256_or_si256(_mm256_cmpgt_epi64(w, limit), _mm256_cmpgt_epi64(h, limit)),
            _mm256_cmpgt_epi64(cost, limit),
        );
        // The depth plane, as `Planes::new` and `Planes::plane` compute it.
        let to_pixels = _mm256_set1_pd(1.0 / 256.0);
        let px = [to_pixels_of(x[0], to_pixels), to_pixels_of(x[1], to_pixels), to_pixels_of(x[2], to_pixels)];
        let py = [to_pixels_of(y[0], to_pixels), to_pixels_of(y[1], to_pixels), to_pixels_of(y[2], to_pixels)];
        let d1 = (_mm256_sub_pd(px[1], px[0]), _mm256_sub_pd(py[1], py[0]));
        let d2 = (_mm256_sub_pd(px[2], px[0]), _mm256_sub_pd(py[2], py[0]));
        let det = _mm256_sub_pd(_mm256_mul_pd(d1.0, d2.1), _mm256_mul_pd(d2.0, d1.1));
        let inv_det = _mm256_div_pd(_mm256_set1_pd(1.0), det);
        let (v1, v2) = (_mm256_sub_pd(z[1], z[0]), _mm256_sub_pd(z[2], z[0]));
        let za = _mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(v1, d2.1), _mm256_mul_pd(v2, d1.1)), inv_det);
        let zb = _mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(d1.0, v2), _mm256_mul_pd(d2.0, v1)), inv_det);
        let zc = _mm256_sub_pd(_mm256_sub_pd(z[0], _mm256_mul_pd(za, px[0])), _mm256_mul_pd(zb, py[0]));
        // The bound no covered sample is nearer than (`Plane::nearest`): the least corner
        // value as evaluated, less M·2⁻⁴⁹, rounded to the nearest f32.
        let m = _mm256_add_pd(
            _mm256_add_pd(
                _mm256_mul_pd(magnitude(za), extent(px, width)),
                _mm256_mul_pd(magnitude(zb), extent(py, height)),
            ),
            magnitude(zc),
        );
        let corners = _mm256_min_pd(
            _mm256_min_pd(plane_value(za, zb, zc, px[0], py[0]), plane_value(za, zb, zc, px[1], py[1])),
            plane_value(za, zb, zc, px[2], py[2]),
        );
        let z_min = _mm256_cvtpd_ps(_mm256_sub_pd(corners, _mm256_mul_pd(m, _mm256_set1_pd(NEAREST_SLACK))));

        // Each lane's nine edge coefficients (a, b, c of edges 0, 1, 2, the order of
        // `[Edge; 3]`) by two 4 × 4 transposes and one column.
        let [[a0, b0, c0], [a1, b1, c1], [a2, b2, c2]] = edges;
        let (first, second) = (transpose(a0, b0, c0, a1), transpose(b1, c1, a2, b2));
        let c2 = lanes(c2);
        let large = lanes(large);
        let bbox = [lanes(min_x), lanes(min_y), lanes(max_x), lanes(max_y)];
        let (za, zb, zc) = (lanes_pd(za), lanes_pd(zb), lanes_pd(zc));
        let mut z_min_out = [0f32; 4];
        _mm_storeu_ps(z_min_out.as_mut_ptr(), z_min);
        out.reserve(4);
        let (start, mut n) = (out.len(), 0);
        for l in 0..4 {
            if drawn >> l & 1 == 0 {
                continue;
            }
            let bbox = [bbox[0][l] as i32, bbox[1][l] as i32, bbox[2][l] as i32, bbox[3][l] as i32];
            // SAFETY: `reserve(4)` left room for four triangles past `start`; every field
            // is written, the edges as the nine i64 of `[Edge; 3]` (`Edge` is `repr(C)`).
            let t = out.as_mut_ptr().add(start + n);
            let e = std::ptr::addr_of_mut!((*t).edges).cast::<i64>();
            _mm256_storeu_si256(e.cast(), first[l]);
            _mm256_storeu_si256(e.add(4).cast(), second[l]);
            e.add(8).write(c2[l]);
            std::ptr::addr_of_mut!((*t).bbox).write(bbox);
            std::ptr::addr_of_mut!((*t).z).write(Plane { a: za[l], b: zb[l], c: zc[l] });
            std::ptr::addr_of_mut!((*t).z_min).write(z_min_out[l]);
            std::ptr::addr_of_mut!((*t).object).write(object);
            std::ptr::addr_of_mut!((*t).draw).write(draw);
            std::ptr::addr_of_mut!((*t).small).write(large[l] == 0);
            n += 1;
        }
        // SAFETY: the `n` triangles past the old length were written just above.
        out.set_len(start + n);
        Some(culled)
    }

    /// Lane l of the result holds lane l of `v0`..`v3`.
    #[inline(always)]
    unsafe fn transpose(v0: __m256i, v1: __m256i, v2: __m256i, v3: __m256i) -> [__m256i; 4] {
        let (t0, t1) = (_mm256_unpacklo_epi64(v0, v1), _mm256_unpackhi_epi64(v0, v1));
        let (t2, t3) = (_mm256_unpacklo_epi64(v2, v3), _mm256_unpackhi_epi64(v2, v3));
        [
            _mm256_permute2x128_si256(t0, t2, 0x20),
            _mm256_permute2x128_si256(t1, t3, 0x20),
            _mm256_permute2x128_si256(t0, t2, 0x31),
            _mm256_permute2x128_si256(t1, t3, 0x31),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the scalar setup draws of the four triangles, as `setup_projected4` appends
    /// them, and how many it rejects as back-facing.
    fn scalar(p: [[&Projected; 3]; 4], width: u32, height: u32, cull_back: bool) -> (Vec<ScreenTri>, u32) {
        let results = p.map(|p| setup_projected(p, width, height, cull_back));
        let culled = results.iter().filter(|r| **r == Err(Rejected::BackFacing)).count() as u32;
        (results.into_iter().flatten().map(|t| ScreenTri { object: 7, draw: 9, ..t }).collect(), culled)
    }

    fn four(p: [[&Projected; 3]; 4], width: u32, height: u32, cull_back: bool) -> (Vec<ScreenTri>, u32) {
        let mut out = vec![];
        let culled = setup_projected4(p, width, height, cull_back, (7, 9), &mut out);
        (out, culled)
    }

    #[test]
    fn vertices_four_at_a_time_match_the_scalar_transform_outcodes_and_projections() {
        let mut rng = crate::test_rng::Lcg::new(9);
        let mut next = || rng.unit();
        let special = [0.0, -0.0, 1.0, -1.0, 1e-30, 1e30, f32::INFINITY, f32::NAN];
        // Positions (x, y, w) that this matrix takes to clip space (x, y, a·w + b, w), so
        // w is chosen directly: inside, beyond each plane, behind the eye, on planes,
        // degenerate; and a dense one, that matrix with every entry perturbed.
        let to_clip =
            |a: f32, b: f32| Mat4::from_cols_array(&[1., 0., 0., 0., 0., 1., 0., 0., 0., 0., a, 1., 0., 0., b, 0.]);
        let base = to_clip(0.5, 0.0).to_cols_array();
        let dense = Mat4::from_cols_array(&std::array::from_fn(|k| base[k] + (next() * 0.4 - 0.2) as f32));
        let positions: Vec<Vec3> = (0..4003)
            .map(|i| {
                let mut c = [(next() * 4.0 - 2.0) as f32, (next() * 4.0 - 2.0) as f32, (next() * 3.0 - 0.5) as f32];
                if i % 7 == 0 {
                    c[(i / 7) % 3] = special[(i / 21) % special.len()];
                }
                // On the side planes exactly.
                for (k, m) in [(0, 11), (1, 13)] {
                    if i % m == 0 {
                        c[k] = if i % 2 == 0 { c[2] } else { -c[2] };
                    }
                }
                Vec3::from_array(c)
            })
            .collect();
        for (name, mvp) in [
            ("z = w/2", to_clip(0.5, 0.0)),
            ("z = w", to_clip(1.0, 0.0)),
            ("z = 0", to_clip(0.0, 0.0)),
            ("dense", dense),
        ] {
            let (mut verts, mut codes, mut projected) = (vec![], vec![], vec![]);
            transform_classify_project(&positions, &mvp, (1920, 1080), &mut verts, &mut codes, &mut projected);
            assert_eq!(
                (verts.len(), codes.len(), projected.len()),
                (positions.len(), positions.len(), positions.len())
            );
            for (i, &p) in positions.iter().enumerate() {
                let v = ClipVertex { pos: mvp * p.extend(1.0), attr: [0.0; 3] };
                // Bit for bit, but any NaN for a NaN (its payload is not part of the result).
                let bits = |v: glam::Vec4| v.to_array().map(|c| if c.is_nan() { u32::MAX } else { c.to_bits() });
                assert_eq!(bits(verts[i].pos), bits(v.pos), "{name}, position {i}: {p:?}");
                assert_eq!(verts[i].attr, [0.0; 3]);
                let (want, got) = (project(&v, 1920, 1080), projected[i]);
                assert_eq!(codes[i], outcode(v.pos), "{name}, position {i}: {v:?}");
                assert_eq!(
                    (got.fx, got.fy, got.z.to_bits()),
                    (want.fx, want.fy, want.z.to_bits()),
                    "{name}, {i}: {v:?}"
                );
            }
            assert!(codes.iter().filter(|&&c| c == 0).count() > 200, "{name}: some vertices inside");
        }
    }

    #[test]
    fn four_at_a_time_match_the_scalar_setup() {
        let mut rng = crate::test_rng::Lcg::new(5);
        let mut next = |n: i64| rng.high().rem_euclid(n);
        let (w, h) = (1920u32, 1080u32);
        let (mut accepted, mut negative) = (0, 0);
        for case in 0..4000 {
            let corner = |next: &mut dyn FnMut(i64) -> i64, base: (i64, i64), size: i64| {
                // Repeated corners and shared lines too (degenerate), exact depths, and
                // corners on the near plane (whose bound can be negative).
                let fx = (base.0 + next(2 * size + 1) - size).clamp(0, w as i64 * 256);
                let fy = (base.1 + next(2 * size + 1) - size).clamp(0, h as i64 * 256);
                let z = if next(8) == 0 { 0.0 } else { next(1 << 20) as f64 / (1 << 20) as f64 };
                Projected { fx, fy, z }
            };
            let tris: Vec<[Projected; 3]> = (0..4)
                .map(|_| {
                    let size = [3, 300, 4000, 400_000][next(4) as usize];
                    let base = (next(w as i64 * 256 + 1), next(h as i64 * 256 + 1));
                    let a = corner(&mut next, base, size);
                    let mut b = corner(&mut next, base, size);
                    if next(10) == 0 {
                        b = a;
                    }
                    [a, b, corner(&mut next, base, size)]
                })
                .collect();
            let refs: [[&Projected; 3]; 4] = std::array::from_fn(|l| [&tris[l][0], &tris[l][1], &tris[l][2]]);
            for cull in [false, true] {
                let want = scalar(refs, w, h, cull);
                assert_eq!(four(refs, w, h, cull), want, "case {case}, cull {cull}");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    // Behind triangles already there, as in a frame's arena.
                    let mut out = want.0.clone();
                    // SAFETY: AVX2 is present. In range, so the lanes take it (no fallback).
                    let culled = unsafe { avx2::setup4(&refs, w, h, cull, (7, 9), &mut out) };
                    let appended = &out[want.0.len()..];
                    assert_eq!((appended, culled), (&want.0[..], Some(want.1)), "case {case}, cull {cull}");
                }
                accepted += want.0.len() as u32;
                negative += want.0.iter().filter(|t| t.z_min < 0.0).count();
            }
        }
        // Many lanes are real triangles, not rejections, some with a negative bound.
        assert!(accepted > 5000, "{accepted}");
        assert!(negative > 100, "{negative}");
    }

    #[test]
    fn the_small_flag_holds_at_its_bound() {
        // Bounding boxes of W × H = 248 × 63 (2WH + 8H + W = 32000, small) and 181 × 86
        // (32001, not), in the bound's terms (whole pixels of the span, plus two).
        let right = |(w, h): (i64, i64)| {
            let (x, y) = (1000, 2000);
            [
                Projected { fx: x, fy: y, z: 0.5 },
                Projected { fx: x, fy: y + (h - 2) * 256, z: 0.5 },
                Projected { fx: x + (w - 2) * 256, fy: y, z: 0.5 },
            ]
        };
        let tris = [right((248, 63)), right((181, 86)), right((80, 190)), right((169, 92))];
        let refs: [[&Projected; 3]; 4] = std::array::from_fn(|l| [&tris[l][0], &tris[l][1], &tris[l][2]]);
        let (tris, _) = four(refs, 1920, 1080, false);
        assert_eq!(tris.iter().map(|t| t.small).collect::<Vec<_>>(), [true, false, true, false]);
        assert_eq!((tris, 0), scalar(refs, 1920, 1080, false));
    }

    #[test]
    fn positions_out_of_the_lanes_range_take_the_scalar_setup() {
        let p = [
            Projected { fx: -512, fy: 0, z: 0.5 },
            Projected { fx: 4096, fy: 100, z: 0.5 },
            Projected { fx: 0, fy: 4096, z: 0.25 },
        ];
        let refs = [[&p[0], &p[1], &p[2]]; 4];
        let (tris, culled) = four(refs, 64, 64, false);
        assert_eq!((&tris, culled), (&scalar(refs, 64, 64, false).0, 0));
        assert_eq!(tris.len(), 4);
    }
}
