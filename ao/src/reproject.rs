//! Reprojection into the previous frame from eye-linear depth and 3D motion vectors
//! (thesis 5.2.2, eq. 5.4 extended by the stored optical flow for dynamic objects), and
//! the relative depth test for disocclusions (eq. 5.8).

use crate::gbuffer::GBuffer;
use glam::{Mat4, Vec3};

/// Maps points of the current view into the previous one: `V_old · V_new⁻¹`.
pub fn view_to_previous(previous: &GBuffer, current: &GBuffer) -> Mat4 {
    previous.view * current.inv_view
}

/// Where pixel `p` of `current` was in `previous`: continuous pixel coordinates and the
/// eye-linear depth it had then (`d_new` of eq. 5.8), or `None` when it was off screen.
#[inline]
pub fn locate(previous: &GBuffer, current: &GBuffer, to_previous: &Mat4, p: usize) -> Option<(f32, f32, f32)> {
    let old: Vec3 = to_previous.transform_point3(current.position[p] + current.motion[p]);
    let d = -old.z;
    if d <= 0.0 {
        return None;
    }
    let (x, y) = previous.project(old);
    let inside = x >= 0.0 && y >= 0.0 && x < previous.width as f32 && y < previous.height as f32;
    inside.then_some((x, y, d))
}

/// The relative depth test of eq. 5.8: `|1 − d_new / d_old| < ε`.
#[inline]
pub fn same_surface(d_new: f32, d_old: f32, epsilon: f32) -> bool {
    (1.0 - d_new / d_old).abs() < epsilon
}

/// Eq. 5.8 with the old depth given as its inverse: `|1 − d_new · (1/d_old)| < ε`.
#[inline]
pub fn same_surface_inv(d_new: f32, inv_old: f32, epsilon: f32) -> bool {
    (1.0 - d_new * inv_old).abs() < epsilon
}

/// The bilinear taps around continuous coordinates (x, y): pixel index and weight, with
/// clamp-to-edge.
#[inline]
pub fn bilinear_taps(g: &GBuffer, x: f32, y: f32) -> [(usize, f32); 4] {
    // x, y ≥ 0 on screen, so fx, fy > −1 and the shifted truncation is a floor.
    let (fx, fy) = (x - 0.5, y - 0.5);
    let (x0, y0) = (((fx + 1.0) as i32 - 1) as f32, ((fy + 1.0) as i32 - 1) as f32);
    let (tx, ty) = (fx - x0, fy - y0);
    let (w, h) = (g.width as i32 - 1, g.height as i32 - 1);
    let at = |dx: i32, dy: i32| {
        let px = (x0 as i32 + dx).clamp(0, w);
        let py = (y0 as i32 + dy).clamp(0, h);
        (py * g.width as i32 + px) as usize
    };
    [(at(0, 0), (1.0 - tx) * (1.0 - ty)), (at(1, 0), tx * (1.0 - ty)), (at(0, 1), (1.0 - tx) * ty), (at(1, 1), tx * ty)]
}

/// The nearest previous pixel of `p` that passes the depth test, if any.
pub fn nearest_same_surface(
    previous: &GBuffer,
    current: &GBuffer,
    to_previous: &Mat4,
    p: usize,
    epsilon: f32,
) -> Option<usize> {
    let (x, y, d) = locate(previous, current, to_previous, p)?;
    let q = previous.pixel_clamped(x, y);
    (previous.valid[q] && same_surface(d, previous.depth[q], epsilon)).then_some(q)
}
