//! What every screen-space estimator shares: the world-space sampling radius and its
//! falloff, depth bias, tangent frames and the sample table.

use crate::halton::halton3;
use glam::{Vec2, Vec3};

/// Number of precomputed Halton points; sample indices wrap around it.
pub const TABLE: usize = 8192;

/// The AO kernel: occluders count within `radius` (world units) with the linear falloff
/// `1 − d/radius`, the same for the screen-space estimators and the ray-traced reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernel {
    pub radius: f32,
    /// Relative depth bias of the depth comparisons, against self-occlusion.
    pub bias: f32,
}

impl Default for Kernel {
    fn default() -> Self {
        Kernel { radius: 1.0, bias: 2e-3 }
    }
}

impl Kernel {
    /// Occlusion weight of an occluder at distance `d`.
    #[inline]
    pub fn falloff(&self, d: f32) -> f32 {
        (1.0 - d / self.radius).max(0.0)
    }
}

/// The shared sample tables, precomputed from the 3D Halton sequence as a shader keeps
/// them in a texture (thesis 5.2.1), so no sample costs a trigonometric function.
#[derive(Clone, Debug)]
pub struct Samples {
    pub points: Vec<[f32; 3]>,
    /// Cosine-distributed unit directions in tangent space (z along the normal) scaled by
    /// a uniform distance in [0, 1] (Ritschel).
    pub hemisphere: Vec<Vec3>,
    /// `hemisphere` as three coordinate arrays with the first 8 entries repeated at the
    /// end, so 8 consecutive samples load from any slot (the SIMD kernel).
    pub hemisphere_soa: [Vec<f32>; 3],
    /// Uniform directions on the sphere scaled by a uniform distance (Crytek).
    pub sphere: Vec<Vec3>,
    /// Points in the unit disk, uniform by area (Fox & Compton).
    pub disk: Vec<Vec2>,
    /// Unit screen directions and a step jitter in [0, 1) (HBAO).
    pub circle: Vec<(Vec2, f32)>,
}

impl Default for Samples {
    fn default() -> Self {
        let points = halton3(TABLE);
        let angle = |v: f32| {
            let (s, c) = libm::sincosf(std::f32::consts::TAU * v);
            Vec2::new(c, s)
        };
        let hemisphere: Vec<Vec3> =
            points.iter().map(|u| cosine_direction(u[0], u[1], Vec3::X, Vec3::Y, Vec3::Z) * u[2]).collect();
        let soa = |c: usize| (0..TABLE + 8).map(|i| hemisphere[i % TABLE][c]).collect();
        let hemisphere_soa = [soa(0), soa(1), soa(2)];
        let sphere = points
            .iter()
            .map(|u| {
                let z = 1.0 - 2.0 * u[0];
                (angle(u[1]) * (1.0 - z * z).max(0.0).sqrt()).extend(z) * u[2]
            })
            .collect();
        let disk = points.iter().map(|u| angle(u[1]) * u[0].sqrt()).collect();
        let circle = points.iter().map(|u| (angle(u[0]), u[1])).collect();
        Samples { points, hemisphere, hemisphere_soa, sphere, disk, circle }
    }
}

/// Index into the tables (indices wrap around them).
#[inline]
pub fn slot(i: u32) -> usize {
    i as usize % TABLE
}

/// Rotates a 2D offset by the angle whose (cos, sin) is `r`.
#[inline]
pub fn rotate(v: Vec2, r: Vec2) -> Vec2 {
    Vec2::new(v.x * r.x - v.y * r.y, v.x * r.y + v.y * r.x)
}

/// One estimator evaluation: contributions `first .. first + count` of the sample table
/// at `pixel`, the kernel turned by `rotation` (radians).
#[derive(Clone, Copy, Debug)]
pub struct Request {
    pub pixel: usize,
    pub first: u32,
    pub count: u32,
    pub rotation: f32,
}

/// An orthonormal tangent frame around `n`, turned by `angle` about it.
#[inline]
pub fn tangent_frame(n: Vec3, angle: f32) -> (Vec3, Vec3) {
    let (t0, b0) = n.any_orthonormal_pair();
    if angle == 0.0 {
        return (t0, b0);
    }
    let (s, c) = libm::sincosf(angle);
    let t = t0 * c + b0 * s;
    (t, n.cross(t))
}

/// Cosine-weighted direction in a tangent frame from two uniform numbers.
#[inline]
pub fn cosine_direction(u: f32, v: f32, t: Vec3, b: Vec3, n: Vec3) -> Vec3 {
    let r = u.sqrt();
    let (s, c) = libm::sincosf(std::f32::consts::TAU * v);
    t * (r * c) + b * (r * s) + n * (1.0 - u).max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_frames_are_orthonormal() {
        for n in [Vec3::X, Vec3::new(0.3, -0.8, 0.52).normalize(), -Vec3::Z] {
            for a in [0.0, 1.0, 4.0] {
                let (t, b) = tangent_frame(n, a);
                assert!((t.length() - 1.0).abs() < 1e-5 && (b.length() - 1.0).abs() < 1e-5);
                assert!(t.dot(n).abs() < 1e-5 && b.dot(n).abs() < 1e-5 && t.dot(b).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn cosine_directions_have_the_cosine_mean() {
        // E[cos θ] under a cosine-weighted hemisphere is 2/3.
        let s = Samples::default();
        let n = Vec3::Y;
        let (t, b) = tangent_frame(n, 0.0);
        let mean = s.points.iter().map(|p| cosine_direction(p[0], p[1], t, b, n).dot(n)).sum::<f32>() / TABLE as f32;
        assert!((mean - 2.0 / 3.0).abs() < 2e-3, "{mean}");
    }
}
