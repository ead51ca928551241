//! `office`: a multi-storey office building for indoor view cells (thesis 3.4.5): per
//! floor a central corridor with rooms on both sides, doors in the corridor walls,
//! windows in the outer walls, a stairwell through all floors, and furniture.

use super::shapes::{block, cuboid, merge};
use super::{path, Scale, SceneBuilder};
use crate::rng::Rng;
use crate::walkthrough::CameraPath;
use glam::Vec3;
use vislab_raster::{Mesh, Scene};

const STOREY: f32 = 3.2;
const ROOM: f32 = 6.0;
const DEPTH: f32 = 7.0;
const CORRIDOR: f32 = 3.0;
const WALL: f32 = 0.15;

pub fn generate(scale: Scale, seed: u64) -> (Scene, Vec<CameraPath>) {
    let rng = Rng::new(seed);
    let (floors, rooms) = scale.pick((2u32, 3u32), (6, 14), (40, 135));
    let mut b = SceneBuilder::new("office");
    let wall = b.material("plaster", [0.9, 0.9, 0.88], 1.0);
    let floor_m = b.material("floor", [0.5, 0.45, 0.4], 1.0);
    let wood = b.material("wood", [0.6, 0.42, 0.25], 1.0);
    let metal = b.material("metal", [0.45, 0.45, 0.5], 1.2);
    let length = rooms as f32 * ROOM + ROOM; // the last bay is the stairwell
    let width = 2.0 * DEPTH + CORRIDOR;
    let stair_x = rooms as f32 * ROOM;
    for f in 0..floors {
        let y = f as f32 * STOREY;
        // Slab with an opening over the stairwell (floors above the ground floor).
        let slab = |x0: f32, x1: f32, z0: f32, z1: f32| cuboid(Vec3::new(x0, y - 0.2, z0), Vec3::new(x1, y, z1));
        let mut s = slab(0.0, stair_x, 0.0, width);
        if f == 0 {
            s.append(&slab(stair_x, length, 0.0, width));
        } else {
            s.append(&slab(stair_x, length, 0.0, DEPTH));
            s.append(&slab(stair_x, length, DEPTH + CORRIDOR, width));
        }
        b.add(format!("slab_{f}"), s, floor_m);
        // Outer walls with a window per room on the long sides.
        for (side, z) in [(0, 0.0), (1, width - WALL)] {
            let mut m = Mesh::default();
            for k in 0..=rooms {
                let x = k as f32 * ROOM;
                m.append(&wall_with_hole(Vec3::new(x, y, z), ROOM, 1.0, 1.0, 2.2));
            }
            b.add(format!("facade_{f}_{side}"), m, wall);
        }
        b.add(format!("end_wall_{f}_0"), cuboid(Vec3::new(-WALL, y, 0.0), Vec3::new(0.0, y + STOREY, width)), wall);
        b.add(
            format!("end_wall_{f}_1"),
            cuboid(Vec3::new(length, y, 0.0), Vec3::new(length + WALL, y + STOREY, width)),
            wall,
        );
        for k in 0..rooms {
            let x = k as f32 * ROOM;
            for (side, z) in [(0, DEPTH - WALL), (1, DEPTH + CORRIDOR)] {
                let mut r = rng.fork(((f * 1000 + k) * 2 + side) as u64);
                // Corridor wall with a door, and the partition to the next room.
                let door = r.range(0.8, ROOM - 2.0);
                let mut m = wall_with_hole(Vec3::new(x, y, z), ROOM, door, 0.0, 2.1);
                let zr = if side == 0 { 0.0 } else { DEPTH + CORRIDOR };
                m.append(&cuboid(Vec3::new(x + ROOM - WALL, y, zr), Vec3::new(x + ROOM, y + STOREY, zr + DEPTH)));
                b.add(format!("walls_{f}_{k}_{side}"), m, wall);
                let zc = zr + DEPTH * 0.5;
                furnish(
                    &mut b,
                    &mut r,
                    Vec3::new(x + ROOM * 0.5, y, zc),
                    format!("{f}_{k}_{side}"),
                    wood,
                    metal,
                    scale,
                );
            }
        }
        // The stairwell: one flight per storey, climbing along +x in the corridor bay.
        if f + 1 < floors {
            let mut m = Mesh::default();
            let steps = 16;
            for i in 0..steps {
                let c = Vec3::new(
                    stair_x + 0.5 + i as f32 * 0.3,
                    y + (i as f32 + 0.5) * STOREY / steps as f32,
                    DEPTH + CORRIDOR * 0.5,
                );
                m.append(&block(c, Vec3::new(0.15, 0.05, CORRIDOR * 0.45)));
            }
            b.add(format!("stairs_{f}"), m, floor_m);
        }
    }
    b.add(
        "roof".into(),
        cuboid(Vec3::new(0.0, floors as f32 * STOREY, 0.0), Vec3::new(length, floors as f32 * STOREY + 0.3, width)),
        floor_m,
    );
    let frames = scale.pick(48, 600, 600);
    let zc = DEPTH + CORRIDOR * 0.5;
    let room_z = DEPTH * 0.5;
    let walk = path(
        "office/walk",
        frames,
        500.0,
        &[
            ([1.0, 1.6, zc], [4.0, 1.6, zc]),
            ([ROOM * 1.5, 1.6, zc], [ROOM * 1.5 + 3.0, 1.6, zc - 0.5]),
            ([ROOM * 2.5, 1.6, zc - 0.5], [ROOM * 2.5, 1.6, room_z]),
            ([ROOM * 2.5, 1.6, room_z + 1.0], [ROOM * 2.0, 1.4, room_z]),
            ([ROOM * 2.5, 1.6, zc], [stair_x, 1.8, zc]),
            ([stair_x - 0.5, 1.6, zc], [stair_x + 4.0, 3.5, zc]),
            ([stair_x + 4.0, STOREY + 1.6, zc], [stair_x - 2.0, STOREY + 1.6, zc]),
            ([stair_x - ROOM * 2.0, STOREY + 1.6, zc], [0.0, STOREY + 1.6, zc]),
        ],
    );
    (b.finish(), vec![walk])
}

/// A wall along x from `at`, `len` long, with a hole from `u` along it, `w` wide, from
/// `sill` to `top` above the floor.
fn wall_with_hole(at: Vec3, len: f32, u: f32, sill: f32, top: f32) -> Mesh {
    let w = 1.2f32.min(len - u - 0.2);
    let z1 = at.z + WALL;
    let mut parts = vec![
        cuboid(Vec3::new(at.x, at.y, at.z), Vec3::new(at.x + u, at.y + STOREY, z1)),
        cuboid(Vec3::new(at.x + u + w, at.y, at.z), Vec3::new(at.x + len, at.y + STOREY, z1)),
        cuboid(Vec3::new(at.x + u, at.y + top, at.z), Vec3::new(at.x + u + w, at.y + STOREY, z1)),
    ];
    if sill > 0.0 {
        parts.push(cuboid(Vec3::new(at.x + u, at.y, at.z), Vec3::new(at.x + u + w, at.y + sill, z1)));
    }
    merge(parts.iter())
}

fn furnish(b: &mut SceneBuilder, r: &mut Rng, c: Vec3, id: String, wood: u32, metal: u32, scale: Scale) {
    let desks = scale.pick(1, 3, 3);
    for d in 0..desks {
        let p = c + Vec3::new(r.range(-1.5, 1.5), 0.0, (d as f32 - 1.0) * 1.8);
        let mut desk = block(p + Vec3::new(0.0, 0.74, 0.0), Vec3::new(0.7, 0.02, 0.4));
        for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            desk.append(&block(p + Vec3::new(0.65 * sx, 0.36, 0.35 * sz), Vec3::new(0.03, 0.36, 0.03)));
        }
        desk.append(&block(p + Vec3::new(0.0, 0.98, -0.25), Vec3::new(0.3, 0.2, 0.02)));
        b.add(format!("desk_{id}_{d}"), desk, wood);
        let q = p + Vec3::new(0.0, 0.0, 0.7);
        let mut chair = block(q + Vec3::new(0.0, 0.45, 0.0), Vec3::new(0.25, 0.03, 0.25));
        chair.append(&block(q + Vec3::new(0.0, 0.75, 0.23), Vec3::new(0.25, 0.3, 0.02)));
        chair.append(&block(q + Vec3::new(0.0, 0.22, 0.0), Vec3::new(0.04, 0.22, 0.04)));
        b.add(format!("chair_{id}_{d}"), chair, metal);
    }
    let shelf_at = c + Vec3::new(-2.6, 0.0, 0.0);
    let mut shelf = block(shelf_at + Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.2, 1.0, 0.9));
    for k in 1..5 {
        shelf.append(&block(shelf_at + Vec3::new(0.25, k as f32 * 0.4, 0.0), Vec3::new(0.05, 0.02, 0.85)));
    }
    b.add(format!("shelf_{id}"), shelf, wood);
}
