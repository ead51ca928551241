//! Ritschel et al. 2009 (SSDO's occlusion part): sample points in the normal-oriented
//! hemisphere, cosine-distributed in direction and uniform in distance; a point hidden
//! behind the depth buffer (within the radius, the range check) is blocked.
//!
//! A thick occluder at distance d along a direction hides a uniformly placed point with
//! probability 1 − d/R, so in expectation this is the cosine-weighted visibility with the
//! kernel's linear falloff — the same integral the ray-traced reference computes.
//!
//! Samples are evaluated 8 at a time by an AVX2 kernel where the CPU has one
//! ([`simd`]), with the scalar twin [`Pixel::batch_scalar`] giving identical results.

use crate::gbuffer::GBuffer;
use crate::kernel::{slot, tangent_frame, Kernel, Request, Samples};
use glam::Vec3;

/// Per-pixel constants of the sample loop: the kernel frame scaled by the radius and
/// the projection folded into two multipliers per axis.
#[derive(Clone, Copy, Debug)]
pub struct Pixel {
    origin: Vec3,
    t: Vec3,
    b: Vec3,
    n: Vec3,
    ax: f32,
    cx: f32,
    ay: f32,
    cy: f32,
    x_max: f32,
    y_max: f32,
    width: u32,
    keep: f32,
    radius: f32,
}

impl Pixel {
    #[inline]
    pub fn new(g: &GBuffer, k: &Kernel, r: &Request) -> Pixel {
        let (n, d) = (g.normal[r.pixel], g.depth[r.pixel]);
        let (t, b) = tangent_frame(n, r.rotation);
        let (w, h) = (g.width as f32, g.height as f32);
        Pixel {
            origin: g.position[r.pixel] + n * (k.bias * d),
            t: t * k.radius,
            b: b * k.radius,
            n: n * k.radius,
            ax: g.projection.x_axis.x * 0.5 * w,
            cx: 0.5 * w,
            ay: g.projection.y_axis.y * 0.5 * h,
            cy: 0.5 * h,
            x_max: w - 1.0,
            y_max: h - 1.0,
            width: g.width,
            keep: 1.0 - k.bias,
            radius: k.radius,
        }
    }

    /// One sample at table slot `i`: whether it is unblocked, and its pixel when it lies
    /// in front of the camera.
    #[inline]
    pub fn one(&self, depth: &[f32], s: &Samples, i: usize) -> (bool, Option<u32>) {
        let [hx, hy, hz] = &s.hemisphere_soa;
        let sx = self.origin.x + self.t.x * hx[i] + self.b.x * hy[i] + self.n.x * hz[i];
        let sy = self.origin.y + self.t.y * hx[i] + self.b.y * hy[i] + self.n.y * hz[i];
        let sz = self.origin.z + self.t.z * hx[i] + self.b.z * hy[i] + self.n.z * hz[i];
        let zs = -sz;
        if zs <= 0.0 {
            return (true, None);
        }
        let x = (sx * self.ax / zs + self.cx).max(0.0).min(self.x_max);
        let y = (self.cy - sy * self.ay / zs).max(0.0).min(self.y_max);
        let q = y as u32 * self.width + x as u32;
        let zq = depth[q as usize];
        let blocked = zq < zs * self.keep && zs - zq < self.radius;
        (!blocked, Some(q))
    }

    /// Eight samples from slot `i` (the scalar twin of [`simd::batch`]): the unblocked
    /// count, the pixels, and a mask of the lanes in front of the camera.
    pub fn batch_scalar(&self, depth: &[f32], s: &Samples, i: usize, qs: &mut [u32; 8]) -> (u32, u8) {
        let (mut unblocked, mut mask) = (0, 0u8);
        for (lane, q) in qs.iter_mut().enumerate() {
            let (free, pixel) = self.one(depth, s, i + lane);
            unblocked += free as u32;
            if let Some(p) = pixel {
                *q = p;
                mask |= 1 << lane;
            }
        }
        (unblocked, mask)
    }
}

/// Σ C(p, s_i) over the samples of `r` (eq. 5.3); `front` sees the pixel of every
/// sample (all lie in front of the tangent plane).
#[inline]
pub fn contribution_sum<F: FnMut(usize)>(g: &GBuffer, k: &Kernel, s: &Samples, r: Request, front: &mut F) -> f32 {
    let px = Pixel::new(g, k, &r);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("popcnt") {
        // SAFETY: AVX2 and POPCNT are present (checked above).
        return unsafe { simd::sum(&px, &g.depth, s, r.first, r.count, front) };
    }
    px.sum_scalar(&g.depth, s, r.first, r.count, front)
}

impl Pixel {
    /// The sample loop in plain code: batches of eight through the scalar twin, then the
    /// rest one by one.
    pub fn sum_scalar<F: FnMut(usize)>(
        &self,
        depth: &[f32],
        s: &Samples,
        first: u32,
        count: u32,
        front: &mut F,
    ) -> f32 {
        self.sum_with(depth, s, first, count, front, |i, qs| self.batch_scalar(depth, s, i, qs))
    }

    /// The sample loop: batches of eight from `batch`, then the rest one by one.
    #[inline(always)]
    fn sum_with<F: FnMut(usize)>(
        &self,
        depth: &[f32],
        s: &Samples,
        first: u32,
        count: u32,
        front: &mut F,
        mut batch: impl FnMut(usize, &mut [u32; 8]) -> (u32, u8),
    ) -> f32 {
        let (mut i, end) = (first, first + count);
        let mut unblocked = 0u32;
        let mut qs = [0u32; 8];
        while end - i >= 8 {
            let (n, mask) = batch(slot(i), &mut qs);
            unblocked += n;
            visit(&qs, mask, front);
            i += 8;
        }
        unblocked as f32 + self.tail(depth, s, i, end, front)
    }

    /// Samples `i .. end` one by one.
    #[inline]
    fn tail<F: FnMut(usize)>(&self, depth: &[f32], s: &Samples, mut i: u32, end: u32, front: &mut F) -> f32 {
        let mut unblocked = 0u32;
        while i < end {
            let (free, q) = self.one(depth, s, slot(i));
            unblocked += free as u32;
            if let Some(q) = q {
                front(q as usize);
            }
            i += 1;
        }
        unblocked as f32
    }
}

/// Calls `front` with the pixels of the lanes set in `mask`.
#[inline]
fn visit<F: FnMut(usize)>(qs: &[u32; 8], mask: u8, front: &mut F) {
    for (lane, &q) in qs.iter().enumerate() {
        if mask & (1 << lane) != 0 {
            front(q as usize);
        }
    }
}

/// The AVX2 kernel: eight hemisphere samples per call.
pub mod simd {
    use super::Pixel;
    use crate::kernel::Samples;

    /// [`Pixel::sum_scalar`] with the batches in AVX2, all in one function so the
    /// per-pixel constants stay in registers.
    ///
    /// # Safety
    /// The CPU must support AVX2 and POPCNT (see [`batch`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,popcnt")]
    pub unsafe fn sum<F: FnMut(usize)>(
        p: &Pixel,
        depth: &[f32],
        s: &Samples,
        first: u32,
        count: u32,
        front: &mut F,
    ) -> f32 {
        // SAFETY (both calls): this function runs only with AVX2 and POPCNT present (its
        // contract).
        if count == 8 {
            // One batch (TSSAO's k₂ = 8), no loop: its constants need not be hoisted out
            // of a loop and spilled.
            let mut qs = [0u32; 8];
            let (unblocked, mask) = unsafe { batch(p, depth, s, super::slot(first), &mut qs) };
            super::visit(&qs, mask, front);
            return unblocked as f32;
        }
        p.sum_with(depth, s, first, count, front, |i, qs| unsafe { batch(p, depth, s, i, qs) })
    }

    /// Eight samples from slot `i`, with AVX2 and POPCNT when the CPU has them, else the scalar twin.
    #[inline]
    pub fn batch_or_scalar(p: &Pixel, depth: &[f32], s: &Samples, i: usize, qs: &mut [u32; 8]) -> (u32, u8) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("popcnt") {
            // SAFETY: AVX2 and POPCNT are present (checked above).
            return unsafe { batch(p, depth, s, i, qs) };
        }
        p.batch_scalar(depth, s, i, qs)
    }

    /// [`Pixel::batch_scalar`] in AVX2: the same operations in the same order (no FMA),
    /// so results are bit-identical.
    ///
    /// # Safety
    /// The CPU must support AVX2 and POPCNT. Memory safety holds for any input: the tables hold
    /// `TABLE + 8` entries and `i < TABLE`; pixel coordinates are clamped to the screen
    /// before the gather, so every gathered index lies inside `depth` (the screen).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,popcnt")]
    #[inline]
    pub unsafe fn batch(p: &Pixel, depth: &[f32], s: &Samples, i: usize, qs: &mut [u32; 8]) -> (u32, u8) {
        use std::arch::x86_64::*;
        let [hx, hy, hz] = &s.hemisphere_soa;
        assert!(i + 8 <= hx.len() && i + 8 <= hy.len() && i + 8 <= hz.len());
        assert!(depth.len() as u64 >= (p.y_max as u64 + 1) * p.width as u64);
        let (lx, ly, lz) = (
            _mm256_loadu_ps(hx.as_ptr().add(i)),
            _mm256_loadu_ps(hy.as_ptr().add(i)),
            _mm256_loadu_ps(hz.as_ptr().add(i)),
        );
        let axis = |o: f32, t: f32, b: f32, n: f32| {
            let a = _mm256_add_ps(_mm256_set1_ps(o), _mm256_mul_ps(_mm256_set1_ps(t), lx));
            let a = _mm256_add_ps(a, _mm256_mul_ps(_mm256_set1_ps(b), ly));
            _mm256_add_ps(a, _mm256_mul_ps(_mm256_set1_ps(n), lz))
        };
        let sx = axis(p.origin.x, p.t.x, p.b.x, p.n.x);
        let sy = axis(p.origin.y, p.t.y, p.b.y, p.n.y);
        let sz = axis(p.origin.z, p.t.z, p.b.z, p.n.z);
        let zs = _mm256_xor_ps(sz, _mm256_set1_ps(-0.0));
        let zero = _mm256_setzero_ps();
        let ahead = _mm256_cmp_ps::<_CMP_GT_OQ>(zs, zero);
        let x = _mm256_add_ps(_mm256_div_ps(_mm256_mul_ps(sx, _mm256_set1_ps(p.ax)), zs), _mm256_set1_ps(p.cx));
        let y = _mm256_sub_ps(_mm256_set1_ps(p.cy), _mm256_div_ps(_mm256_mul_ps(sy, _mm256_set1_ps(p.ay)), zs));
        // max(NaN, 0) is 0 here as in f32::max, so behind-camera lanes stay in range.
        let x = _mm256_min_ps(_mm256_max_ps(x, zero), _mm256_set1_ps(p.x_max));
        let y = _mm256_min_ps(_mm256_max_ps(y, zero), _mm256_set1_ps(p.y_max));
        let q = _mm256_add_epi32(
            _mm256_mullo_epi32(_mm256_cvttps_epi32(y), _mm256_set1_epi32(p.width as i32)),
            _mm256_cvttps_epi32(x),
        );
        let zq = _mm256_i32gather_ps::<4>(depth.as_ptr(), q);
        let closer = _mm256_cmp_ps::<_CMP_LT_OQ>(zq, _mm256_mul_ps(zs, _mm256_set1_ps(p.keep)));
        let near = _mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_sub_ps(zs, zq), _mm256_set1_ps(p.radius));
        let blocked = _mm256_and_ps(_mm256_and_ps(closer, near), ahead);
        _mm256_storeu_si256(qs.as_mut_ptr().cast(), q);
        let blocked_lanes = _mm256_movemask_ps(blocked).count_ones();
        (8 - blocked_lanes, _mm256_movemask_ps(ahead) as u8)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A G-buffer of a floor seen from above at an angle, its right half 0.6 lower (a
    /// step), with a background corner, so samples hit, miss and leave the screen.
    fn scene() -> GBuffer {
        let (w, h) = (37u32, 23u32);
        let n = (w * h) as usize;
        let projection = glam::camera::rh::proj::directx::perspective(1.0, w as f32 / h as f32, 0.1, 100.0);
        let mut g = GBuffer::background(w, h, glam::Mat4::IDENTITY, projection);
        let normal = Vec3::new(0.0, 1.0, 0.3).normalize();
        for i in 0..n {
            let (x, y) = ((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
            if x > 33.0 && y < 5.0 {
                continue;
            }
            let ndc = (2.0 * x / w as f32 - 1.0, 1.0 - 2.0 * y / h as f32);
            let dir = Vec3::new(ndc.0 / g.projection.x_axis.x, ndc.1 / g.projection.y_axis.y, -1.0);
            let p0 = Vec3::new(0.0, if x > 18.0 { -1.6 } else { -1.0 }, -3.0);
            let t = p0.dot(normal) / dir.dot(normal);
            g.position[i] = dir * t;
            g.normal[i] = normal;
            g.depth[i] = t;
            g.inv_depth[i] = 1.0 / t;
            g.valid[i] = true;
        }
        g
    }

    #[test]
    fn simd_batches_equal_the_scalar_twin() {
        let g = scene();
        let s = Samples::default();
        let mut checked = 0;
        for radius in [0.05, 0.7, 30.0] {
            let k = Kernel { radius, ..Kernel::default() };
            for pixel in (0..g.len()).filter(|&p| g.valid[p]).step_by(7) {
                let r = Request { pixel, first: 0, count: 8, rotation: pixel as f32 * 0.37 };
                let px = Pixel::new(&g, &k, &r);
                for i in (0..crate::kernel::TABLE).step_by(509) {
                    let (mut a, mut b) = ([0u32; 8], [0u32; 8]);
                    let fast = simd::batch_or_scalar(&px, &g.depth, &s, i, &mut a);
                    let slow = px.batch_scalar(&g.depth, &s, i, &mut b);
                    assert_eq!(fast, slow, "pixel {pixel} slot {i}");
                    for lane in (0..8).filter(|l| slow.1 & (1 << l) != 0) {
                        assert_eq!(a[lane], b[lane]);
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 1000);
    }

    #[test]
    fn the_simd_loop_equals_the_scalar_loop_with_the_same_pixels_seen() {
        let g = scene();
        let s = Samples::default();
        let k = Kernel { radius: 0.9, ..Kernel::default() };
        for pixel in (0..g.len()).filter(|&p| g.valid[p]).step_by(11) {
            for (first, count) in [(0, 32), (8189, 13), (77, 5), (8190, 8), (40, 8)] {
                let r = Request { pixel, first, count, rotation: 1.3 };
                let (mut a, mut b) = (vec![], vec![]);
                let fast = contribution_sum(&g, &k, &s, r, &mut |q| a.push(q));
                let slow = Pixel::new(&g, &k, &r).sum_scalar(&g.depth, &s, first, count, &mut |q| b.push(q));
                assert_eq!((fast, a), (slow, b), "pixel {pixel} first {first}");
            }
        }
    }

    #[test]
    fn a_plane_is_unoccluded_and_a_step_occludes() {
        let g = scene();
        let s = Samples::default();
        let k = Kernel { radius: 1.5, ..Kernel::default() };
        let at = |x: u32, y: u32| {
            let pixel = (y * g.width + x) as usize;
            let r = Request { pixel, first: 0, count: 256, rotation: 0.0 };
            contribution_sum(&g, &k, &s, r, &mut |_| {}) / 256.0
        };
        // Pixels are ~9 cm here: a few low samples fall behind a neighbouring pixel centre.
        assert!(at(6, 15) > 0.93, "{}", at(6, 15));
        // On the lower half next to the step the upper half rises as a wall.
        assert!(at(19, 15) < at(30, 15) - 0.05, "{} {}", at(19, 15), at(30, 15));
    }
}
