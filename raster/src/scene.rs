//! The scene model: objects are the unit of culling and of potentially visible sets
//! (thesis 3.1, 4.3). Each object is a triangle mesh with one material, either static or
//! animated by a rigid transform per frame; the previous frame's transform is what the
//! G-buffer's 3D motion vectors are made from (thesis 5.2.2).

use crate::aabb::Aabb;
use glam::{Mat4, Quat, Vec3};
use std::f32::consts::TAU;

/// Frames per second of every walkthrough and animation: frame `n` happens at `n / FPS`.
pub const FPS: f32 = 30.0;

/// An indexed triangle mesh in object space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.positions.iter())
    }

    /// Appends `other`, offsetting its indices.
    pub fn append(&mut self, other: &Mesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }
}

/// A rigid animation, evaluated at a time in seconds. Parametric rather than keyframed:
/// the dynamic objects of the test scenes need nothing more.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Animation {
    /// Rotation about the axis through `pivot`, `rate` radians per second.
    Spin { pivot: Vec3, axis: Vec3, rate: f32 },
    /// Lifted by up to `height` and set down again, once per `period` seconds.
    Lift { height: f32, period: f32 },
    /// A walking figure's part: it swings by up to `swing` radians about the horizontal
    /// axis through `pivot` (its hip or shoulder, in object space at rest) with `period`
    /// and `phase`, while the figure walks a circle of `radius` around `centre` at
    /// `speed` metres per second. At rest the figure stands at `centre + radius·x̂`.
    Walk { centre: Vec3, radius: f32, speed: f32, pivot: Vec3, swing: f32, period: f32, phase: f32 },
}

impl Animation {
    /// The object-to-world transform at time `t` seconds.
    pub fn transform(&self, t: f32) -> Mat4 {
        match *self {
            Animation::Spin { pivot, axis, rate } => {
                Mat4::from_translation(pivot)
                    * Mat4::from_quat(Quat::from_axis_angle(axis.normalize_or(Vec3::Y), rate * t))
                    * Mat4::from_translation(-pivot)
            }
            Animation::Lift { height, period } => {
                let y = height * 0.5 * (1.0 - libm::cosf(TAU * t / period));
                Mat4::from_translation(Vec3::new(0.0, y, 0.0))
            }
            Animation::Walk { centre, radius, speed, pivot, swing, period, phase } => {
                let start = centre + Vec3::new(radius, 0.0, 0.0);
                let angle = speed * t / radius.max(1e-3);
                // Walk counter-clockwise seen from above, facing along the tangent.
                let at = centre + Vec3::new(radius * libm::cosf(angle), 0.0, -radius * libm::sinf(angle));
                let limb = swing * libm::sinf(TAU * t / period + phase);
                Mat4::from_translation(at)
                    * Mat4::from_rotation_y(angle)
                    * Mat4::from_translation(pivot - start)
                    * Mat4::from_rotation_x(limb)
                    * Mat4::from_translation(-pivot)
            }
        }
    }
}

/// Whether an object moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    Static,
    Dynamic(Animation),
}

/// A surface material. `shader_cost` scales the per-fragment shading cost in the device
/// cost model (1 = the reference shader).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub albedo: Vec3,
    pub shader_cost: f32,
}

/// One object: a mesh, a material and a motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub name: String,
    pub mesh: Mesh,
    pub material: u32,
    pub motion: Motion,
    /// Object-space bounds of `mesh`, kept so per-frame world bounds are cheap.
    pub local_bounds: Aabb,
}

impl Object {
    pub fn new(name: impl Into<String>, mesh: Mesh, material: u32, motion: Motion) -> Self {
        let local_bounds = mesh.bounds();
        Object { name: name.into(), mesh, material, motion, local_bounds }
    }

    pub fn is_dynamic(&self) -> bool {
        matches!(self.motion, Motion::Dynamic(_))
    }

    /// Object-to-world transform at frame `frame`.
    pub fn transform(&self, frame: u32) -> Mat4 {
        match &self.motion {
            Motion::Static => Mat4::IDENTITY,
            Motion::Dynamic(a) => a.transform(frame as f32 / FPS),
        }
    }

    /// Transform of the previous frame, for motion vectors (frame 0 has no motion).
    pub fn previous_transform(&self, frame: u32) -> Mat4 {
        self.transform(frame.saturating_sub(1))
    }

    /// World-space bounds at `frame`.
    pub fn bounds(&self, frame: u32) -> Aabb {
        match &self.motion {
            Motion::Static => self.local_bounds,
            Motion::Dynamic(_) => self.local_bounds.transformed(&self.transform(frame)),
        }
    }
}

/// A scene: objects and the materials they refer to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    pub name: String,
    pub objects: Vec<Object>,
    pub materials: Vec<Material>,
}

impl Scene {
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.mesh.triangle_count()).sum()
    }

    /// World bounds of all objects at `frame`.
    pub fn bounds(&self, frame: u32) -> Aabb {
        self.objects.iter().fold(Aabb::EMPTY, |b, o| b.union(&o.bounds(frame)))
    }

    /// A stable 64-bit FNV-1a hash of the geometry, materials and motions: equal scenes
    /// hash equal on any machine, so generated scenes can be checked for determinism.
    pub fn geometry_hash(&self) -> u64 {
        let mut h = Fnv1a::default();
        for m in &self.materials {
            h.bytes(m.name.as_bytes());
            h.floats(&m.albedo.to_array());
            h.floats(&[m.shader_cost]);
        }
        for o in &self.objects {
            h.bytes(o.name.as_bytes());
            h.u32(o.material);
            match &o.motion {
                Motion::Static => h.u32(0),
                Motion::Dynamic(a) => {
                    h.u32(1);
                    h.bytes(format!("{a:?}").as_bytes());
                }
            }
            h.u32(o.mesh.positions.len() as u32);
            for p in &o.mesh.positions {
                h.floats(&p.to_array());
            }
            for t in &o.mesh.triangles {
                t.iter().for_each(|&i| h.u32(i));
            }
        }
        h.0
    }
}

/// FNV-1a, 64 bit: tiny, stable across versions and platforms.
struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    fn floats(&mut self, v: &[f32]) {
        v.iter().for_each(|f| self.u32(f.to_bits()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Mesh {
        Mesh { positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y], triangles: vec![[0, 1, 2]] }
    }

    #[test]
    fn hash_changes_with_geometry() {
        let mut s =
            Scene { name: "t".into(), objects: vec![Object::new("a", tri(), 0, Motion::Static)], materials: vec![] };
        let h = s.geometry_hash();
        assert_eq!(h, s.clone().geometry_hash());
        s.objects[0].mesh.positions[1].x = 1.5;
        assert_ne!(h, s.geometry_hash());
    }

    #[test]
    fn animations_start_at_rest_and_move() {
        let spin = Animation::Spin { pivot: Vec3::new(1.0, 0.0, 0.0), axis: Vec3::Y, rate: 1.0 };
        let walk = Animation::Walk {
            centre: Vec3::ZERO,
            radius: 3.0,
            speed: 1.0,
            pivot: Vec3::new(3.0, 1.0, 0.0),
            swing: 0.5,
            period: 1.0,
            phase: 0.0,
        };
        let lift = Animation::Lift { height: 2.0, period: 4.0 };
        for a in [spin, walk, lift] {
            assert!(a.transform(0.0).abs_diff_eq(Mat4::IDENTITY, 1e-5), "{a:?}");
            assert!(!a.transform(0.5).abs_diff_eq(Mat4::IDENTITY, 1e-3), "{a:?}");
        }
        // The spin pivot stays fixed.
        let p = spin.transform(2.0).transform_point3(Vec3::new(1.0, 0.0, 0.0));
        assert!(p.abs_diff_eq(Vec3::new(1.0, 0.0, 0.0), 1e-5));
        // Lifted by the full height at half a period.
        let y = lift.transform(2.0).transform_point3(Vec3::ZERO).y;
        assert!((y - 2.0).abs() < 1e-5);
    }

    #[test]
    fn dynamic_bounds_follow_transform() {
        let o = Object::new("a", tri(), 0, Motion::Dynamic(Animation::Lift { height: 2.0, period: 2.0 }));
        assert_eq!(o.bounds(0), o.local_bounds);
        let b = o.bounds(30);
        assert!((b.min.y - 2.0).abs() < 1e-5);
        assert!(o.previous_transform(0).abs_diff_eq(Mat4::IDENTITY, 0.0));
    }
}
