//! OBJ loading with tobj. Groups and objects of the file become scene objects; meshes
//! larger than [`MAX_OBJECT_TRIANGLES`] are split spatially into objects of bounded size,
//! since objects are the unit of culling.
//!
//! tobj reports errors without a position, so the file is first checked line by line:
//! a binary, empty or truncated file, a malformed statement, a NaN, infinite or huge
//! ([`MAX_COORDINATE`]) coordinate, or a face index out of range is an [`Error`] naming
//! the file and line.

use crate::error::{Error, Result};
use glam::Vec3;
use std::path::Path;
use vislab_raster::{Material, Mesh, Motion, Object, Scene};

/// Largest object made from one OBJ group; bigger ones are split.
pub const MAX_OBJECT_TRIANGLES: usize = 20_000;

/// Largest vertex coordinate magnitude: the BVHs' squared extents and summed surface
/// areas stay finite in f32 up to this (at 1e20 a ray-tracing BVH build fails), with
/// room for millions of triangles.
pub const MAX_COORDINATE: f32 = 1e15;

/// Loads an OBJ file as a scene.
pub fn load(path: &Path) -> Result<Scene> {
    let name = path.display().to_string();
    let bytes = crate::input::read(path)?;
    validate(&bytes, &name)?;
    let (models, materials) = tobj::load_obj(path, &tobj::GPU_LOAD_OPTIONS)
        .map_err(|e| Error::new(&name, format!("OBJ parse error: {e}")))?;
    let mut scene =
        Scene { name: path.file_stem().map_or("obj".into(), |s| s.to_string_lossy().into_owned()), ..Scene::default() };
    scene.materials.push(Material { name: "default".into(), albedo: Vec3::splat(0.8), shader_cost: 1.0 });
    for m in materials.unwrap_or_default() {
        let albedo = m.diffuse.map_or(Vec3::splat(0.8), Vec3::from);
        scene.materials.push(Material { name: m.name, albedo, shader_cost: 1.0 });
    }
    for model in models {
        let mesh = Mesh {
            positions: model.mesh.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])).collect(),
            triangles: model.mesh.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        };
        let material = model.mesh.material_id.map_or(0, |m| (m + 1).min(scene.materials.len() - 1)) as u32;
        for (k, part) in split(mesh, MAX_OBJECT_TRIANGLES).into_iter().enumerate() {
            let label = if k == 0 { model.name.clone() } else { format!("{}#{k}", model.name) };
            scene.objects.push(Object::new(label, part, material, Motion::Static));
        }
    }
    if scene.objects.is_empty() {
        return Err(Error::new(&name, "no faces: the file holds no triangles"));
    }
    Ok(scene)
}

/// Checks an OBJ file line by line; see the module documentation.
pub fn validate(bytes: &[u8], name: &str) -> Result<()> {
    if bytes.is_empty() {
        return Err(Error::new(name, "empty file"));
    }
    if let Some(pos) = bytes.iter().position(|&b| b == 0) {
        let line = bytes[..pos].iter().filter(|&&b| b == b'\n').count() + 1;
        return Err(Error::at_line(name, line, "binary data (NUL byte): not a text OBJ file"));
    }
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::at_line(name, line, "binary data (invalid UTF-8): not a text OBJ file")
    })?;
    let vertex_total = text.lines().filter(|l| l.split_whitespace().next() == Some("v")).count() as i64;
    let mut counts = [0i64; 3]; // v, vt, vn seen so far
    let mut faces = 0usize;
    for (i, raw) in text.lines().enumerate() {
        let err = |m: String| Error::at_line(name, i + 1, m);
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        let Some(word) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        match word {
            "v" | "vn" | "vt" => {
                let need = if word == "vt" { 1 } else { 3 };
                if args.len() < need {
                    return Err(err(format!("'{word}' needs {need} coordinates, found {} (truncated?)", args.len())));
                }
                for a in &args {
                    let v: f32 = a.parse().map_err(|_| err(format!("'{word}': '{a}' is not a number")))?;
                    if !v.is_finite() {
                        return Err(err(format!("'{word}': coordinate '{a}' is NaN or infinite")));
                    }
                    if word == "v" && v.abs() > MAX_COORDINATE {
                        return Err(err(format!("'v': coordinate '{a}' is beyond ±{MAX_COORDINATE:e}")));
                    }
                }
                counts[["v", "vt", "vn"].iter().position(|w| *w == word).unwrap_or(0)] += 1;
            }
            "f" => {
                if args.len() < 3 {
                    return Err(err(format!("face needs at least 3 vertices, found {} (truncated?)", args.len())));
                }
                for a in &args {
                    for (slot, part) in a.split('/').enumerate().take(3) {
                        if part.is_empty() && slot > 0 {
                            continue;
                        }
                        let idx: i64 =
                            part.parse().map_err(|_| err(format!("face: '{a}' is not a vertex reference")))?;
                        let (defined, total) = (counts[slot], if slot == 0 { vertex_total } else { counts[slot] });
                        let resolved = if idx < 0 { defined + idx + 1 } else { idx };
                        if idx == 0 || resolved < 1 || resolved > total.max(defined) {
                            let what = ["vertex", "texture coordinate", "normal"][slot];
                            return Err(err(format!(
                                "face: {what} index {idx} out of range (1..={})",
                                total.max(defined)
                            )));
                        }
                    }
                }
                faces += 1;
            }
            _ => {}
        }
    }
    if faces == 0 {
        return Err(Error::new(name, "no faces: the file holds no triangles"));
    }
    Ok(())
}

/// Splits a mesh into parts of at most `max` triangles, by recursive median splits of
/// triangle centroids on the longest axis; each part keeps only the vertices it uses.
pub fn split(mesh: Mesh, max: usize) -> Vec<Mesh> {
    if mesh.triangles.len() <= max {
        return vec![mesh];
    }
    let centroid = |t: &[u32; 3]| t.iter().map(|&i| mesh.positions[i as usize]).sum::<Vec3>() / 3.0;
    let mut tris = mesh.triangles.clone();
    let mut parts = Vec::new();
    let mut stack = vec![(0usize, tris.len())];
    while let Some((lo, hi)) = stack.pop() {
        if hi - lo <= max {
            parts.push((lo, hi));
            continue;
        }
        let b = vislab_raster::Aabb::from_points(tris[lo..hi].iter().map(centroid).collect::<Vec<_>>().iter());
        let e = b.extent();
        let axis = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        let mid = lo + (hi - lo) / 2;
        tris[lo..hi].select_nth_unstable_by(mid - lo, |a, b| centroid(a)[axis].total_cmp(&centroid(b)[axis]));
        stack.push((mid, hi));
        stack.push((lo, mid));
    }
    parts.sort_unstable();
    parts
        .into_iter()
        .map(|(lo, hi)| {
            let mut remap = std::collections::HashMap::new();
            let mut part = Mesh::default();
            for t in &tris[lo..hi] {
                let t = t.map(|i| {
                    *remap.entry(i).or_insert_with(|| {
                        part.positions.push(mesh.positions[i as usize]);
                        part.positions.len() as u32 - 1
                    })
                });
                part.triangles.push(t);
            }
            part
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_bounds_part_size_and_keeps_triangles() {
        let mut m = Mesh::default();
        for k in 0..1000u32 {
            let p = Vec3::new(k as f32, (k % 7) as f32, 0.0);
            m.positions.extend([p, p + Vec3::X, p + Vec3::Y]);
            m.triangles.push([3 * k, 3 * k + 1, 3 * k + 2]);
        }
        let parts = split(m.clone(), 128);
        assert!(parts.iter().all(|p| p.triangles.len() <= 128 && !p.triangles.is_empty()));
        assert_eq!(parts.iter().map(|p| p.triangles.len()).sum::<usize>(), 1000);
        let area = |m: &Mesh| -> f32 {
            m.triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| m.positions[i as usize]);
                    (b - a).cross(c - a).length()
                })
                .sum()
        };
        let total: f32 = parts.iter().map(area).sum();
        assert!((total - area(&m)).abs() < 1e-2);
    }
}
