//! Visibility preprocessing: global visibility sampling (thesis 3.2) and AV-S (3.4.3.1)
//! on scenes whose visibility is known by construction.

use glam::Vec3;
use vislab::scenes::shapes::cuboid;
use vislab_culling::pvs::avs::{subdivide, AvsParams};
use vislab_culling::pvs::bsp::ObjectInfo;
use vislab_culling::pvs::render_cost::RenderCostModel;
use vislab_culling::pvs::sampling::{Distribution, SceneRays};
use vislab_raster::{Aabb, Material, Motion, Object, Scene};

fn scene(boxes: &[(Vec3, Vec3)]) -> Scene {
    Scene {
        name: "test".into(),
        objects: boxes
            .iter()
            .enumerate()
            .map(|(i, &(a, b))| Object::new(format!("b{i}"), cuboid(a, b), 0, Motion::Static))
            .collect(),
        materials: vec![Material { name: "grey".into(), albedo: Vec3::splat(0.5), shader_cost: 1.0 }],
    }
}

/// Two rooms x < 0 and x > 0.4 separated by a wall, two crates in each, a floor.
fn rooms() -> (Scene, Aabb) {
    let s = scene(&[
        (Vec3::new(-10.0, -1.0, -5.0), Vec3::new(10.4, 0.0, 5.0)), // floor
        (Vec3::new(0.0, 0.0, -5.0), Vec3::new(0.4, 4.0, 5.0)),     // wall
        (Vec3::new(-6.0, 0.0, -2.0), Vec3::new(-5.0, 1.0, -1.0)),
        (Vec3::new(-3.0, 0.0, 2.0), Vec3::new(-2.0, 1.5, 3.0)),
        (Vec3::new(4.0, 0.0, -3.0), Vec3::new(5.0, 1.0, -2.0)),
        (Vec3::new(7.0, 0.0, 1.0), Vec3::new(8.0, 2.0, 2.0)),
    ]);
    (s, Aabb { min: Vec3::new(-9.5, 0.2, -4.5), max: Vec3::new(9.9, 3.5, 4.5) })
}

fn boxes_of(s: &Scene) -> Vec<Aabb> {
    s.objects.iter().map(|o| o.local_bounds).collect()
}

#[test]
fn samples_are_identical_for_one_and_two_threads() {
    let (s, vs) = rooms();
    let rays = SceneRays::new(&s, 0);
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| rays.samples(Distribution::Mixture, &vs, 0, 5000))
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn segments_lie_in_free_space_and_end_on_what_they_see() {
    let (s, vs) = rooms();
    let rays = SceneRays::new(&s, 0);
    let boxes = boxes_of(&s);
    for dist in [Distribution::PointDirection, Distribution::TwoPoint, Distribution::ObjectSurface] {
        let segs = rays.samples(dist, &vs, 0, 20_000);
        assert!(segs.len() > 5_000, "{dist:?}: only {} segments", segs.len());
        for seg in &segs {
            assert!(seg.objects.iter().any(|o| o.is_some()), "{seg:?} sees nothing");
            // Empty view space detection: no segment runs inside a solid.
            for t in [0.25, 0.5, 0.75] {
                let p = seg.a.lerp(seg.b, t);
                for b in &boxes {
                    let inside = (p.cmpgt(b.min + 1e-3) & p.cmplt(b.max - 1e-3)).all();
                    assert!(!inside, "{dist:?}: {seg:?} passes inside {b:?}");
                }
            }
            // An end that sees an object lies on its surface.
            for (end, o) in [(seg.a, seg.objects[0]), (seg.b, seg.objects[1])] {
                if let Some(o) = o {
                    let b = boxes[o as usize];
                    let outside = (b.min - end).max(end - b.max).max(Vec3::ZERO).length();
                    let inside = (end - b.min).min(b.max - end).min_element();
                    assert!(outside < 5e-3 && inside < 5e-3, "{dist:?}: end {end} not on object {o} {b:?}");
                }
            }
        }
    }
}

#[test]
fn no_segment_crosses_the_wall_and_the_first_split_separates_the_rooms() {
    let (s, vs) = rooms();
    let rays = SceneRays::new(&s, 0);
    let segs = rays.samples(Distribution::Mixture, &vs, 0, 30_000);
    for seg in &segs {
        let (lo, hi) = (seg.a.x.min(seg.b.x), seg.a.x.max(seg.b.x));
        assert!(!(lo < 0.0 && hi > 0.4 && seg.a.y.max(seg.b.y) < 4.0), "{seg:?} crosses the wall");
    }
    let objects: Vec<ObjectInfo> = s
        .objects
        .iter()
        .map(|o| ObjectInfo { triangles: o.mesh.triangle_count() as u64 * 1000, bounds: o.local_bounds })
        .collect();
    let model = RenderCostModel { a: 4.0, b: 0.003, c: 0.00016, width: 640, height: 480, fov_y: 1.0 };
    let one = subdivide(vs, &segs, &objects, &model, &AvsParams { max_cells: 1, ..AvsParams::default() });
    let two = subdivide(vs, &segs, &objects, &model, &AvsParams { max_cells: 2, ..AvsParams::default() });
    assert_eq!(two.cell_count(), 2);
    let cells: Vec<_> = two.leaves().collect();
    let (left, right) =
        if cells[0].bounds.min.x < cells[1].bounds.min.x { (cells[0], cells[1]) } else { (cells[1], cells[0]) };
    assert!((-1e-3..=0.401).contains(&left.bounds.max.x), "split at x = {}", left.bounds.max.x);
    // Away from the split plane (whose samples end on the wall, within rounding) each
    // cell sees only its own room.
    let sees = |b: Aabb| -> Vec<u32> {
        let mut v: Vec<u32> = segs
            .iter()
            .filter(|sg| vislab_culling::pvs::bsp::clip(sg, &b).is_some())
            .flat_map(|sg| sg.objects.into_iter().flatten())
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let (mut l, mut r) = (left.bounds, right.bounds);
    l.max.x -= 1e-3;
    r.min.x += 1e-3;
    assert!(!sees(l).contains(&4) && !sees(l).contains(&5), "left sees {:?}", sees(l));
    assert!(!sees(r).contains(&2) && !sees(r).contains(&3), "right sees {:?}", sees(r));
    let (c1, c2) = (one.render_cost(&segs, &objects, &model), two.render_cost(&segs, &objects, &model));
    // Floor and wall stay in both PVSs; each cell drops the other room's two crates.
    assert!(c2 < 0.95 * c1, "one cell {c1}, two cells {c2}");
}

fn model() -> RenderCostModel {
    RenderCostModel { a: 4.0, b: 0.003, c: 0.00016, width: 640, height: 480, fov_y: 1.0 }
}

fn infos(s: &Scene) -> Vec<ObjectInfo> {
    s.objects
        .iter()
        .map(|o| ObjectInfo { triangles: o.mesh.triangle_count() as u64 * 1000, bounds: o.local_bounds })
        .collect()
}

#[test]
fn kd_casm_cycles_the_axes_and_kd_lasm_takes_the_longest() {
    use vislab_culling::pvs::kd::{subdivide as kd, KdParams};
    let (s, _) = rooms();
    let cube = Aabb { min: Vec3::new(-4.0, 0.1, -4.0), max: Vec3::new(4.0, 8.1, 4.0) };
    let segs = SceneRays::new(&s, 0).samples(Distribution::Mixture, &cube, 0, 2000);
    let vc = kd(cube, &segs, &infos(&s), &model(), &KdParams::casm(8));
    let volumes: Vec<f32> = vc.leaves().map(|c| (c.bounds.max - c.bounds.min).to_array().iter().product()).collect();
    assert_eq!(volumes.len(), 8);
    assert!(volumes.iter().all(|v| (v - 64.0).abs() < 1e-3), "octants {volumes:?}");
    let long = Aabb { min: Vec3::new(-8.0, 0.1, -1.0), max: Vec3::new(8.0, 2.1, 1.0) };
    let vc = kd(long, &segs, &infos(&s), &model(), &KdParams::lasm(4));
    assert!(vc.leaves().all(|c| (c.bounds.max.x - c.bounds.min.x - 4.0).abs() < 1e-4), "x is cut first");
}

#[test]
fn auto_partition_splits_at_the_largest_polygon_first() {
    use vislab_culling::pvs::auto_bsp::{polygons, subdivide as bsp};
    let (s, vs) = rooms();
    let segs = SceneRays::new(&s, 0).samples(Distribution::Mixture, &vs, 0, 2000);
    let polys = polygons(&s, 0);
    assert!(polys.windows(2).all(|w| w[0].area >= w[1].area));
    let vc = bsp(vs, &polys, &segs, &infos(&s), &model(), 2);
    let x: Vec<f32> = vc.leaves().map(|c| c.bounds.max.x).collect();
    // The wall's faces (x = 0 and 0.4, 4 × 10 m) are the largest polygons cutting the view space.
    assert!(x.iter().any(|&v| v == 0.0 || v == 0.4), "{x:?}");
}

#[test]
fn merging_keeps_cells_connected_and_cuts_at_every_count() {
    use vislab_culling::pvs::avm::{merge, neighbours};
    let (s, vs) = rooms();
    let segs = SceneRays::new(&s, 0).samples(Distribution::Mixture, &vs, 0, 20_000);
    let objects = infos(&s);
    let vc = subdivide(vs, &segs, &objects, &model(), &AvsParams { max_cells: 40, ..AvsParams::default() });
    let h = merge(&vc, &objects, &model());
    let n = h.leaf_nodes.len();
    assert_eq!(h.merges.len(), n - 1, "merges down to one cell");
    let adjacent = neighbours(&vc, &h.leaf_nodes);
    for cells in [1, 2, 5, 17, n] {
        let groups = h.partition(cells);
        assert_eq!(groups.iter().max().unwrap() + 1, cells);
        // Every group is face-connected.
        for g in 0..cells {
            let members: Vec<usize> = (0..n).filter(|&i| groups[i] == g).collect();
            let mut reached = vec![members[0]];
            let mut k = 0;
            while k < reached.len() {
                let i = reached[k];
                for &(a, b) in &adjacent {
                    let other = if a == i {
                        b
                    } else if b == i {
                        a
                    } else {
                        continue;
                    };
                    if groups[other] == g && !reached.contains(&other) {
                        reached.push(other);
                    }
                }
                k += 1;
            }
            assert_eq!(reached.len(), members.len(), "group {g} of {cells} is not connected");
        }
    }
}

#[test]
fn the_hierarchy_extracts_by_memory_and_cost_ratio_and_compresses_shared_objects() {
    use vislab_culling::pvs::avm::merge;
    use vislab_culling::pvs::kd::{subdivide as kd, KdParams};
    use vislab_culling::pvs::sampling::Segment;
    // Two halves of a unit box: the left one sees objects 1, 2, 3, the right one 2, 3, 4.
    let vs = Aabb { min: Vec3::ZERO, max: Vec3::ONE };
    let seg = |x: f32, o: u32| Segment {
        a: Vec3::new(x, 0.5, 0.5),
        b: Vec3::new(x + 0.1, 0.5, 0.5),
        objects: [Some(o), None],
        triangles: [None, None],
    };
    let segs = vec![seg(0.1, 1), seg(0.2, 2), seg(0.3, 3), seg(0.6, 2), seg(0.7, 3), seg(0.8, 4)];
    let objects = vec![ObjectInfo { triangles: 100, bounds: Aabb { min: Vec3::splat(5.0), max: Vec3::splat(6.0) } }; 5];
    let cells = kd(vs, &segs, &objects, &model(), &KdParams::lasm(2));
    let h = merge(&cells, &objects, &model());
    assert_eq!(h.initial_entries, 6);
    assert_eq!(h.merges[0].entries, 4, "the merged cell sees 1, 2, 3, 4");
    // Stored: the root keeps {2, 3}, the leaves {1} and {4}.
    assert_eq!(h.compressed_entries(&cells), 4);
    assert_eq!(h.cells_for_memory(24), 2);
    assert_eq!(h.cells_for_memory(16), 1);
    assert_eq!(h.cells_for_cost_ratio(1.0), 2, "merging raises the cost here");
    assert_eq!(h.cells_for_cost_ratio(10.0), 1);
}
