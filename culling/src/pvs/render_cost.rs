//! The render cost model of thesis 3.3.1: the expected rendering time of a view space
//! partition, c_r = Σ_V p(V)·r(PVS_V) (eq. 3.1), with r(PVS_V) = Σ_{O ∈ PVS_V} r̄(O, V)
//! and r̄(O, V) = max(a, b·t_O, c·p_O): a per-object (draw call) floor, a per-triangle and a
//! per-pixel term. The constants come from a device cost profile, whose file gives their
//! sources: a = CPU cost of a draw, b = GPU cost per triangle, c = GPU cost per shaded,
//! depth-tested fragment.

use glam::Vec3;
use vislab_raster::device::CostProfile;
use vislab_raster::Aabb;

/// r̄'s constants (µs) and the screen that turns solid angles into pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderCostModel {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub width: u32,
    pub height: u32,
    /// Vertical field of view in radians.
    pub fov_y: f32,
}

impl RenderCostModel {
    /// The model of a device profile for a `width` × `height` screen.
    pub fn from_profile(p: &CostProfile, width: u32, height: u32, fov_y: f32) -> RenderCostModel {
        RenderCostModel {
            a: p.cpu_draw_us,
            b: p.gpu_triangle_ns * 1e-3,
            c: (p.gpu_fragment_ns + p.gpu_shaded_fragment_ns) * 1e-3,
            width,
            height,
            fov_y,
        }
    }

    /// Pixels an object with `bounds` covers seen from `eye` (bounding sphere, at most
    /// the screen).
    pub fn projected_pixels(&self, bounds: &Aabb, eye: Vec3) -> f64 {
        let centre = (bounds.min + bounds.max) * 0.5;
        let r = ((bounds.max - bounds.min) * 0.5).length() as f64;
        let d2 = (centre - eye).length_squared() as f64;
        let screen = self.width as f64 * self.height as f64;
        if d2 <= r * r {
            return screen;
        }
        // Pixels per unit of tangent-plane area at distance 1, vertically.
        let f = self.height as f64 / (2.0 * libm::tan(self.fov_y as f64 * 0.5));
        (std::f64::consts::PI * r * r / (d2 - r * r) * f * f).min(screen)
    }

    /// r̄(O, V) of an object with `triangles` triangles and `bounds`, its pixels averaged
    /// over the centre and corners of the cell (3.3.1: "estimated from some points in the
    /// cell").
    pub fn object_cost(&self, triangles: u64, bounds: &Aabb, cell: &Aabb) -> f64 {
        self.a.max(self.b * triangles as f64).max(self.c * self.pixels(bounds, cell))
    }

    /// The pixels of an object with `bounds` averaged over the centre and corners of
    /// `cell`.
    pub fn pixels(&self, bounds: &Aabb, cell: &Aabb) -> f64 {
        let points = cell_points(cell);
        points.iter().map(|&p| self.projected_pixels(bounds, p)).sum::<f64>() / points.len() as f64
    }
}

/// The centre and the eight corners of a box.
pub fn cell_points(b: &Aabb) -> [Vec3; 9] {
    let c = (b.min + b.max) * 0.5;
    std::array::from_fn(|i| {
        if i == 8 {
            return c;
        }
        Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

/// The volume of a box (p(V) = Vol_V / Vol_total for uniformly distributed viewpoints).
pub fn volume(b: &Aabb) -> f64 {
    let e = (b.max - b.min).max(Vec3::ZERO);
    e.x as f64 * e.y as f64 * e.z as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> RenderCostModel {
        RenderCostModel { a: 4.0, b: 0.003, c: 0.00016, width: 1024, height: 768, fov_y: 1.0 }
    }

    #[test]
    fn projected_pixels_follow_the_inverse_square_and_saturate() {
        let m = model();
        let b = Aabb { min: Vec3::splat(-0.5), max: Vec3::splat(0.5) };
        let near = m.projected_pixels(&b, Vec3::new(0.0, 0.0, 20.0));
        let far = m.projected_pixels(&b, Vec3::new(0.0, 0.0, 40.0));
        assert!((near / far - (1600.0 - 0.75) / (400.0 - 0.75)).abs() < 1e-6);
        assert_eq!(m.projected_pixels(&b, Vec3::ZERO), 1024.0 * 768.0);
    }

    #[test]
    fn object_cost_is_the_largest_term() {
        let m = model();
        let b = Aabb { min: Vec3::splat(-0.5), max: Vec3::splat(0.5) };
        let far = Aabb { min: Vec3::splat(1e4), max: Vec3::splat(1e4 + 1.0) };
        assert_eq!(m.object_cost(10, &b, &far), 4.0); // draw-call floor
        assert!((m.object_cost(1_000_000, &b, &far) - 3000.0).abs() < 1e-9); // triangles
        let inside = Aabb { min: Vec3::splat(-0.1), max: Vec3::splat(0.1) };
        assert!((m.object_cost(10, &b, &inside) - 0.00016 * 1024.0 * 768.0).abs() < 1e-6);
        // pixels
    }
}
