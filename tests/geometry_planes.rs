//! Geometry-aligned planes (thesis 3.4.3.1): AV-S splitting by oblique polygon planes,
//! the convex cells that result, and AV-M merging them, on instances whose visibility
//! is known by construction.

use glam::Vec3;
use vislab_culling::pvs::avm::{merge, neighbours};
use vislab_culling::pvs::avs::{subdivide, subdivide_with_planes, AvsParams};
use vislab_culling::pvs::bsp::{clip_cell, ObjectInfo, ViewCells};
use vislab_culling::pvs::geometry_planes::GeometryPlane;
use vislab_culling::pvs::polytope::Plane;
use vislab_culling::pvs::render_cost::{volume, RenderCostModel};
use vislab_culling::pvs::sampling::Segment;
use vislab_raster::Aabb;

fn model() -> RenderCostModel {
    RenderCostModel { a: 4.0, b: 0.003, c: 0.00016, width: 640, height: 480, fov_y: 1.0 }
}

fn space() -> Aabb {
    Aabb { min: Vec3::ZERO, max: Vec3::splat(10.0) }
}

/// The wall x + z = 10 across the cube.
fn wall() -> Plane {
    let n = Vec3::new(1.0, 0.0, 1.0).normalize();
    Plane { normal: n, offset: 10.0 * n.x }
}

fn candidate(plane: Plane) -> GeometryPlane {
    GeometryPlane { plane, area: 100.0, bounds: space() }
}

/// Segments that never cross the wall: those below see object 0, those above object 1
/// (equally expensive), so only the wall's plane separates what is seen.
fn walled(n: usize) -> (Vec<Segment>, Vec<ObjectInfo>) {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 40) as f32 / (1u64 << 24) as f32 * 10.0
    };
    let objects = (0..2)
        .map(|k| {
            let c = Vec3::new(2.0 + 6.0 * k as f32, 5.0, 2.0 + 6.0 * k as f32);
            ObjectInfo { triangles: 20_000, bounds: Aabb { min: c - 0.5, max: c + 0.5 } }
        })
        .collect();
    let mut segments = vec![];
    while segments.len() < n {
        let (a, b) = (Vec3::new(next(), next(), next()), Vec3::new(next(), next(), next()));
        let (da, db) = (wall().distance(a), wall().distance(b));
        if da * db <= 0.0 {
            continue;
        }
        let o = (da > 0.0) as u32;
        segments.push(Segment { a, b, objects: [Some(o), None], triangles: [None, None] });
    }
    (segments, objects)
}

#[test]
fn an_oblique_wall_is_separated_by_its_plane_and_not_by_the_axes() {
    let (segments, objects) = walled(2000);
    let m = model();
    let params = AvsParams { max_cells: 2, geometry_planes: 4, ..AvsParams::default() };
    let axes = subdivide(space(), &segments, &objects, &m, &params);
    let geometric = subdivide_with_planes(space(), &segments, &objects, &m, &params, &[candidate(wall())]);
    let (a, g) = (axes.render_cost(&segments, &objects, &m), geometric.render_cost(&segments, &objects, &m));
    assert!(geometric.leaves().all(|c| c.pvs.len() == 1), "each side sees its own object");
    assert!(g < 0.75 * a, "geometry-aligned {g} against axis-aligned {a}");
}

/// A subdivision with oblique and axis planes mixed: three tilted planes on offer.
fn mixed() -> (ViewCells, Vec<Segment>, Vec<ObjectInfo>) {
    let (segments, objects) = walled(3000);
    let tilted = [
        wall(),
        Plane { normal: Vec3::new(0.3, 0.9, -0.3).normalize(), offset: 4.0 },
        Plane { normal: Vec3::new(-0.5, 0.2, 0.8).normalize(), offset: 1.0 },
    ];
    let planes: Vec<GeometryPlane> = tilted.into_iter().map(candidate).collect();
    let params = AvsParams { max_cells: 40, geometry_planes: 3, stagnation: usize::MAX, ..AvsParams::default() };
    (subdivide_with_planes(space(), &segments, &objects, &model(), &params, &planes), segments, objects)
}

#[test]
fn cut_cells_tile_the_view_space_and_locate_agrees_with_their_regions() {
    let (cells, segments, _) = mixed();
    assert!(cells.leaves().any(|c| !c.cuts.is_empty()), "some cell should be cut obliquely");
    let total: f64 = cells.leaves().map(|c| c.volume).sum();
    assert!((total - volume(&space())).abs() < 1e-6 * volume(&space()), "cells cover {total}");
    let mut seed = 7u32;
    let mut next = move || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1 << 24) as f32 * 10.0
    };
    for _ in 0..2000 {
        let p = Vec3::new(next(), next(), next());
        let leaf = cells.leaf(cells.locate(p)).unwrap();
        let slack = 1e-4;
        assert!((p.cmpge(leaf.bounds.min - slack) & p.cmple(leaf.bounds.max + slack)).all(), "{p} outside");
        assert!(leaf.cuts.iter().all(|c| c.distance(p) <= slack), "{p} beyond a cut");
    }
    // The tree finds the leaves a segment passes through: every leaf it crosses for more
    // than a rounding error, and none it misses altogether.
    let leaves = cells.leaf_nodes();
    for s in segments.iter().step_by(7) {
        let part = |n: usize| clip_cell(s, cells.leaf(n).unwrap()).map(|(a, b)| a.distance(b));
        let found = cells.leaves_of(s);
        for &n in &leaves {
            match part(n) {
                Some(len) if len > 1e-3 => assert!(found.contains(&n), "leaf {n} missed ({len})"),
                None => assert!(!found.contains(&n), "leaf {n} found but not crossed"),
                Some(_) => {}
            }
        }
    }
}

#[test]
fn merging_a_cut_subdivision_reaches_one_cell_through_touching_neighbours() {
    let (cells, _, objects) = mixed();
    let leaves = cells.leaf_nodes();
    let pairs = neighbours(&cells, &leaves);
    // Neighbours touch: their bounding boxes meet.
    for &(i, j) in &pairs {
        let (a, b) = (cells.leaf(leaves[i]).unwrap().bounds, cells.leaf(leaves[j]).unwrap().bounds);
        assert!((a.min.cmple(b.max + 1e-4) & b.min.cmple(a.max + 1e-4)).all(), "{i} and {j} do not touch");
    }
    let history = merge(&cells, &objects, &model());
    assert_eq!(history.merges.len(), leaves.len() - 1, "the neighbour graph is connected");
}
