//! Global visibility sampling (thesis 3.2): each sample casts a forward and a backward
//! ray through a point of view space; the free segment between their hits is a
//! *visibility segment* that sees the objects at its ends. A ray that misses is clipped to
//! the view-space box; a segment that sees no object is dropped. A ray that first hits a
//! back face started inside a solid: its origin moves to the hit and it is cast again, so
//! no segment lies in empty view space (fig. 3.2; needs closed, consistently oriented
//! meshes, which the procedural scenes are).

use glam::{Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use rayon::prelude::*;
use std::time::Duration;
use vislab_raster::halton::halton;
use vislab_raster::{Aabb, Scene};

/// How sample origins and directions are drawn (3.2.1), from a 5D Halton sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Distribution {
    /// A uniform point in the view-space box and a uniform direction.
    PointDirection,
    /// Two uniform points in the box: origin and the direction towards the second.
    TwoPoint,
    /// A point on a triangle (by area) and a cosine-weighted direction off its surface.
    ObjectSurface,
    /// The three in turn.
    Mixture,
}

impl Distribution {
    pub fn parse(s: &str) -> Option<Distribution> {
        Some(match s {
            "point-direction" => Distribution::PointDirection,
            "two-point" => Distribution::TwoPoint,
            "object-surface" => Distribution::ObjectSurface,
            "mixture" => Distribution::Mixture,
            _ => return None,
        })
    }
}

/// A visibility segment: every point on it sees the objects at its ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub a: Vec3,
    pub b: Vec3,
    /// The objects hit at `a` and at `b` (none where the ray left the view space).
    pub objects: [Option<u32>; 2],
    /// The scene triangles hit at `a` and at `b` (indices into the scene's triangles in
    /// object order; the object space partition of thesis 3.5 links segments to them).
    pub triangles: [Option<u32>; 2],
}

/// How many times a ray is re-cast after back-face hits before it gives up.
const MAX_RECASTS: u32 = 8;

/// The scene's triangles in a BVH, with the object of each triangle.
pub struct SceneRays {
    bvh: CwBvh,
    triangles: Vec<Triangle>,
    object: Vec<u32>,
    /// Cumulative triangle areas (object-surface sampling).
    area_cdf: Vec<f64>,
}

impl SceneRays {
    /// The scene at `frame` (dynamic objects where they are then).
    pub fn new(scene: &Scene, frame: u32) -> SceneRays {
        let (mut triangles, mut object) = (vec![], vec![]);
        for (id, o) in scene.objects.iter().enumerate() {
            let m = o.transform(frame);
            let p: Vec<Vec3> = o.mesh.positions.iter().map(|&v| m.transform_point3(v)).collect();
            for t in &o.mesh.triangles {
                if let [Some(a), Some(b), Some(c)] = t.map(|i| p.get(i as usize).copied()) {
                    triangles.push(Triangle { v0: a.into(), v1: b.into(), v2: c.into() });
                    object.push(id as u32);
                }
            }
        }
        let mut area_cdf = Vec::with_capacity(triangles.len());
        let mut total = 0.0f64;
        for t in &triangles {
            total += 0.5 * (t.v1 - t.v0).cross(t.v2 - t.v0).length() as f64;
            area_cdf.push(total);
        }
        let bvh = build_cwbvh_from_tris(&triangles, BvhBuildParams::fast_build(), &mut Duration::default());
        SceneRays { bvh, triangles, object, area_cdf }
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The corners of triangle `i`.
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        let t = &self.triangles[i];
        [t.v0.into(), t.v1.into(), t.v2.into()]
    }

    /// The object of each scene triangle.
    pub fn triangle_objects(&self) -> &[u32] {
        &self.object
    }

    /// The closest hit along a ray: distance, triangle and whether it is a back face.
    pub fn cast(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<(f32, u32, bool)> {
        if self.triangles.is_empty() {
            return None;
        }
        let ray = Ray::new(Vec3A::from(origin), Vec3A::from(dir), 0.0, t_max);
        let mut hit = RayHit::none();
        let tris = &self.triangles;
        let idx = &self.bvh.primitive_indices;
        if !self.bvh.ray_traverse(ray, &mut hit, |r, id| tris[idx[id] as usize].intersect(r)) {
            return None;
        }
        let tri = idx[hit.primitive_id as usize] as usize;
        let t = &tris[tri];
        let back = (t.v1 - t.v0).cross(t.v2 - t.v0).dot(Vec3A::from(dir)) > 0.0;
        Some((hit.t, tri as u32, back))
    }

    /// Follows a ray from `origin` to the first front face, moving past back faces (empty
    /// space detection); returns where the free part started, the end point (clipped to
    /// `bounds` on a miss), and the triangles at both (none on a miss).
    fn free_ray(&self, origin: Vec3, dir: Vec3, bounds: &Aabb) -> (Vec3, Vec3, Option<u32>, Option<u32>) {
        let (mut start, mut start_tri) = (origin, None);
        for _ in 0..MAX_RECASTS {
            // Hits beyond the view space still count: the segment sees them from inside.
            let exit = box_exit(bounds, start, dir);
            match self.cast(start, dir, f32::INFINITY) {
                Some((t, tri, true)) => {
                    // Started inside a solid: the free part begins where it leaves it.
                    start += dir * (t + 1e-4 * (1.0 + t));
                    start_tri = Some(tri);
                }
                Some((t, tri, false)) => return (start, start + dir * t, start_tri, Some(tri)),
                None => return (start, start + dir * exit, start_tri, None),
            }
        }
        (start, start, start_tri, None)
    }

    /// Sample `i` of `dist` in the view space `bounds`, or `None` when it sees nothing.
    pub fn sample(&self, dist: Distribution, bounds: &Aabb, i: u32) -> Option<Segment> {
        let u: [f32; 5] = halton(i + 1);
        let in_box = |a: f32, b: f32, c: f32| bounds.min + (bounds.max - bounds.min) * Vec3::new(a, b, c);
        let dist = match dist {
            Distribution::Mixture => {
                [Distribution::PointDirection, Distribution::TwoPoint, Distribution::ObjectSurface][i as usize % 3]
            }
            d => d,
        };
        let (origin, dir) = match dist {
            Distribution::PointDirection => (in_box(u[0], u[1], u[2]), sphere(u[3], u[4])),
            Distribution::TwoPoint => {
                let p = in_box(u[0], u[1], u[2]);
                let q = in_box(u[3], u[4], vislab_raster::halton::radical_inverse(17, i + 1));
                (p, (q - p).try_normalize()?)
            }
            Distribution::ObjectSurface => return self.surface_sample(bounds, u),
            Distribution::Mixture => unreachable!("resolved above"),
        };
        let (fwd_start, fwd_end, fwd_from, fwd_obj) = self.free_ray(origin, dir, bounds);
        if fwd_from.is_some() {
            // The origin was inside a solid: the segment is the free part of the forward ray.
            return Some(self.segment(fwd_start, fwd_end, [fwd_from, fwd_obj]));
        }
        let (_, back_end, back_from, back_obj) = self.free_ray(origin, -dir, bounds);
        if back_from.is_some() {
            // Inside a solid seen from behind only (an open mesh): no free segment here.
            return None;
        }
        (fwd_obj.is_some() || back_obj.is_some()).then(|| self.segment(back_end, fwd_end, [back_obj, fwd_obj]))
    }

    /// A segment from `a` to `b` seeing `triangles` at its ends.
    fn segment(&self, a: Vec3, b: Vec3, triangles: [Option<u32>; 2]) -> Segment {
        let objects = triangles.map(|t| t.map(|t| self.object[t as usize]));
        Segment { a, b, objects, triangles }
    }

    /// A point on a triangle chosen by area, a cosine-weighted ray off its front side.
    fn surface_sample(&self, bounds: &Aabb, u: [f32; 5]) -> Option<Segment> {
        let total = *self.area_cdf.last()?;
        let target = u[0] as f64 * total;
        let k = self.area_cdf.partition_point(|&c| c < target).min(self.triangles.len() - 1);
        let t = &self.triangles[k];
        let (su, sv) = (u[1].sqrt(), u[2]);
        let p: Vec3 = (t.v0 * (1.0 - su) + t.v1 * (su * (1.0 - sv)) + t.v2 * (su * sv)).into();
        let n: Vec3 = Vec3::from((t.v1 - t.v0).cross(t.v2 - t.v0)).try_normalize()?;
        let (tx, ty) = n.any_orthonormal_pair();
        let r = u[3].sqrt();
        let (s, c) = libm::sincosf(std::f32::consts::TAU * u[4]);
        let dir = tx * (r * c) + ty * (r * s) + n * (1.0 - u[3]).max(0.0).sqrt();
        let origin = p + n * 1e-4 * (1.0 + p.abs().max_element());
        let (start, end, inside, obj) = self.free_ray(origin, dir, bounds);
        // A surface point inside another solid (a floor under a crate): the free part
        // starts where the ray leaves that solid, which it then sees.
        let (a, seen) = match inside {
            Some(t) => (start, t),
            None => (p, k as u32),
        };
        Some(self.segment(a, end, [Some(seen), obj]))
    }

    /// `count` samples (indices `first ..`), in index order whatever the thread count.
    pub fn samples(&self, dist: Distribution, bounds: &Aabb, first: u32, count: u32) -> Vec<Segment> {
        (first..first + count).into_par_iter().filter_map(|i| self.sample(dist, bounds, i)).collect()
    }
}

/// A uniform direction on the sphere.
fn sphere(u: f32, v: f32) -> Vec3 {
    let z = 1.0 - 2.0 * u;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = libm::sincosf(std::f32::consts::TAU * v);
    Vec3::new(r * c, r * s, z)
}

/// Distance along `dir` from `p` to where the ray leaves the box (0 if it never meets
/// the box ahead of `p`).
fn box_exit(b: &Aabb, p: Vec3, dir: Vec3) -> f32 {
    let (mut enter, mut exit) = (0.0f32, f32::INFINITY);
    for k in 0..3 {
        if dir[k] != 0.0 {
            let (t0, t1) = ((b.min[k] - p[k]) / dir[k], (b.max[k] - p[k]) / dir[k]);
            enter = enter.max(t0.min(t1));
            exit = exit.min(t0.max(t1));
        } else if p[k] < b.min[k] || p[k] > b.max[k] {
            return 0.0;
        }
    }
    if exit.is_finite() && exit >= enter {
        exit
    } else {
        0.0
    }
}
