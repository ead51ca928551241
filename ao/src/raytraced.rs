//! The ray-traced reference (issue 6): cosine-weighted rays from each visible surface point
//! against the scene's triangles (obvhs CWBVH, closest hit within the radius), weighted by
//! the kernel's falloff — eq. 5.1 with the same radius and falloff as the screen-space
//! estimators, free of their screen-space blind spots.

use crate::gbuffer::GBuffer;
use crate::halton::{halton3, pixel_rotation};
use crate::kernel::{cosine_direction, tangent_frame, Kernel};
use glam::{Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use rayon::prelude::*;
use std::time::Duration;

/// The most rays a pixel of the reference takes: 128 times the report's, a bound against
/// mistyped counts (its table of directions is allocated whole).
pub const MAX_SPP: u32 = 65_536;

/// A scene frozen at one frame, ready for AO rays.
pub struct RayTracer {
    bvh: CwBvh,
    triangles: Vec<Triangle>,
}

impl RayTracer {
    /// Builds the BVH over world-space triangles.
    pub fn new(triangles: &[[Vec3; 3]]) -> RayTracer {
        let triangles: Vec<Triangle> =
            triangles.iter().map(|t| Triangle { v0: t[0].into(), v1: t[1].into(), v2: t[2].into() }).collect();
        let bvh = build_cwbvh_from_tris(&triangles, BvhBuildParams::fast_build(), &mut Duration::default());
        RayTracer { bvh, triangles }
    }

    /// Distance to the closest triangle along `dir` from `origin` within `t_max`.
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<f32> {
        let ray = Ray::new(Vec3A::from(origin), Vec3A::from(dir), 0.0, t_max);
        let mut hit = RayHit::none();
        self.bvh
            .ray_traverse(ray, &mut hit, |r, id| self.triangles[self.bvh.primitive_indices[id] as usize].intersect(r))
            .then_some(hit.t)
    }

    /// Reference AO of every pixel of `g` with `spp` cosine-weighted rays (1 = unoccluded).
    pub fn ambient_occlusion(&self, g: &GBuffer, kernel: &Kernel, spp: u32) -> Vec<f32> {
        let points = halton3(spp as usize);
        let w = g.width as usize;
        let mut ao = vec![1.0f32; g.len()];
        ao.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let p = y * w + x;
                if !g.valid[p] {
                    continue;
                }
                let n = g.inv_view.transform_vector3(g.normal[p]).normalize();
                let origin = g.world(p) + n * (kernel.bias * g.depth[p]);
                let (t, b) = tangent_frame(n, pixel_rotation(x as u32, y as u32));
                let occlusion: f32 = points
                    .iter()
                    .map(|u| {
                        let dir = cosine_direction(u[0], u[1], t, b, n);
                        self.closest_hit(origin, dir, kernel.radius).map_or(0.0, |d| kernel.falloff(d))
                    })
                    .sum();
                *out = 1.0 - occlusion / spp as f32;
            }
        });
        ao
    }
}
