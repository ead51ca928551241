//! Closed, consistently oriented (counter-clockwise seen from outside) primitives that
//! the procedural scenes are assembled from. Closed meshes matter: visibility sampling
//! detects empty view space by back-face hits (thesis fig. 3.2).

use glam::{Mat4, Vec3};
use std::f32::consts::TAU;
use vislab_raster::Mesh;

/// An axis-aligned box.
pub fn cuboid(min: Vec3, max: Vec3) -> Mesh {
    let p = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        )
    };
    // Quads as corner indices (bit 0 = x, bit 1 = y, bit 2 = z), counter-clockwise from outside.
    const QUADS: [[u32; 4]; 6] = [
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
    ];
    Mesh {
        positions: (0..8).map(p).collect(),
        triangles: QUADS.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect(),
    }
}

/// A box around `center` with half extents `half`.
pub fn block(center: Vec3, half: Vec3) -> Mesh {
    cuboid(center - half, center + half)
}

/// A closed cylinder along +y from `base`, with `segments` sides.
pub fn cylinder(base: Vec3, radius: f32, height: f32, segments: u32) -> Mesh {
    let s = segments.max(3);
    let mut m = Mesh::default();
    for k in 0..s {
        let a = TAU * k as f32 / s as f32;
        let (x, z) = (radius * libm::cosf(a), radius * libm::sinf(a));
        m.positions.push(base + Vec3::new(x, 0.0, z));
        m.positions.push(base + Vec3::new(x, height, z));
    }
    let (bottom, top) = (2 * s, 2 * s + 1);
    m.positions.push(base);
    m.positions.push(base + Vec3::new(0.0, height, 0.0));
    for k in 0..s {
        let (b0, t0) = (2 * k, 2 * k + 1);
        let (b1, t1) = (2 * ((k + 1) % s), 2 * ((k + 1) % s) + 1);
        // Angle grows from +x toward +z, which is clockwise seen from +y.
        m.triangles.push([b0, t0, t1]);
        m.triangles.push([b0, t1, b1]);
        m.triangles.push([bottom, b0, b1]);
        m.triangles.push([top, t1, t0]);
    }
    m
}

/// A cylinder from `a` to `b`: a pipe.
pub fn pipe(a: Vec3, b: Vec3, radius: f32, segments: u32) -> Mesh {
    let d = b - a;
    let len = d.length();
    let rot = glam::Quat::from_rotation_arc(Vec3::Y, d / len.max(1e-6));
    transformed(&cylinder(Vec3::ZERO, radius, len, segments), &(Mat4::from_translation(a) * Mat4::from_quat(rot)))
}

/// A mesh moved by an affine transform (orientation is kept for proper rotations).
pub fn transformed(m: &Mesh, t: &Mat4) -> Mesh {
    Mesh { positions: m.positions.iter().map(|&p| t.transform_point3(p)).collect(), triangles: m.triangles.clone() }
}

/// Merges meshes into one.
pub fn merge<'a>(parts: impl IntoIterator<Item = &'a Mesh>) -> Mesh {
    let mut m = Mesh::default();
    for p in parts {
        m.append(p);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume by the divergence theorem: positive when faces point outward.
    fn signed_volume(m: &Mesh) -> f32 {
        m.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Every edge used once in each direction: closed and consistently oriented.
    fn is_closed(m: &Mesh) -> bool {
        let mut edges = std::collections::HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        edges.iter().all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1))
    }

    #[test]
    fn primitives_are_closed_and_outward() {
        let c = cuboid(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0));
        assert!(is_closed(&c));
        assert!((signed_volume(&c) - 6.0).abs() < 1e-4);
        let y = cylinder(Vec3::ZERO, 1.0, 2.0, 64);
        assert!(is_closed(&y));
        let expect = std::f32::consts::PI * 2.0;
        assert!((signed_volume(&y) - expect).abs() < 0.02 * expect);
        let p = pipe(Vec3::ZERO, Vec3::new(3.0, 0.0, 4.0), 0.5, 32);
        assert!(is_closed(&p) && signed_volume(&p) > 0.0);
    }
}
