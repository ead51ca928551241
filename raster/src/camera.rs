//! Perspective camera, view and projection matrices, frustum planes and the
//! box–frustum test used by view-frustum culling.

use crate::aabb::Aabb;
use glam::{Mat4, Vec3, Vec4};

/// A perspective pinhole camera. Right-handed, looking along `forward`; depth maps to
/// [0, 1] between `near` and `far` (the wgpu convention).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub forward: Vec3,
    pub up: Vec3,
    /// Vertical field of view in radians.
    pub fov_y: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    pub fn look_at(position: Vec3, target: Vec3, fov_y: f32, near: f32, far: f32) -> Self {
        let forward = (target - position).try_normalize().unwrap_or(Vec3::NEG_Z);
        let up = if forward.cross(Vec3::Y).length_squared() < 1e-8 { Vec3::Z } else { Vec3::Y };
        Camera { position, forward, up, fov_y, near, far }
    }

    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_to_mat4(self.position, self.forward, self.up)
    }

    pub fn projection(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect, self.near, self.far)
    }

    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }
}

/// Where a box lies with respect to a frustum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Containment {
    Outside,
    Intersecting,
    Inside,
}

/// Six planes `n·p + d ≥ 0` inside, normalised, extracted from a view-projection matrix
/// (Gribb and Hartmann): left, right, bottom, top, near, far.
#[derive(Clone, Copy, Debug)]
pub struct Frustum {
    pub planes: [Vec4; 6],
}

impl Frustum {
    pub fn from_view_projection(m: &Mat4) -> Self {
        let r = [m.row(0), m.row(1), m.row(2), m.row(3)];
        let raw = [r[3] + r[0], r[3] - r[0], r[3] + r[1], r[3] - r[1], r[2], r[3] - r[2]];
        let planes = raw.map(|p| {
            let len = p.truncate().length();
            if len > 0.0 {
                p / len
            } else {
                p
            }
        });
        Frustum { planes }
    }

    /// Classifies a box with the n/p-vertex test: outside if its most positive corner is
    /// behind a plane, inside if its most negative corner is in front of all planes.
    /// Conservative: a box near a frustum corner may be called intersecting while outside.
    pub fn classify(&self, b: &Aabb) -> Containment {
        let mut inside = true;
        for p in &self.planes {
            let n = p.truncate();
            let pos = Vec3::select(n.cmpge(Vec3::ZERO), b.max, b.min);
            let neg = Vec3::select(n.cmpge(Vec3::ZERO), b.min, b.max);
            if n.dot(pos) + p.w < 0.0 {
                return Containment::Outside;
            }
            if n.dot(neg) + p.w < 0.0 {
                inside = false;
            }
        }
        if inside {
            Containment::Inside
        } else {
            Containment::Intersecting
        }
    }

    pub fn contains_point(&self, q: Vec3) -> bool {
        self.planes.iter().all(|p| p.truncate().dot(q) + p.w >= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frustum() -> Frustum {
        let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 90f32.to_radians(), 1.0, 100.0);
        Frustum::from_view_projection(&cam.view_projection(1.0))
    }

    fn cube(c: Vec3, h: f32) -> Aabb {
        Aabb::new(c - h, c + h)
    }

    #[test]
    fn box_in_front_is_inside() {
        assert_eq!(frustum().classify(&cube(Vec3::new(0.0, 0.0, -10.0), 1.0)), Containment::Inside);
    }

    #[test]
    fn box_behind_or_beyond_far_is_outside() {
        let f = frustum();
        assert_eq!(f.classify(&cube(Vec3::new(0.0, 0.0, 10.0), 1.0)), Containment::Outside);
        assert_eq!(f.classify(&cube(Vec3::new(0.0, 0.0, -200.0), 1.0)), Containment::Outside);
        // 90° field of view: x = -z is the side plane; (30, 0, -10) is far to the right.
        assert_eq!(f.classify(&cube(Vec3::new(30.0, 0.0, -10.0), 1.0)), Containment::Outside);
        assert_eq!(f.classify(&cube(Vec3::new(0.0, -30.0, -10.0), 1.0)), Containment::Outside);
    }

    #[test]
    fn box_on_a_plane_or_around_the_eye_intersects() {
        let f = frustum();
        assert_eq!(f.classify(&cube(Vec3::new(10.0, 0.0, -10.0), 1.0)), Containment::Intersecting);
        assert_eq!(f.classify(&cube(Vec3::ZERO, 5.0)), Containment::Intersecting);
        assert_eq!(f.classify(&cube(Vec3::new(0.0, 0.0, -100.0), 1.0)), Containment::Intersecting);
    }

    #[test]
    fn points() {
        let f = frustum();
        assert!(f.contains_point(Vec3::new(0.0, 0.0, -5.0)));
        assert!(f.contains_point(Vec3::new(4.9, 4.9, -5.0)));
        assert!(!f.contains_point(Vec3::new(5.1, 0.0, -5.0)));
        assert!(!f.contains_point(Vec3::new(0.0, 0.0, -0.5)));
    }
}
