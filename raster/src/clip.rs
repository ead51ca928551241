//! Homogeneous clipping (Sutherland–Hodgman) of a triangle against the near and far
//! planes and a guard band around the screen. Triangles inside the guard band are not
//! clipped at all; the guard band keeps fixed-point coordinates in range (setup.rs).

use glam::Vec4;

/// Screen-space guard band, in pixels beyond each side of the viewport.
pub const GUARD_PIXELS: f32 = 4096.0;

/// A clip-space vertex with attributes that are linear in clip space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex {
    pub pos: Vec4,
    /// Per-vertex attributes (the 3D motion vector).
    pub attr: [f32; 3],
}

fn lerp(a: &ClipVertex, b: &ClipVertex, t: f32) -> ClipVertex {
    ClipVertex {
        pos: a.pos + (b.pos - a.pos) * t,
        attr: std::array::from_fn(|i| a.attr[i] + (b.attr[i] - a.attr[i]) * t),
    }
}

/// The guard band as a multiple of w, for a viewport of `width` × `height`.
pub fn guard(width: u32, height: u32) -> (f32, f32) {
    (1.0 + 2.0 * GUARD_PIXELS / width as f32, 1.0 + 2.0 * GUARD_PIXELS / height as f32)
}

/// The outcode bits of the six frustum planes.
pub const FRUSTUM: u8 = 0b11_1111;

/// The outcode bit of a point with a coordinate that is NaN or infinite: such a vertex
/// needs the setup's NaN check, whatever planes it lies beyond.
pub const NOT_FINITE: u8 = 1 << 6;

/// Which frustum planes (of the viewport itself) a clip-space point lies beyond, one bit
/// each (x, y, z beyond +w in bits 0–2; x, y beyond −w and z below 0 in bits 3–5), by
/// two vector compares (NaN lies beyond none), and [`NOT_FINITE`].
#[inline(always)]
pub fn outcode(p: Vec4) -> u8 {
    let w = p.w;
    let above = p.cmpgt(Vec4::splat(w)).bitmask() & 0b111;
    let below = p.cmplt(Vec4::new(-w, -w, 0.0, f32::NEG_INFINITY)).bitmask() & 0b111;
    (above | below << 3) as u8 | (!p.is_finite() as u8) << 6
}

/// Signed distances to the planes: near (z ≥ 0), far (z ≤ w), and the guard band.
fn distances(p: Vec4, g: (f32, f32)) -> [f32; 6] {
    [p.z, p.w - p.z, g.0 * p.w - p.x, g.0 * p.w + p.x, g.1 * p.w - p.y, g.1 * p.w + p.y]
}

/// The most triangles one triangle's clipped polygon makes as a fan: each of the six
/// planes adds at most one corner to the three, and a fan of 9 corners has 7 triangles.
pub const MAX_FAN: usize = 9 - 2;

/// Clips a triangle; returns a convex polygon (as a fan) of 0 or 3..9 vertices in `out`.
/// A vertex with a NaN coordinate yields nothing.
pub fn clip_triangle(tri: [ClipVertex; 3], g: (f32, f32), out: &mut Vec<ClipVertex>) {
    out.clear();
    if tri.iter().any(|v| !v.pos.is_finite()) {
        return;
    }
    let d: [[f32; 6]; 3] = tri.map(|v| distances(v.pos, g));
    if (0..6).all(|k| d.iter().all(|dv| dv[k] >= 0.0)) {
        out.extend_from_slice(&tri);
        return;
    }
    if (0..6).any(|k| d.iter().all(|dv| dv[k] < 0.0)) {
        return;
    }
    out.extend_from_slice(&tri);
    let mut next = Vec::with_capacity(9);
    for k in 0..6 {
        next.clear();
        for i in 0..out.len() {
            let (a, b) = (&out[i], &out[(i + 1) % out.len()]);
            let (da, db) = (distances(a.pos, g)[k], distances(b.pos, g)[k]);
            if da >= 0.0 {
                next.push(*a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                next.push(lerp(a, b, da / (da - db)));
            }
        }
        std::mem::swap(out, &mut next);
        if out.len() < 3 {
            out.clear();
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32, w: f32) -> ClipVertex {
        ClipVertex { pos: Vec4::new(x, y, z, w), attr: [0.0; 3] }
    }

    #[test]
    fn inside_is_untouched_and_behind_is_dropped() {
        let g = guard(100, 100);
        let mut out = vec![];
        let t = [v(0.0, 0.0, 0.5, 1.0), v(0.5, 0.0, 0.5, 1.0), v(0.0, 0.5, 0.5, 1.0)];
        clip_triangle(t, g, &mut out);
        assert_eq!(out, t.to_vec());
        clip_triangle([v(0.0, 0.0, -1.0, 1.0), v(0.5, 0.0, -1.0, 1.0), v(0.0, 0.5, -1.0, 1.0)], g, &mut out);
        assert!(out.is_empty());
        clip_triangle([v(f32::NAN, 0.0, 0.5, 1.0), v(0.5, 0.0, 0.5, 1.0), v(0.0, 0.5, 0.5, 1.0)], g, &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn near_crossing_is_clipped_to_the_plane() {
        let g = guard(100, 100);
        let mut out = vec![];
        clip_triangle([v(0.0, 0.0, -1.0, 0.5), v(0.5, 0.0, 0.5, 1.0), v(0.0, 0.5, 0.5, 1.0)], g, &mut out);
        assert_eq!(out.len(), 4);
        assert!(out.iter().all(|c| c.pos.z >= -1e-6));
    }

    /// The arena's slabs are sized by this bound (`MAX_FAN` triangles a triangle).
    #[test]
    fn a_clipped_polygon_has_at_most_max_fan_triangles() {
        let g = guard(100, 100);
        let mut out = vec![];
        let mut rng = crate::test_rng::Lcg::new(11);
        let mut most = 0;
        for _ in 0..20_000 {
            // Corners up to 300 w from the axis, through the near and far planes.
            let mut c = || {
                let w = 0.1 + rng.unit() as f32;
                let mut r = || (rng.unit() as f32 - 0.5) * 600.0 * w;
                v(r(), r(), (rng.unit() as f32 - 0.3) * 3.0 * w, w)
            };
            clip_triangle([c(), c(), c()], g, &mut out);
            most = most.max(out.len());
        }
        // The search reaches polygons cut by several planes (8 corners with this seed).
        assert!((7..=MAX_FAN + 2).contains(&most), "{most} corners");
    }
}
