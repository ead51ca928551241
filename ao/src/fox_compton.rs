//! Fox & Compton 2008: samples in a screen-space disk around the pixel, each read back as
//! a world-space point; occlusion is the cosine between the normal and the direction to
//! that point, times the distance falloff. The disk radius follows the pixel's depth
//! (thesis 5.3: radius times w), so it always covers the same world-space size and the
//! result does not change under zoom.

use crate::gbuffer::GBuffer;
use crate::kernel::{rotate, slot, Kernel, Request, Samples};
use glam::Vec2;

/// Σ C(p, s_i) over the samples of `r` (eq. 5.3); `front` sees the pixels of
/// samples in front of the tangent plane.
#[inline]
pub fn contribution_sum<F: FnMut(usize)>(g: &GBuffer, k: &Kernel, s: &Samples, r: Request, front: &mut F) -> f32 {
    let (pp, n) = (g.position[r.pixel], g.normal[r.pixel]);
    let (px, py) = ((r.pixel as u32 % g.width) as f32 + 0.5, (r.pixel as u32 / g.width) as f32 + 0.5);
    let r_px = g.pixels_for(k.radius, g.depth[r.pixel]);
    let (sn, cs) = libm::sincosf(r.rotation);
    let turn = Vec2::new(cs, sn) * r_px;
    let mut sum = 0.0;
    for i in r.first..r.first + r.count {
        let o = rotate(s.disk[slot(i)], turn);
        let q = g.pixel_clamped(px + o.x, py + o.y);
        if !g.valid[q] || q == r.pixel {
            sum += 1.0;
            continue;
        }
        let v = g.position[q] - pp;
        let dist = v.length();
        let cos = n.dot(v) / dist;
        if cos > 0.0 {
            front(q);
        }
        sum += 1.0 - cos.max(0.0) * k.falloff(dist);
    }
    sum
}
