//! Horizon-based AO (Bavoil et al. 2008), the modern peer: per direction in screen space,
//! march `STEPS` texels outward and integrate the rise of the horizon above the tangent
//! plane, `Σ (sin h_j − sin h_{j−1}) · falloff`. One contribution is one direction, so a
//! budget of n depth fetches buys n / `STEPS` directions.

use crate::gbuffer::GBuffer;
use crate::kernel::{rotate, slot, Kernel, Request, Samples};
use glam::Vec2;

/// Depth fetches per direction.
pub const STEPS: u32 = 4;

/// Σ C(p, s_i) over the directions of `r` (eq. 5.3); `front` sees the pixels
/// of samples above the tangent plane.
#[inline]
pub fn contribution_sum<F: FnMut(usize)>(g: &GBuffer, k: &Kernel, s: &Samples, r: Request, front: &mut F) -> f32 {
    let (pp, n) = (g.position[r.pixel], g.normal[r.pixel]);
    let (px, py) = ((r.pixel as u32 % g.width) as f32 + 0.5, (r.pixel as u32 / g.width) as f32 + 0.5);
    let step = g.pixels_for(k.radius, g.depth[r.pixel]) / STEPS as f32;
    let (sn, cs) = libm::sincosf(r.rotation);
    let turn = Vec2::new(cs, sn);
    let mut sum = 0.0;
    for i in r.first..r.first + r.count {
        let (dir, jitter) = s.circle[slot(i)];
        let d = rotate(dir, turn);
        let (mut horizon, mut occlusion) = (0.0f32, 0.0f32);
        for j in 0..STEPS {
            let rho = (j as f32 + jitter) * step + 1.0;
            let q = g.pixel_clamped(px + rho * d.x, py + rho * d.y);
            if !g.valid[q] || q == r.pixel {
                continue;
            }
            let v = g.position[q] - pp;
            let dist = v.length();
            let sin = n.dot(v) / dist;
            if sin > 0.0 {
                front(q);
            }
            if sin > horizon && dist < k.radius {
                occlusion += (sin - horizon) * k.falloff(dist);
                horizon = sin;
            }
        }
        sum += 1.0 - occlusion.min(1.0);
    }
    sum
}
