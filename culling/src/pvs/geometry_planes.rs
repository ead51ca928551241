//! Geometry-aligned candidate planes for AV-S (thesis 3.4.3.1): the planes of the
//! scene's largest polygons, whatever their orientation. Triangles on one plane (the two
//! of a quad, the many of a wall) are pooled, so each plane is tried once with its total
//! area and extent; the largest come first.

use super::polytope::Plane;
use glam::Vec3;
use std::collections::HashMap;
use vislab_raster::{Aabb, Scene};

/// A candidate plane with the area and extent of the scene polygons on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeometryPlane {
    pub plane: Plane,
    pub area: f32,
    pub bounds: Aabb,
}

/// The `limit` planes of `scene` at `frame` with the most polygon area, largest first.
/// Axis-aligned planes are given exactly as [`Plane::axis`], so they keep cells boxes.
pub fn from_scene(scene: &Scene, frame: u32, limit: usize) -> Vec<GeometryPlane> {
    let mut pooled: HashMap<(i32, i32, i32, i64), GeometryPlane> = HashMap::new();
    for [a, b, c] in world_triangles(scene, frame) {
        let n = (b - a).cross(c - a);
        let area = 0.5 * n.length();
        if !(area > 0.0 && area.is_finite()) {
            continue;
        }
        let plane = canonical(n.normalize(), a);
        let bounds = Aabb { min: a.min(b).min(c), max: a.max(b).max(c) };
        let n = plane.normal;
        // Quantised: normals within ~1e-4, offsets within a millimetre pool together.
        let q = |x: f32| (x * 1e4).round() as i32;
        let key = (q(n.x), q(n.y), q(n.z), (plane.offset * 1e3).round() as i64);
        pooled
            .entry(key)
            .and_modify(|g| {
                g.area += area;
                g.bounds = Aabb { min: g.bounds.min.min(bounds.min), max: g.bounds.max.max(bounds.max) };
            })
            .or_insert(GeometryPlane { plane, area, bounds });
    }
    let mut out: Vec<GeometryPlane> = pooled.into_values().collect();
    out.sort_by(|x, y| {
        y.area.total_cmp(&x.area).then_with(|| {
            let key = |g: &GeometryPlane| [g.plane.normal.x, g.plane.normal.y, g.plane.normal.z, g.plane.offset];
            key(x)
                .iter()
                .zip(key(y))
                .map(|(a, b)| a.total_cmp(&b))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        })
    });
    out.truncate(limit);
    out
}

/// Every triangle of `scene` at `frame` in world space (those with a vertex index out
/// of range are skipped).
pub fn world_triangles(scene: &Scene, frame: u32) -> impl Iterator<Item = [Vec3; 3]> + '_ {
    scene.objects.iter().flat_map(move |o| {
        let m = o.transform(frame);
        let p: Vec<Vec3> = o.mesh.positions.iter().map(|&v| m.transform_point3(v)).collect();
        o.mesh.triangles.iter().filter_map(move |t| {
            let [Some(a), Some(b), Some(c)] = t.map(|i| p.get(i as usize).copied()) else { return None };
            Some([a, b, c])
        })
    })
}

/// The plane through `p` with unit normal `n`, oriented so its largest component is
/// positive; an axis plane exactly.
fn canonical(n: Vec3, p: Vec3) -> Plane {
    let axis = n.abs().max_position();
    let n = if n[axis] < 0.0 { -n } else { n };
    if n[axis] > 1.0 - 1e-6 {
        return Plane::axis(axis, p[axis]);
    }
    Plane { normal: n, offset: n.dot(p) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vislab_raster::{Material, Mesh, Motion, Object};

    #[test]
    fn coplanar_triangles_pool_and_the_largest_come_first() {
        let quad = |o: Vec3, u: Vec3, v: Vec3| Mesh {
            positions: vec![o, o + u, o + u + v, o + v],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        };
        let d = Vec3::new(1.0, 0.0, 1.0).normalize();
        let objects = vec![
            Object::new("small", quad(Vec3::ZERO, Vec3::X, Vec3::Y), 0, Motion::Static),
            Object::new("wall", quad(Vec3::new(5.0, 0.0, 0.0), d * 4.0, Vec3::Y * 3.0), 0, Motion::Static),
        ];
        let material = Material { name: "m".into(), albedo: Vec3::ONE, shader_cost: 1.0 };
        let scene = Scene { name: "t".into(), objects, materials: vec![material] };
        let planes = from_scene(&scene, 0, 10);
        assert_eq!(planes.len(), 2);
        assert!((planes[0].area - 12.0).abs() < 1e-4, "{:?}", planes[0]);
        let n = planes[0].plane.normal;
        assert!((n.dot(Vec3::new(1.0, 0.0, -1.0).normalize()).abs() - 1.0).abs() < 1e-5);
        assert_eq!(planes[1].plane, Plane::axis(2, 0.0));
        assert_eq!(from_scene(&scene, 0, 1).len(), 1);
    }
}
