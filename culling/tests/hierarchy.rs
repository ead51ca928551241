//! Invariants of the object hierarchy on random object sets.

use glam::Vec3;
use vislab_culling::{HierarchyParams, ObjectHierarchy};
use vislab_raster::Aabb;

/// SplitMix64, so the test needs no random crate.
fn rng(seed: &mut u64) -> f32 {
    *seed = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}

fn random_boxes(n: usize, seed: u64) -> (Vec<Aabb>, Vec<u64>, Vec<bool>) {
    let mut s = seed;
    let mut boxes = Vec::new();
    let mut tris = Vec::new();
    let mut dynamic = Vec::new();
    for _ in 0..n {
        let c = Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)) * 100.0;
        let e = Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)) * 3.0 + 0.1;
        boxes.push(Aabb::new(c - e, c + e));
        tris.push(1 + (rng(&mut s) * 500.0) as u64);
        dynamic.push(rng(&mut s) < 0.1);
    }
    (boxes, tris, dynamic)
}

fn check_invariants(h: &ObjectHierarchy, boxes: &[Aabb], tris: &[u64]) {
    let n = boxes.len();
    // Every object in exactly one leaf.
    let mut seen = vec![0u32; n];
    for leaf in h.leaves() {
        for &o in h.objects_of(leaf) {
            seen[o as usize] += 1;
        }
    }
    assert!(seen.iter().all(|&c| c == 1), "objects not in exactly one leaf");
    // Reachability: walking from the root through leaves reaches every leaf exactly once.
    let mut stack = vec![h.root()];
    let mut reached = 0;
    while let Some(id) = stack.pop() {
        let node = h.node(id);
        if h.is_leaf(id) {
            reached += 1;
            assert!(
                node.children.is_none() || node.triangles <= h.params.leaf_triangles,
                "virtual leaf {id} over the triangle limit"
            );
            continue;
        }
        let [a, b] = node.children.expect("interior node without children");
        for c in [a, b] {
            let child = h.node(c);
            assert_eq!(child.parent, Some(id));
            assert_eq!(child.depth, node.depth + 1);
            assert!(node.bounds.contains(&child.bounds), "parent box does not contain child");
            assert!(node.objects.start <= child.objects.start && child.objects.end <= node.objects.end);
            stack.push(c);
        }
        assert_eq!(h.node(a).triangles + h.node(b).triangles, node.triangles);
    }
    assert_eq!(reached, h.leaves().count());
    // Boxes contain their objects; triangle counts add up.
    for id in 0..h.nodes.len() as u32 {
        let node = h.node(id);
        let sum: u64 = h.objects_of(id).iter().map(|&o| tris[o as usize]).sum();
        assert_eq!(sum, node.triangles);
        for &o in h.objects_of(id) {
            assert!(node.bounds.contains(&boxes[o as usize]));
        }
    }
    assert_eq!(h.node(h.root()).triangles, tris.iter().sum::<u64>());
}

#[test]
fn invariants_hold_on_random_scenes() {
    for (seed, n) in [(1, 1), (2, 2), (3, 17), (4, 500), (5, 3000)] {
        for limit in [0, 300, 5_000] {
            let (boxes, tris, dynamic) = random_boxes(n, seed);
            let params = HierarchyParams { leaf_triangles: limit, ..Default::default() };
            let h = ObjectHierarchy::build(&boxes, &tris, &dynamic, params);
            check_invariants(&h, &boxes, &tris);
        }
    }
}

#[test]
fn virtual_leaves_are_the_highest_nodes_under_the_limit() {
    let (boxes, tris, dynamic) = random_boxes(2000, 9);
    let params = HierarchyParams { leaf_triangles: 3000, ..Default::default() };
    let h = ObjectHierarchy::build(&boxes, &tris, &dynamic, params);
    let plain = ObjectHierarchy::build(&boxes, &tris, &dynamic, HierarchyParams { leaf_triangles: 0, ..params });
    assert!(h.leaves().count() < plain.leaves().count());
    for leaf in h.leaves() {
        if let Some(p) = h.node(leaf).parent {
            assert!(h.node(p).triangles > 3000, "a leaf's parent would have qualified");
        }
    }
}

#[test]
fn all_static_all_dynamic_and_empty() {
    let (boxes, tris, _) = random_boxes(50, 3);
    for dynamic in [vec![false; 50], vec![true; 50]] {
        let h = ObjectHierarchy::build(&boxes, &tris, &dynamic, HierarchyParams::default());
        check_invariants(&h, &boxes, &tris);
    }
    let h = ObjectHierarchy::build(&[], &[], &[], HierarchyParams::default());
    assert_eq!(h.leaves().count(), 1);
    assert!(h.objects_of(h.root()).is_empty());
}

#[test]
fn dynamic_rebuild_keeps_classifications() {
    let (mut boxes, tris, dynamic) = random_boxes(400, 11);
    let params = HierarchyParams { leaf_triangles: 0, ..Default::default() };
    let mut h = ObjectHierarchy::build(&boxes, &tris, &dynamic, params);
    let static_nodes = h.dynamic_nodes().start;
    let before: Vec<_> = h.nodes[..static_nodes as usize].to_vec();
    // Mark every third dynamic object visible, move the dynamic objects, rebuild.
    let visible = |o: u32| dynamic[o as usize] && o.is_multiple_of(3);
    let mut s = 77;
    for (i, b) in boxes.iter_mut().enumerate() {
        if dynamic[i] {
            let d = Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)) * 40.0 - 20.0;
            *b = Aabb::new(b.min + d, b.max + d);
        }
    }
    h.rebuild_dynamic(&boxes);
    check_invariants(&h, &boxes, &tris);
    assert_eq!(&h.nodes[1..static_nodes as usize], &before[1..], "static branch changed");
    let flags = h.pull_up_visibility(visible);
    assert_eq!(flags.len(), h.dynamic_nodes().len());
    for (node, flag) in h.dynamic_nodes().zip(flags) {
        let expect = h.objects_of(node).iter().any(|&o| visible(o));
        assert_eq!(flag, expect);
        if h.node(node).children.is_none() {
            assert_eq!(h.objects_of(node).len(), 1, "dynamic leaves hold one object");
        }
    }
    let some_visible = h.dynamic_nodes().any(|n| h.objects_of(n).iter().any(|&o| visible(o)));
    assert!(some_visible);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, ..Default::default() })]

    /// Property: the invariants hold for any object set and triangle limit.
    #[test]
    fn invariants_hold_for_any_scene(n in 0usize..600, seed in 0u64..u64::MAX, limit in 0u64..10_000) {
        let (boxes, tris, dynamic) = random_boxes(n, seed);
        let h = ObjectHierarchy::build(&boxes, &tris, &dynamic, HierarchyParams { leaf_triangles: limit, ..Default::default() });
        check_invariants(&h, &boxes, &tris);
    }
}
