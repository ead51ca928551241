//! `cathedral`: a Sibenik-like nave for ambient occlusion (thesis chapter 5): two rows of
//! columns carrying arches, a barrel vault, side walls, an apse, rows of pews — plenty of
//! creases and contact shadows — and three dynamic objects: a rotating sculpture, a box
//! lifted off the floor, and a walking articulated figure.

use super::shapes::{block, cuboid, cylinder, merge};
use super::{path, Scale, SceneBuilder};
use crate::walkthrough::CameraPath;
use glam::{Mat4, Quat, Vec3};
use std::f32::consts::PI;
use vislab_raster::{Animation, Mesh, Scene};

const LENGTH: f32 = 48.0;
const NAVE: f32 = 12.0;
const AISLE: f32 = 5.0;
const HEIGHT: f32 = 22.0;

/// The cathedral is regular: the seed does not change it.
pub fn generate(scale: Scale, _seed: u64) -> (Scene, Vec<CameraPath>) {
    let seg = scale.pick(8u32, 24, 64);
    let mut b = SceneBuilder::new("cathedral");
    let stone = b.material("stone", [0.78, 0.74, 0.66], 1.0);
    let floor = b.material("marble", [0.7, 0.7, 0.72], 1.0);
    let wood = b.material("wood", [0.5, 0.33, 0.2], 1.0);
    let bronze = b.material("bronze", [0.7, 0.5, 0.25], 2.0);
    let cloth = b.material("cloth", [0.6, 0.2, 0.2], 1.0);
    let half = NAVE * 0.5 + AISLE;
    b.add("floor".into(), cuboid(Vec3::new(-half, -0.3, 0.0), Vec3::new(half, 0.0, LENGTH)), floor);
    // At large scale the floor is a mosaic of 5 cm tesserae, one object per square metre.
    if scale == Scale::Large {
        let n = 20;
        let t = 1.0 / n as f32;
        for px in 0..(2.0 * half) as u32 {
            for pz in 0..LENGTH as u32 {
                let mut m = Mesh::default();
                for i in 0..n * n {
                    let lo = Vec3::new(-half + px as f32 + (i % n) as f32 * t, 0.0, pz as f32 + (i / n) as f32 * t);
                    m.append(&cuboid(lo + Vec3::new(0.004, 0.0, 0.004), lo + Vec3::new(t - 0.004, 0.01, t - 0.004)));
                }
                b.add(format!("mosaic_{px}_{pz}"), m, floor);
            }
        }
    }
    for (i, x) in [-half - 0.8, half].into_iter().enumerate() {
        b.add(format!("wall_{i}"), cuboid(Vec3::new(x, 0.0, 0.0), Vec3::new(x + 0.8, HEIGHT * 0.6, LENGTH)), stone);
    }
    b.add("west_wall".into(), cuboid(Vec3::new(-half, 0.0, -0.8), Vec3::new(half, HEIGHT, 0.0)), stone);
    // Aisle ceilings, and the apse closing the east end as a half ring of wall pieces.
    for (i, x) in [-half, NAVE * 0.5].into_iter().enumerate() {
        b.add(
            format!("aisle_roof_{i}"),
            cuboid(Vec3::new(x, HEIGHT * 0.6, 0.0), Vec3::new(x + AISLE, HEIGHT * 0.6 + 0.5, LENGTH)),
            stone,
        );
    }
    let mut apse = Mesh::default();
    for k in 0..seg {
        let a0 = PI * k as f32 / seg as f32;
        let c = Vec3::new(half * libm::cosf(a0), HEIGHT * 0.5, LENGTH + half * 0.6 * libm::sinf(a0));
        apse.append(&oriented_box(c, Vec3::new(half * PI / seg as f32 * 0.6, HEIGHT * 0.5, 0.4), a0 + PI * 0.5));
    }
    b.add("apse".into(), apse, stone);
    // Columns every bay on both sides of the nave, with arches between them.
    let bays = 8;
    let bay = LENGTH / bays as f32;
    let col_h = HEIGHT * 0.45;
    for side in 0..2 {
        let x = if side == 0 { -NAVE * 0.5 } else { NAVE * 0.5 };
        for k in 0..=bays {
            let z = k as f32 * bay;
            let base = Vec3::new(x, 0.0, z);
            let col = merge([
                &block(base + Vec3::new(0.0, 0.3, 0.0), Vec3::new(0.8, 0.3, 0.8)),
                &cylinder(base + Vec3::new(0.0, 0.6, 0.0), 0.5, col_h - 1.2, seg),
                &block(base + Vec3::new(0.0, col_h - 0.3, 0.0), Vec3::new(0.75, 0.3, 0.75)),
            ]);
            b.add(format!("column_{side}_{k}"), col, stone);
            if k < bays {
                b.add(
                    format!("arch_{side}_{k}"),
                    arch(Vec3::new(x, col_h, z), Vec3::new(x, col_h, z + bay), seg),
                    stone,
                );
            }
        }
        b.add(
            format!("clerestory_{side}"),
            cuboid(Vec3::new(x - 0.4, col_h + bay * 0.5, 0.0), Vec3::new(x + 0.4, HEIGHT * 0.75, LENGTH)),
            stone,
        );
    }
    // Barrel vault over the nave, one object per bay.
    for k in 0..bays {
        let mut v = Mesh::default();
        for i in 0..seg {
            let a = PI * (i as f32 + 0.5) / seg as f32;
            let c = Vec3::new(
                -NAVE * 0.5 * libm::cosf(a),
                HEIGHT * 0.75 + NAVE * 0.5 * libm::sinf(a),
                (k as f32 + 0.5) * bay,
            );
            let mut m = block(Vec3::ZERO, Vec3::new(NAVE * 0.5 * PI / seg as f32 * 0.55, 0.3, bay * 0.5));
            m = super::shapes::transformed(&m, &(Mat4::from_translation(c) * Mat4::from_rotation_z(a - PI * 0.5)));
            v.append(&m);
        }
        b.add(format!("vault_{k}"), v, stone);
    }
    // Pews in rows on both sides of the central aisle.
    let rows = scale.pick(4, 12, 20);
    for r in 0..rows {
        let z = 6.0 + r as f32 * 1.6;
        for (s, x) in [(0, -3.6), (1, 3.6)] {
            let c = Vec3::new(x, 0.0, z);
            let mut pew = block(c + Vec3::new(0.0, 0.45, 0.0), Vec3::new(2.4, 0.04, 0.25));
            pew.append(&block(c + Vec3::new(0.0, 0.75, 0.27), Vec3::new(2.4, 0.3, 0.03)));
            for e in [-2.35, 2.35] {
                pew.append(&block(c + Vec3::new(e, 0.45, 0.0), Vec3::new(0.05, 0.45, 0.3)));
            }
            b.add(format!("pew_{r}_{s}"), pew, wood);
        }
    }
    // Dynamic objects near the crossing: a spinning sculpture on a plinth, a lifted box,
    // and a figure walking a circle around them.
    let centre = Vec3::new(0.0, 0.0, 34.0);
    b.add("plinth".into(), block(centre + Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.8, 0.5, 0.8)), stone);
    let sculpture = merge([
        &block(centre + Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.15, 1.0, 0.15)),
        &block(centre + Vec3::new(0.0, 2.3, 0.0), Vec3::new(0.9, 0.12, 0.12)),
        &block(centre + Vec3::new(0.0, 1.6, 0.0), Vec3::new(0.12, 0.12, 0.7)),
    ]);
    b.add_dynamic("sculpture".into(), sculpture, bronze, Animation::Spin { pivot: centre, axis: Vec3::Y, rate: 1.2 });
    let crate_at = centre + Vec3::new(3.0, 0.0, -3.0);
    b.add_dynamic(
        "lifted_box".into(),
        cuboid(crate_at + Vec3::new(-0.6, 0.0, -0.6), crate_at + Vec3::new(0.6, 1.2, 0.6)),
        wood,
        Animation::Lift { height: 1.5, period: 6.0 },
    );
    let radius = 4.5;
    let feet = centre + Vec3::new(radius, 0.0, 0.0);
    let walk = |pivot: Vec3, swing: f32, phase: f32| Animation::Walk {
        centre,
        radius,
        speed: 1.2,
        pivot,
        swing,
        period: 1.1,
        phase,
    };
    let hip = feet + Vec3::new(0.0, 0.95, 0.0);
    let shoulder = feet + Vec3::new(0.0, 1.45, 0.0);
    b.add_dynamic(
        "figure_torso".into(),
        block(feet + Vec3::new(0.0, 1.2, 0.0), Vec3::new(0.12, 0.28, 0.22)),
        cloth,
        walk(hip, 0.0, 0.0),
    );
    b.add_dynamic(
        "figure_head".into(),
        cylinder(feet + Vec3::new(0.0, 1.5, 0.0), 0.11, 0.25, seg),
        cloth,
        walk(hip, 0.0, 0.0),
    );
    for (i, dz) in [(0, -0.1), (1, 0.1)] {
        let phase = i as f32 * PI;
        let leg = block(hip + Vec3::new(0.0, -0.47, dz), Vec3::new(0.07, 0.47, 0.07));
        b.add_dynamic(format!("figure_leg_{i}"), leg, cloth, walk(hip + Vec3::new(0.0, 0.0, dz), 0.5, phase));
        let arm = block(shoulder + Vec3::new(0.0, -0.3, dz * 3.0), Vec3::new(0.05, 0.3, 0.05));
        b.add_dynamic(
            format!("figure_arm_{i}"),
            arm,
            cloth,
            walk(shoulder + Vec3::new(0.0, 0.0, dz * 3.0), 0.4, phase + PI),
        );
    }
    let frames = scale.pick(48, 300, 300);
    let ring = |a: f32, r: f32, y: f32| [centre.x + r * libm::cosf(a), y, centre.z + r * libm::sinf(a)];
    let c = [centre.x, 1.0, centre.z];
    let keys: Vec<_> = (0..=8).map(|k| (ring(PI + k as f32 * PI / 8.0 * 1.5, 9.0, 2.2 + (k % 2) as f32), c)).collect();
    (b.finish(), vec![path("cathedral/orbit", frames, 200.0, &keys)])
}

/// A box with half extents `half` centred at `c`, turned by `angle` about +y.
fn oriented_box(c: Vec3, half: Vec3, angle: f32) -> Mesh {
    let m = block(Vec3::ZERO, half);
    super::shapes::transformed(&m, &(Mat4::from_translation(c) * Mat4::from_quat(Quat::from_rotation_y(angle))))
}

/// A semicircular arch from `a` to `b` (both at the springing height), built of voussoirs.
fn arch(a: Vec3, b: Vec3, seg: u32) -> Mesh {
    let span = b.z - a.z;
    let r = span * 0.5;
    let mut m = Mesh::default();
    for i in 0..seg {
        let t = PI * (i as f32 + 0.5) / seg as f32;
        let c = Vec3::new(a.x, a.y + r * libm::sinf(t), a.z + r - r * libm::cosf(t));
        let v = block(Vec3::ZERO, Vec3::new(0.4, 0.35, r * PI / seg as f32 * 0.55));
        m.append(&super::shapes::transformed(
            &v,
            &(Mat4::from_translation(c) * Mat4::from_rotation_x(-(t - PI * 0.5))),
        ));
    }
    m
}
