//! Crytek-style SSAO (Mittring 2007): points in a sphere around the pixel, no normals; a
//! point behind the depth buffer (within the radius) counts as blocked. Half the sphere lies
//! inside a flat surface, so flat regions settle at 0.5: the method's known grey bias,
//! kept here rather than normalised away.

use crate::gbuffer::GBuffer;
use crate::kernel::{rotate, slot, Kernel, Request, Samples};
use glam::Vec2;

/// Σ C(p, s_i) over the samples of `r` (eq. 5.3); `front` sees the pixels of
/// samples in front of the tangent plane.
#[inline]
pub fn contribution_sum<F: FnMut(usize)>(g: &GBuffer, k: &Kernel, s: &Samples, r: Request, front: &mut F) -> f32 {
    let (pp, n) = (g.position[r.pixel], g.normal[r.pixel]);
    let (sn, cs) = libm::sincosf(r.rotation);
    let turn = Vec2::new(cs, sn);
    let mut sum = 0.0;
    for i in r.first..r.first + r.count {
        let l = s.sphere[slot(i)];
        // The kernel turns about the view axis (Crytek has no normals).
        let dir = rotate(l.truncate(), turn).extend(l.z);
        let sp = pp + dir * k.radius;
        let zs = -sp.z;
        if zs <= 0.0 {
            sum += 1.0;
            continue;
        }
        let (x, y) = g.project(sp);
        let q = g.pixel_clamped(x, y);
        let zq = g.depth[q];
        let blocked = zq < zs * (1.0 - k.bias) && zs - zq < k.radius;
        sum += if blocked { 0.0 } else { 1.0 };
        if dir.dot(n) > 0.0 {
            front(q);
        }
    }
    sum
}
