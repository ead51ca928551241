//! `powerplant`: a fully 3D industrial interior (thesis table 4.1 "Powerplant"): a hall
//! of boilers wrapped in rings, pipe runs at many heights, catwalks with railings on
//! several levels, stairs and many small objects. Depth complexity is high from anywhere.

use super::shapes::{block, cuboid, cylinder, merge, pipe};
use super::{path, Scale, SceneBuilder};
use crate::rng::Rng;
use crate::walkthrough::CameraPath;
use glam::Vec3;
use vislab_raster::{Mesh, Scene};

pub fn generate(scale: Scale, seed: u64) -> (Scene, Vec<CameraPath>) {
    let rng = Rng::new(seed);
    let (size, boilers, runs, seg) = scale.pick(
        (Vec3::new(80.0, 40.0, 60.0), 2u32, 60u32, 8u32),
        (Vec3::new(240.0, 70.0, 160.0), 12, 4200, 16),
        (Vec3::new(400.0, 90.0, 300.0), 30, 16000, 16),
    );
    let mut b = SceneBuilder::new("powerplant");
    let concrete = b.material("concrete", [0.6, 0.6, 0.58], 1.0);
    let steel = b.material("steel", [0.55, 0.57, 0.6], 1.5);
    let paint = b.material("paint", [0.8, 0.55, 0.15], 1.0);
    let copper = b.material("insulation", [0.75, 0.75, 0.7], 1.0);
    // The hall: floor, ceiling and walls as slabs around the inside.
    let t = 1.0;
    let walls = [
        (Vec3::new(-t, -t, -t), Vec3::new(size.x + t, 0.0, size.z + t)),
        (Vec3::new(-t, size.y, -t), Vec3::new(size.x + t, size.y + t, size.z + t)),
        (Vec3::new(-t, 0.0, -t), Vec3::new(0.0, size.y, size.z + t)),
        (Vec3::new(size.x, 0.0, -t), Vec3::new(size.x + t, size.y, size.z + t)),
        (Vec3::new(0.0, 0.0, -t), Vec3::new(size.x, size.y, 0.0)),
        (Vec3::new(0.0, 0.0, size.z), Vec3::new(size.x, size.y, size.z + t)),
    ];
    for (i, (lo, hi)) in walls.iter().enumerate() {
        b.add(format!("hall_{i}"), cuboid(*lo, *hi), concrete);
    }
    // Boilers in two rows along x, each wrapped in rings.
    let mut r = rng.fork(1);
    for k in 0..boilers {
        let x = size.x * (k / 2) as f32 * 2.0 / boilers.max(2) as f32 + size.x / boilers.max(2) as f32;
        let z = if k % 2 == 0 { size.z * 0.3 } else { size.z * 0.7 };
        let h = size.y * r.range(0.6, 0.85);
        let rad = r.range(6.0, 9.0).min(size.z * 0.12);
        let base = Vec3::new(x, 0.0, z);
        b.add(format!("boiler_{k}"), cylinder(base, rad, h, seg * 3), steel);
        let rings = scale.pick(4, 24, 24);
        for i in 0..rings {
            let y = h * (i as f32 + 0.5) / rings as f32;
            b.add(
                format!("boiler_{k}_ring_{i}"),
                cylinder(base + Vec3::new(0.0, y, 0.0), rad + 0.3, 0.4, seg * 3),
                paint,
            );
        }
    }
    // Catwalk levels with railings and stairs between them.
    let levels = scale.pick(2u32, 4, 6);
    for l in 1..=levels {
        let y = size.y * l as f32 / (levels + 1) as f32;
        let strips = scale.pick(2u32, 6, 10);
        for s in 0..strips {
            let z = size.z * (s as f32 + 0.5) / strips as f32;
            let pieces = scale.pick(2u32, 8, 12);
            for p in 0..pieces {
                let x0 = size.x * p as f32 / pieces as f32 + 1.0;
                let x1 = size.x * (p + 1) as f32 / pieces as f32 - 1.0;
                b.add(format!("catwalk_{l}_{s}_{p}"), catwalk(x0, x1, y, z), steel);
            }
            let x = size.x * (s as f32 + 0.5) / strips as f32;
            b.add(
                format!("stairs_{l}_{s}"),
                stairs(Vec3::new(x, y - size.y / (levels + 1) as f32, z + 1.6), size.y / (levels + 1) as f32),
                steel,
            );
        }
    }
    // Pipe runs: axis-aligned polylines with joints, kept inside the hall.
    for k in 0..runs {
        let mut r = rng.fork(1000 + k as u64);
        let radius = r.range(0.15, 0.9);
        let mut p = Vec3::new(r.range(2.0, size.x - 2.0), r.range(1.0, size.y - 2.0), r.range(2.0, size.z - 2.0));
        let mut run = Mesh::default();
        let mut axis = r.int(0, 2) as usize;
        for _ in 0..r.int(3, 6) {
            let mut q = p;
            let len = r.range(4.0, 30.0) * if r.chance(0.5) { 1.0 } else { -1.0 };
            q[axis] = (q[axis] + len).clamp(1.0, size[axis] - 1.0);
            if (q - p).length() > 0.5 {
                run.append(&pipe(p, q, radius, seg));
                run.append(&block(q, Vec3::splat(radius * 1.3)));
            }
            p = q;
            axis = (axis + r.int(1, 2) as usize) % 3;
        }
        b.add(format!("pipe_{k}"), run, if k % 3 == 0 { copper } else { steel });
    }
    // Small objects: valves, cabinets, tanks on the floor.
    let small = scale.pick(40u32, 3000, 9000);
    for k in 0..small {
        let mut r = rng.fork(500_000 + k as u64);
        let p = Vec3::new(r.range(1.0, size.x - 1.0), 0.0, r.range(1.0, size.z - 1.0));
        let mesh = match k % 3 {
            0 => block(p + Vec3::new(0.0, 0.9, 0.0), Vec3::new(r.range(0.3, 1.2), 0.9, r.range(0.3, 0.8))),
            1 => cylinder(p, r.range(0.4, 1.5), r.range(0.8, 3.0), seg),
            _ => merge([&cylinder(p, 0.1, 1.2, 6), &cylinder(p + Vec3::new(0.0, 1.2, 0.0), 0.35, 0.1, seg)]),
        };
        b.add(format!("equipment_{k}"), mesh, paint);
    }
    let frames = scale.pick(48, 600, 600);
    let far = size.length() * 1.2;
    let (x, y, z) = (size.x, size.y, size.z);
    let walk = path(
        "powerplant/walk",
        frames,
        far,
        &[
            ([x * 0.05, 1.7, z * 0.5], [x * 0.2, 1.7, z * 0.5]),
            ([x * 0.3, 1.7, z * 0.5], [x * 0.5, 3.0, z * 0.45]),
            ([x * 0.5, y * 0.2, z * 0.5], [x * 0.7, y * 0.25, z * 0.4]),
            ([x * 0.7, y * 0.4, z * 0.45], [x * 0.8, y * 0.3, z * 0.8]),
            ([x * 0.8, y * 0.2, z * 0.7], [x * 0.5, y * 0.2, z * 0.9]),
            ([x * 0.6, 1.7, z * 0.85], [x * 0.2, 1.7, z * 0.85]),
        ],
    );
    (b.finish(), vec![walk])
}

/// A catwalk along x at height `y`: a grating slab, posts every two metres and hand rails.
fn catwalk(x0: f32, x1: f32, y: f32, z: f32) -> Mesh {
    let w = 0.8;
    let mut m = cuboid(Vec3::new(x0, y - 0.1, z - w), Vec3::new(x1, y, z + w));
    for side in [-w, w] {
        let mut x = x0;
        while x <= x1 {
            m.append(&block(Vec3::new(x, y + 0.55, z + side), Vec3::new(0.04, 0.55, 0.04)));
            x += 2.0;
        }
        m.append(&cuboid(Vec3::new(x0, y + 1.05, z + side - 0.04), Vec3::new(x1, y + 1.1, z + side + 0.04)));
        m.append(&cuboid(Vec3::new(x0, y + 0.5, z + side - 0.03), Vec3::new(x1, y + 0.54, z + side + 0.03)));
    }
    m
}

/// A straight stair of `rise` metres climbing along +x from `base`.
fn stairs(base: Vec3, rise: f32) -> Mesh {
    let steps = (rise / 0.2).ceil() as u32;
    let mut m = Mesh::default();
    for i in 0..steps {
        let c = base + Vec3::new(i as f32 * 0.25, (i as f32 + 0.5) * rise / steps as f32, 0.0);
        m.append(&block(c, Vec3::new(0.13, 0.03, 0.6)));
    }
    m
}
