//! The procedural scenes meet their size targets and are well formed.

use vislab::scenes::{self, Scale, SCENES};
use vislab_culling::HierarchyParams;

#[test]
fn default_city_is_large_enough() {
    let s = scenes::load("city", Scale::Default, 1).unwrap();
    assert!(s.scene.triangle_count() >= 1_000_000, "{}", s.scene.triangle_count());
    assert!(s.scene.objects.len() >= 10_000, "{}", s.scene.objects.len());
}

#[test]
fn default_powerplant_is_large_enough() {
    let s = scenes::load("powerplant", Scale::Default, 1).unwrap();
    assert!(s.scene.triangle_count() >= 1_500_000, "{}", s.scene.triangle_count());
}

#[test]
fn tiny_scenes_are_valid_with_their_walkthroughs() {
    let named = [
        ("city", vec!["city/street", "city/rooftop", "city/turns"]),
        ("powerplant", vec!["powerplant/walk"]),
        ("office", vec!["office/walk"]),
        ("cathedral", vec!["cathedral/orbit"]),
    ];
    for (name, paths) in named {
        let s = scenes::load(name, Scale::Tiny, 1).unwrap();
        assert!(SCENES.iter().any(|(n, _)| *n == name));
        for o in &s.scene.objects {
            assert!((o.material as usize) < s.scene.materials.len());
            assert!(o.mesh.triangles.iter().flatten().all(|&i| (i as usize) < o.mesh.positions.len()));
            assert!(o.mesh.positions.iter().all(|p| p.is_finite()));
        }
        for p in paths.iter().chain(&["auto/orbit", "auto/fly"]) {
            let path = s.path(p).unwrap();
            path.validate(p).unwrap();
            // Paths stay over the scene's footprint and above its floor; they may rise
            // above the highest roof.
            let b = s.scene.bounds(0);
            let bounds = vislab_raster::Aabb::new(b.min, b.max + glam::Vec3::new(0.0, 100.0, 0.0));
            for f in 0..path.frames {
                let c = path.camera(f);
                assert!(c.position.is_finite() && c.forward.is_finite(), "{p} frame {f}");
                if !p.starts_with("auto") {
                    assert!(bounds.contains_point(c.position), "{p} frame {f} leaves the scene: {:?}", c.position);
                }
            }
        }
        let h = vislab::build_hierarchy(&s.scene, 0, HierarchyParams::default());
        assert_eq!(h.node(h.root()).triangles as usize, s.scene.triangle_count());
    }
}

#[test]
fn cathedral_has_the_three_animated_objects() {
    let s = scenes::load("cathedral", Scale::Tiny, 1).unwrap();
    let dynamic: Vec<&str> = s.scene.objects.iter().filter(|o| o.is_dynamic()).map(|o| o.name.as_str()).collect();
    assert!(dynamic.contains(&"sculpture") && dynamic.contains(&"lifted_box"));
    assert!(dynamic.iter().filter(|n| n.starts_with("figure_")).count() >= 5);
    for o in s.scene.objects.iter().filter(|o| o.is_dynamic()) {
        assert_ne!(o.bounds(0), o.bounds(20), "{} does not move", o.name);
    }
}

#[test]
fn large_scale_is_at_least_five_million_triangles() {
    for name in ["city", "powerplant", "office", "cathedral"] {
        let s = scenes::load(name, Scale::Large, 1).unwrap();
        assert!(s.scene.triangle_count() >= 5_000_000, "{name}: {}", s.scene.triangle_count());
    }
}
