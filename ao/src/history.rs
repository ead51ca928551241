//! TSSAO's history: the AO buffer of the previous frame and its lookup (thesis 5.2.2–5.2.4).
//! A pixel is reprojected into the previous view (eq. 5.4), the four bilinear taps around
//! it are read, and those on the pixel's surface (eq. 5.8) are blended into its old AO and
//! sample count.
//!
//! The lookup runs eight pixels at a time in an AVX2 kernel where the CPU has one
//! ([`avx2`]); [`lookup_scalar`] is its scalar twin with the same operations in the same
//! order (no FMA), so both give identical results.

use crate::gbuffer::GBuffer;
use crate::reproject::{bilinear_taps, same_surface_inv};
use crate::tssao::Invalidation;
use glam::{Mat4, Vec3};

/// A pixel of the AO buffer, as the refinement pass leaves it: 16 bytes, so the four
/// bilinear taps of a reprojection mostly share one or two cache lines. The layout is
/// fixed because the AVX2 kernel loads cells whole and splits them into fields.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub(crate) struct Cell {
    pub ao: f32,
    pub n: f32,
    /// 1/depth, 0 for background (no history).
    pub inv_depth: f32,
    /// The next sample's slot in the table ([`crate::kernel::TABLE`] fits 16 bits).
    pub index: u16,
    /// Frames since the last invalidation, saturating (at 60 Hz after 18 minutes).
    pub age: u16,
}

const _: () = assert!(crate::kernel::TABLE <= 1 << 16 && std::mem::size_of::<Cell>() == 16);

/// A pixel's history as the lookup finds it (before this frame's samples).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Reprojected {
    pub ao: f32,
    pub n: f32,
    pub index: u32,
    pub age: u16,
    pub why: Invalidation,
    /// Buffer reads the lookup took.
    pub reads: u32,
}

/// No history.
pub(crate) const NONE: Reprojected =
    Reprojected { ao: 1.0, n: 0.0, index: 0, age: 0, why: Invalidation::Offscreen, reads: 0 };

/// Largest relative depth difference of a tap that may belong to a continuous surface.
const CONTINUITY: f32 = 0.5;

/// The previous frame as the lookup reads it.
pub(crate) struct Lookup<'a> {
    pub previous: &'a GBuffer,
    pub cells: &'a [Cell],
    /// Rows of the affine map from this view to the previous one, `V_old · V_new⁻¹`.
    rows: [[f32; 4]; 3],
    /// ε of eq. 5.8.
    pub epsilon: f32,
}

impl<'a> Lookup<'a> {
    /// # Panics
    /// If `cells` does not hold one cell per pixel of `previous` (a caller bug).
    pub fn new(previous: &'a GBuffer, cells: &'a [Cell], to_previous: &Mat4, epsilon: f32) -> Lookup<'a> {
        assert_eq!(cells.len(), previous.len(), "one history cell per pixel");
        let m = to_previous.transpose();
        let rows = [m.x_axis.to_array(), m.y_axis.to_array(), m.z_axis.to_array()];
        Lookup { previous, cells, rows, epsilon }
    }

    /// One coordinate of the map, in the order the kernel computes it.
    #[inline(always)]
    fn affine(&self, k: usize, q: [f32; 3]) -> f32 {
        let r = &self.rows[k];
        r[0] * q[0] + r[1] * q[1] + r[2] * q[2] + r[3]
    }
}

/// Eq. 5.8 against the old depth interpolated at the reprojected point: 1/d is affine in
/// screen space on a plane, so its bilinear interpolation over four taps of one surface is
/// exact there. This keeps grazing surfaces (whose depth changes by more than ε within
/// half a pixel) valid; at a discontinuity the interpolation fails the test and each tap
/// is tested alone. Taps more than [`CONTINUITY`] apart from d_new in relative depth never
/// count as one surface, so a silhouette cannot pass by a coincidental average.
#[inline(always)]
fn continuous_surface(old: &[Cell; 4], wt: &[f32; 4], d_new: f32, epsilon: f32) -> bool {
    let all_set = old.iter().all(|c| c.inv_depth > 0.0);
    let inv = wt[0] * old[0].inv_depth + wt[1] * old[1].inv_depth + wt[2] * old[2].inv_depth + wt[3] * old[3].inv_depth;
    all_set
        && same_surface_inv(d_new, inv, epsilon)
        && old.iter().all(|c| same_surface_inv(d_new, c.inv_depth, CONTINUITY))
}

/// The history of the surface point `q` (view space, moved back by its motion vector).
pub(crate) fn lookup_scalar(l: &Lookup<'_>, q: [f32; 3]) -> Reprojected {
    let old = Vec3::new(l.affine(0, q), l.affine(1, q), l.affine(2, q));
    let d_new = -old.z;
    let prev = l.previous;
    let (x, y) = prev.project(old);
    if !(d_new > 0.0 && x >= 0.0 && y >= 0.0 && x < prev.width as f32 && y < prev.height as f32) {
        return NONE;
    }
    let taps = bilinear_taps(prev, x, y);
    let texels = [l.cells[taps[0].0], l.cells[taps[1].0], l.cells[taps[2].0], l.cells[taps[3].0]];
    let wt = [taps[0].1, taps[1].1, taps[2].1, taps[3].1];
    let continuous = continuous_surface(&texels, &wt, d_new, l.epsilon);
    let (mut sum_ao, mut sum_n, mut sum_w, mut best) = (0.0, 0.0, 0.0, (0.0, 0usize));
    for (k, c) in texels.iter().enumerate() {
        let same = continuous || same_surface_inv(d_new, c.inv_depth, l.epsilon);
        // A tap that does not count adds zero.
        let w = if wt[k] > 0.0 && c.inv_depth > 0.0 && same { wt[k] } else { 0.0 };
        sum_ao += w * c.ao;
        sum_n += w * c.n;
        sum_w += w;
        if w > best.0 {
            best = (w, k);
        }
    }
    if sum_w > 0.0 {
        let b = &texels[best.1];
        Reprojected {
            ao: sum_ao / sum_w,
            n: sum_n / sum_w,
            index: b.index as u32,
            age: b.age.saturating_add(1),
            why: Invalidation::Valid,
            reads: 4,
        }
    } else {
        Reprojected { why: Invalidation::Disoccluded, reads: 4, ..NONE }
    }
}

/// The histories of eight points given as x, y and z lanes, with AVX2 when the CPU has
/// it, else the scalar twin.
pub(crate) fn lookup8(l: &Lookup<'_>, q: &[[f32; 8]; 3], out: &mut [Reprojected]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present (checked just above).
        return unsafe { avx2::lookup8(l, q, out) };
    }
    for (k, o) in out.iter_mut().enumerate().take(8) {
        *o = lookup_scalar(l, [q[0][k], q[1][k], q[2][k]]);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! [`super::lookup_scalar`] on eight lanes: each tap's eight cells are loaded whole
    //! and transposed into one vector per field (cheaper than a gather per field);
    //! tests become lane masks, choices blends.
    use super::*;
    use std::arch::x86_64::*;

    /// `|1 − d·inv| < ε` (eq. 5.8) per lane.
    #[inline(always)]
    unsafe fn same(d: __m256, inv: __m256, epsilon: __m256) -> __m256 {
        let diff = _mm256_sub_ps(_mm256_set1_ps(1.0), _mm256_mul_ps(d, inv));
        let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), diff);
        _mm256_cmp_ps::<_CMP_LT_OQ>(abs, epsilon)
    }

    /// The cells at the eight indices `t` (each below `cells.len()`) as four vectors of
    /// their fields: ao, n, 1/d and the packed index and age.
    #[inline(always)]
    unsafe fn cells8(cells: &[Cell], t: __m256i) -> [__m256; 4] {
        let mut i = [0u32; 8];
        _mm256_storeu_si256(i.as_mut_ptr().cast(), t);
        let base = cells.as_ptr().cast::<f32>();
        // Lanes k and k + 4 share a register: row k holds cell k low, cell k + 4 high.
        let row = |k: usize| _mm256_loadu2_m128(base.add(4 * i[k + 4] as usize), base.add(4 * i[k] as usize));
        let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
        let (t0, t1) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpacklo_ps(r2, r3));
        let (t2, t3) = (_mm256_unpackhi_ps(r0, r1), _mm256_unpackhi_ps(r2, r3));
        [
            _mm256_shuffle_ps::<0b01_00_01_00>(t0, t1),
            _mm256_shuffle_ps::<0b11_10_11_10>(t0, t1),
            _mm256_shuffle_ps::<0b01_00_01_00>(t2, t3),
            _mm256_shuffle_ps::<0b11_10_11_10>(t2, t3),
        ]
    }

    /// # Safety
    /// The CPU must support AVX2. Memory safety holds for any input: tap coordinates are
    /// clamped to the previous screen, whose pixel count `cells` holds ([`Lookup::new`]).
    #[target_feature(enable = "avx2")]
    pub unsafe fn lookup8(l: &Lookup<'_>, q: &[[f32; 8]; 3], out: &mut [Reprojected]) {
        let prev = l.previous;
        let (qx, qy, qz) =
            (_mm256_loadu_ps(q[0].as_ptr()), _mm256_loadu_ps(q[1].as_ptr()), _mm256_loadu_ps(q[2].as_ptr()));
        let affine = |k: usize| {
            let r = l.rows[k].map(|v| _mm256_set1_ps(v));
            let a = _mm256_add_ps(_mm256_mul_ps(r[0], qx), _mm256_mul_ps(r[1], qy));
            _mm256_add_ps(_mm256_add_ps(a, _mm256_mul_ps(r[2], qz)), r[3])
        };
        let (ox, oy, oz) = (affine(0), affine(1), affine(2));
        let (zero, one, half) = (_mm256_setzero_ps(), _mm256_set1_ps(1.0), _mm256_set1_ps(0.5));
        let d = _mm256_xor_ps(oz, _mm256_set1_ps(-0.0));
        // GBuffer::project, term by term.
        let inv = _mm256_div_ps(one, d);
        let (w, h) = (_mm256_set1_ps(prev.width as f32), _mm256_set1_ps(prev.height as f32));
        let (sx, sy) = (_mm256_set1_ps(prev.projection.x_axis.x), _mm256_set1_ps(prev.projection.y_axis.y));
        let scaled = |o: __m256, s: __m256| _mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(o, s), inv), half);
        let x = _mm256_mul_ps(_mm256_add_ps(scaled(ox, sx), half), w);
        let y = _mm256_mul_ps(_mm256_sub_ps(half, scaled(oy, sy)), h);
        let located = _mm256_and_ps(
            _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(d, zero), _mm256_cmp_ps::<_CMP_GE_OQ>(x, zero)),
            _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GE_OQ>(y, zero),
                _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(x, w), _mm256_cmp_ps::<_CMP_LT_OQ>(y, h)),
            ),
        );
        let located_bits = _mm256_movemask_ps(located);
        if located_bits == 0 {
            out.iter_mut().for_each(|o| *o = NONE);
            return;
        }
        // bilinear_taps, term by term.
        let (fx, fy) = (_mm256_sub_ps(x, half), _mm256_sub_ps(y, half));
        let ione = _mm256_set1_epi32(1);
        let x0 = _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_add_ps(fx, one)), ione);
        let y0 = _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_add_ps(fy, one)), ione);
        let (tx, ty) = (_mm256_sub_ps(fx, _mm256_cvtepi32_ps(x0)), _mm256_sub_ps(fy, _mm256_cvtepi32_ps(y0)));
        let (ux, uy) = (_mm256_sub_ps(one, tx), _mm256_sub_ps(one, ty));
        let wt = [_mm256_mul_ps(ux, uy), _mm256_mul_ps(tx, uy), _mm256_mul_ps(ux, ty), _mm256_mul_ps(tx, ty)];
        let clamp = |v: __m256i, hi: u32| {
            _mm256_max_epi32(_mm256_min_epi32(v, _mm256_set1_epi32(hi as i32 - 1)), _mm256_setzero_si256())
        };
        let (cx, cy) = (
            [clamp(x0, prev.width), clamp(_mm256_add_epi32(x0, ione), prev.width)],
            [clamp(y0, prev.height), clamp(_mm256_add_epi32(y0, ione), prev.height)],
        );
        let stride = _mm256_set1_epi32(prev.width as i32);
        let index = |dx: usize, dy: usize| _mm256_add_epi32(_mm256_mullo_epi32(cy[dy], stride), cx[dx]);
        let taps = [index(0, 0), index(1, 0), index(0, 1), index(1, 1)];
        // A cell is four 32-bit fields (ao, n, 1/d, index | age << 16): each tap's eight
        // cells are loaded whole and transposed into the fields' lanes.
        let fields = taps.map(|t| cells8(l.cells, t));
        let [ao, n, inv_d, packed] = std::array::from_fn(|f| fields.map(|c| c[f]));
        let eps = _mm256_set1_ps(l.epsilon);
        let positive = inv_d.map(|v| _mm256_cmp_ps::<_CMP_GT_OQ>(v, zero));
        let all_set = _mm256_and_ps(_mm256_and_ps(positive[0], positive[1]), _mm256_and_ps(positive[2], positive[3]));
        let mut inv_sum = _mm256_add_ps(_mm256_mul_ps(wt[0], inv_d[0]), _mm256_mul_ps(wt[1], inv_d[1]));
        inv_sum = _mm256_add_ps(inv_sum, _mm256_mul_ps(wt[2], inv_d[2]));
        inv_sum = _mm256_add_ps(inv_sum, _mm256_mul_ps(wt[3], inv_d[3]));
        let near = inv_d.map(|v| same(d, v, _mm256_set1_ps(CONTINUITY)));
        let continuous = _mm256_and_ps(
            _mm256_and_ps(all_set, same(d, inv_sum, eps)),
            _mm256_and_ps(_mm256_and_ps(near[0], near[1]), _mm256_and_ps(near[2], near[3])),
        );
        let (mut sum_ao, mut sum_n, mut sum_w) = (zero, zero, zero);
        let (mut best_w, mut best) = (zero, zero);
        for k in 0..4 {
            let counts = _mm256_or_ps(continuous, same(d, inv_d[k], eps));
            let take = _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(wt[k], zero), positive[k]), counts);
            let w = _mm256_and_ps(take, wt[k]);
            sum_ao = _mm256_add_ps(sum_ao, _mm256_mul_ps(w, ao[k]));
            sum_n = _mm256_add_ps(sum_n, _mm256_mul_ps(w, n[k]));
            sum_w = _mm256_add_ps(sum_w, w);
            let better = _mm256_cmp_ps::<_CMP_GT_OQ>(w, best_w);
            best_w = _mm256_blendv_ps(best_w, w, better);
            best = _mm256_blendv_ps(best, packed[k], better);
        }
        let (mut a, mut m, mut s, mut b) = ([0f32; 8], [0f32; 8], [0f32; 8], [0u32; 8]);
        _mm256_storeu_ps(a.as_mut_ptr(), _mm256_div_ps(sum_ao, sum_w));
        _mm256_storeu_ps(m.as_mut_ptr(), _mm256_div_ps(sum_n, sum_w));
        _mm256_storeu_ps(s.as_mut_ptr(), sum_w);
        _mm256_storeu_ps(b.as_mut_ptr().cast(), best);
        for (k, o) in out.iter_mut().enumerate().take(8) {
            *o = if located_bits & (1 << k) == 0 {
                NONE
            } else if s[k] > 0.0 {
                Reprojected {
                    ao: a[k],
                    n: m[k],
                    index: b[k] & 0xffff,
                    age: ((b[k] >> 16) as u16).saturating_add(1),
                    why: Invalidation::Valid,
                    reads: 4,
                }
            } else {
                Reprojected { why: Invalidation::Disoccluded, reads: 4, ..NONE }
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A previous frame of 29 × 17 pixels: a tilted plane with a step, some background
    /// cells and varied AO, counts, indices and ages.
    fn history() -> (GBuffer, Vec<Cell>) {
        let (w, h) = (29u32, 17u32);
        let projection = glam::camera::rh::proj::directx::perspective(1.0, w as f32 / h as f32, 0.1, 100.0);
        let g = GBuffer::background(w, h, Mat4::IDENTITY, projection);
        let cells = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let d = 3.0 + 0.05 * x as f32 + if y > 8 { 1.5 } else { 0.0 };
                Cell {
                    ao: (i % 7) as f32 / 7.0,
                    n: (i % 13) as f32 * 10.0,
                    inv_depth: if (x + 3 * y) % 11 == 0 { 0.0 } else { 1.0 / d },
                    index: (i * 37 % 8192) as u16,
                    age: if i % 5 == 0 { u16::MAX } else { i as u16 },
                }
            })
            .collect();
        (g, cells)
    }

    #[test]
    fn the_vector_lookup_equals_its_scalar_twin() {
        let (g, cells) = history();
        let mut rng = 0x2545_f491u32;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 17;
            rng ^= rng << 5;
            rng as f32 / u32::MAX as f32
        };
        let (mut valid, mut disoccluded, mut off) = (0, 0, 0);
        for turn in 0..400 {
            let m = Mat4::from_rotation_y(0.05 * (next() - 0.5))
                * Mat4::from_translation(Vec3::new(0.0, 0.0, 0.1 * next()));
            let l = Lookup::new(&g, &cells, &m, 0.02 + 0.1 * next());
            let points: [[f32; 3]; 8] = std::array::from_fn(|_| {
                let d = if turn % 9 == 0 { -1.0 } else { 2.0 + 4.0 * next() };
                [(next() - 0.5) * 1.4 * d, (next() - 0.5) * 0.8 * d, -d]
            });
            let lanes = std::array::from_fn(|c| points.map(|p| p[c]));
            let mut fast = [NONE; 8];
            lookup8(&l, &lanes, &mut fast);
            for (k, &q) in points.iter().enumerate() {
                let slow = lookup_scalar(&l, q);
                assert_eq!(fast[k], slow, "turn {turn} lane {k}");
                match slow.why {
                    Invalidation::Valid => valid += 1,
                    Invalidation::Disoccluded => disoccluded += 1,
                    _ => off += 1,
                }
            }
        }
        assert!(valid > 100 && disoccluded > 100 && off > 100, "{valid} {disoccluded} {off}");
    }
}
