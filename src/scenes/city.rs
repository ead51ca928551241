//! `city`: a Vienna-like 2.5D city (thesis table 4.1 "Vienna"). A street grid around
//! closed blocks of buildings of varied heights, with facade geometry (window frames,
//! balconies, ledges, cornices), trees, street lamps and benches. Blocks are closed
//! rings of buildings, so at street level nearly everything beyond the next corner is
//! hidden, while above the roofs much is visible.

use super::shapes::{block, cuboid, cylinder, merge};
use super::{path, Scale, SceneBuilder};
use crate::rng::Rng;
use crate::walkthrough::CameraPath;
use glam::Vec3;
use vislab_raster::{Mesh, Scene};

/// Side of a block and width of a street, in metres.
const BLOCK: f32 = 80.0;
const STREET: f32 = 16.0;
const PITCH: f32 = BLOCK + STREET;
const FLOOR: f32 = 3.5;

pub fn generate(scale: Scale, seed: u64) -> (Scene, Vec<CameraPath>) {
    let blocks = scale.pick(3u32, 14, 32);
    let lots = 4u32; // lots per block side; the inner lots are courtyards
    let rng = Rng::new(seed);
    let mut b = SceneBuilder::new("city");
    let facade = b.material("facade", [0.85, 0.78, 0.66], 1.0);
    let trim = b.material("window", [0.35, 0.4, 0.5], 1.5);
    let roof = b.material("roof", [0.6, 0.3, 0.25], 1.0);
    let ground = b.material("asphalt", [0.3, 0.3, 0.32], 1.0);
    let tree = b.material("foliage", [0.25, 0.5, 0.2], 2.0);
    let metal = b.material("metal", [0.5, 0.5, 0.55], 1.0);
    let extent = blocks as f32 * PITCH + STREET;
    for bx in 0..blocks {
        for bz in 0..blocks {
            let mut r = rng.fork((bx * 4096 + bz) as u64);
            let origin = Vec3::new(STREET + bx as f32 * PITCH, 0.0, STREET + bz as f32 * PITCH);
            b.add(
                format!("ground_{bx}_{bz}"),
                cuboid(origin - Vec3::new(STREET, 0.2, STREET), origin + Vec3::new(BLOCK, 0.0, BLOCK)),
                ground,
            );
            let lot = BLOCK / lots as f32;
            for lx in 0..lots {
                for lz in 0..lots {
                    let inner = lx > 0 && lx < lots - 1 && lz > 0 && lz < lots - 1;
                    if inner {
                        continue;
                    }
                    let min = origin + Vec3::new(lx as f32 * lot, 0.0, lz as f32 * lot);
                    let tower = r.chance(0.03);
                    let floors = if tower { r.int(12, 18) } else { r.int(3, 8) };
                    // Street sides: -x, +x, -z, +z.
                    let sides = [lx == 0, lx == lots - 1, lz == 0, lz == lots - 1];
                    let (body, detail) = building(&mut r, min, lot, floors, sides, scale);
                    let name = format!("building_{bx}_{bz}_{lx}_{lz}");
                    b.add(name.clone(), body, facade);
                    b.add(format!("{name}_windows"), detail, trim);
                    let top = floors as f32 * FLOOR;
                    b.add(format!("{name}_roof"), roof_mesh(min, lot, top), roof);
                }
            }
            // Trees, lamps and benches along the two streets west and south of the block.
            let side = scale.pick(6, 12, 12);
            for k in 0..side {
                let t = (k as f32 + 0.5) / side as f32 * BLOCK;
                for (i, p) in
                    [Vec3::new(origin.x - 2.5, 0.0, origin.z + t), Vec3::new(origin.x + t, 0.0, origin.z - 2.5)]
                        .into_iter()
                        .enumerate()
                {
                    let id = format!("{bx}_{bz}_{k}_{i}");
                    if k % 2 == 0 {
                        let h = r.range(5.0, 9.0);
                        b.add(format!("tree_{id}"), tree_mesh(p, h), tree);
                    } else if k % 4 == 1 {
                        b.add(
                            format!("lamp_{id}"),
                            merge([
                                &cylinder(p, 0.12, 6.0, 6),
                                &block(p + Vec3::new(0.0, 6.1, 0.0), Vec3::new(0.4, 0.15, 0.4)),
                            ]),
                            metal,
                        );
                    } else {
                        let seat = block(p + Vec3::new(0.0, 0.45, 0.0), Vec3::new(0.9, 0.05, 0.3));
                        let back = block(p + Vec3::new(0.0, 0.8, 0.28), Vec3::new(0.9, 0.3, 0.04));
                        b.add(format!("bench_{id}"), merge([&seat, &back]), metal);
                    }
                }
            }
        }
    }
    let frames = scale.pick(48, 600, 600);
    let far = extent * 1.5;
    // Walk along the street west of column 1 of blocks, turn east at a crossing.
    let sx = STREET * 0.5 + PITCH;
    let z_end = (blocks.min(4) as f32 - 0.5) * PITCH;
    let cross = STREET * 0.5 + z_end.min(2.0 * PITCH);
    let street = path(
        "city/street",
        frames,
        far,
        &[
            ([sx, 1.7, 4.0], [sx, 1.7, 14.0]),
            ([sx, 1.7, cross * 0.5], [sx + 1.0, 1.7, cross * 0.5 + 10.0]),
            ([sx, 1.7, cross], [sx + 8.0, 1.7, cross + 2.0]),
            ([sx + PITCH * 0.5, 1.7, cross], [sx + PITCH * 0.5 + 10.0, 1.7, cross]),
            ([sx + PITCH, 1.7, cross], [sx + PITCH + 10.0, 1.7, cross]),
        ],
    );
    let top = 8.0 * FLOOR + 40.0;
    // Rise steadily above the roofs, look over the city, and come back down.
    let rooftop_keys: Vec<([f32; 3], [f32; 3])> =
        [1.7, 1.7, 0.25 * top, 0.6 * top, top, top, 0.6 * top, 0.25 * top, 1.7, 1.7]
            .iter()
            .enumerate()
            .map(|(k, &y)| {
                let z = 10.0 + 15.0 * k as f32;
                let look = if y > 10.0 { [sx + 20.0, y - 12.0, z + 40.0] } else { [sx, y, z + 20.0] };
                ([sx, y, z], look)
            })
            .collect();
    let rooftop = path("city/rooftop", frames, far, &rooftop_keys);
    // Swift 180° turns at a crossing: the target swings half round a circle and back,
    // a quarter turn every six frames (15° per frame, 180° in 0.4 s), whatever the length.
    let (cx, cz) = (sx, STREET * 0.5 + PITCH);
    let ring = |a: f32| [cx + 10.0 * libm::cosf(a), 1.7, cz + 10.0 * libm::sinf(a)];
    let quarter = std::f32::consts::FRAC_PI_2;
    let swing = [0.0, quarter, 2.0 * quarter, quarter];
    let keys: Vec<_> = (0..(frames / 6).max(2) as usize).map(|k| ([cx, 1.7, cz], ring(swing[k % 4]))).collect();
    let turns = path("city/turns", frames, far, &keys);
    (b.finish(), vec![street, rooftop, turns])
}

/// A building on a square lot: the body (with ledges and a cornice) and its facade detail
/// on the street sides (window frames and some balconies).
fn building(r: &mut Rng, min: Vec3, lot: f32, floors: u32, street: [bool; 4], scale: Scale) -> (Mesh, Mesh) {
    let inset = 0.5;
    let lo = min + Vec3::new(inset, 0.0, inset);
    let hi = min + Vec3::new(lot - inset, floors as f32 * FLOOR, lot - inset);
    let mut body = cuboid(lo, hi);
    let mut detail = Mesh::default();
    for f in (2..floors).step_by(3) {
        let y = f as f32 * FLOOR;
        body.append(&cuboid(Vec3::new(lo.x - 0.25, y, lo.z - 0.25), Vec3::new(hi.x + 0.25, y + 0.3, hi.z + 0.25)));
    }
    body.append(&cuboid(Vec3::new(lo.x - 0.5, hi.y - 0.6, lo.z - 0.5), Vec3::new(hi.x + 0.5, hi.y, hi.z + 0.5)));
    let per_floor = scale.pick(2, 4, 4);
    let width = lot - 2.0 * inset;
    for f in 0..floors.saturating_sub(1) {
        let y = f as f32 * FLOOR + 1.0;
        for w in 0..per_floor {
            let u = (w as f32 + 0.5) / per_floor as f32 * width;
            let balcony = f > 0 && r.chance(0.08);
            for (side, &on) in street.iter().enumerate() {
                if !on {
                    continue;
                }
                let d = if balcony { 1.0 } else { 0.15 };
                let (h, wh) = if balcony { (0.2, 1.2) } else { (1.6, 0.7) };
                let (a, bb) = match side {
                    0 => (Vec3::new(lo.x - d, y, lo.z + u - wh), Vec3::new(lo.x, y + h, lo.z + u + wh)),
                    1 => (Vec3::new(hi.x, y, lo.z + u - wh), Vec3::new(hi.x + d, y + h, lo.z + u + wh)),
                    2 => (Vec3::new(lo.x + u - wh, y, lo.z - d), Vec3::new(lo.x + u + wh, y + h, lo.z)),
                    _ => (Vec3::new(lo.x + u - wh, y, hi.z), Vec3::new(lo.x + u + wh, y + h, hi.z + d)),
                };
                detail.append(&cuboid(a, bb));
            }
        }
    }
    (body, detail)
}

/// A pitched roof as a low box with a ridge box on top.
fn roof_mesh(min: Vec3, lot: f32, top: f32) -> Mesh {
    let c = min + Vec3::new(lot * 0.5, top, lot * 0.5);
    merge([
        &block(c + Vec3::new(0.0, 0.6, 0.0), Vec3::new(lot * 0.45, 0.6, lot * 0.45)),
        &block(c + Vec3::new(0.0, 1.6, 0.0), Vec3::new(lot * 0.3, 0.4, lot * 0.1)),
    ])
}

/// A tree: trunk and a crown of two stacked octagonal prisms.
fn tree_mesh(p: Vec3, h: f32) -> Mesh {
    merge([
        &cylinder(p, 0.2, h * 0.5, 6),
        &cylinder(p + Vec3::new(0.0, h * 0.45, 0.0), 1.8, h * 0.3, 8),
        &cylinder(p + Vec3::new(0.0, h * 0.75, 0.0), 1.1, h * 0.25, 8),
    ])
}
