//! The culling algorithms on every walkthrough at tiny scale: conservative configurations
//! draw every visible leaf and leave no wrong pixel on any frame; CHC++ with all its
//! components off is CHC; results do not depend on the thread count.

mod common;

use common::TempDir;
use vislab::cull::{run, Algorithm, FrameRow, Setup};
use vislab::scenes::{self, Scale};
use vislab_culling::chcpp::{ChcPlusPlusParams, Components};
use vislab_culling::HierarchyParams;
use vislab_raster::device::ShaderMode;

const WALKS: [(&str, &str); 6] = [
    ("city", "city/street"),
    ("city", "city/rooftop"),
    ("city", "city/turns"),
    ("powerplant", "powerplant/walk"),
    ("office", "office/walk"),
    ("cathedral", "cathedral/orbit"),
];

fn runs(scene: &str, path: &str, algorithms: &[Algorithm], frames: u32) -> Vec<Vec<FrameRow>> {
    let s = scenes::load(scene, Scale::Tiny, 1).unwrap();
    let setup = Setup {
        path: s.path(path).unwrap(),
        scene: &s,
        profile: vislab::profiles::load("gf8800").unwrap(),
        width: 160,
        height: 120,
        frames,
        shader_mode: ShaderMode::Materials,
        hierarchy: HierarchyParams::default(),
    };
    run(&setup, algorithms, None, &indicatif::ProgressBar::hidden()).unwrap().0
}

fn conservative() -> Vec<Algorithm> {
    ["vfc", "sw", "chc", "chcpp", "nohc", "opt"].iter().map(|a| Algorithm::parse(a, &[], 0, 50).unwrap()).collect()
}

#[test]
fn conservative_algorithms_have_no_wrong_pixels_on_any_walkthrough() {
    let algorithms = conservative();
    for (scene, path) in WALKS {
        let rows = runs(scene, path, &algorithms, 48);
        for (a, frames) in algorithms.iter().zip(&rows) {
            for (f, r) in frames.iter().enumerate() {
                assert_eq!(r.wrong_pixels, 0, "{path} {a:?} frame {f}: {r:?}");
                assert_eq!(r.false_negative_leaves, 0, "{path} {a:?} frame {f}: {r:?}");
            }
        }
        // Occlusion culling draws fewer triangles than frustum culling somewhere.
        let tris = |k: usize| rows[k].iter().map(|r| r.stats.triangles).sum::<u64>();
        assert!(tris(3) <= tris(0), "{path}: CHC++ drew more than VFC");
        assert!(rows[5].iter().all(|r| r.stats.queries() == 0), "OPT issues no query");
    }
}

#[test]
fn chcpp_without_its_components_is_chc() {
    let chc = Algorithm::parse("chc", &[], 0, 50).unwrap();
    let bare =
        Algorithm::ChcPlusPlus(ChcPlusPlusParams { components: Components::NONE, ..ChcPlusPlusParams::default() });
    for (scene, path) in [("city", "city/street"), ("cathedral", "cathedral/orbit")] {
        let rows = runs(scene, path, &[chc.clone(), bare.clone()], 30);
        assert_eq!(rows[0], rows[1], "{path}");
    }
}

#[test]
fn chcpp_issues_fewer_queries_and_state_changes_than_chc() {
    let algorithms: Vec<Algorithm> =
        ["chc", "chcpp"].iter().map(|a| Algorithm::parse(a, &[], 0, 50).unwrap()).collect();
    let rows = runs("city", "city/street", &algorithms, 48);
    let sum = |k: usize, f: &dyn Fn(&FrameRow) -> u64| rows[k].iter().map(f).sum::<u64>();
    assert!(sum(1, &|r| r.stats.state_changes) < sum(0, &|r| r.stats.state_changes));
    assert!(sum(1, &|r| r.stats.queries()) < sum(0, &|r| r.stats.queries()));
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let algorithms = conservative();
    let at = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| runs("cathedral", "cathedral/orbit", &algorithms, 20))
    };
    assert_eq!(at(1), at(2));
}

/// A grid of separate cubes seen from above: nothing is occluded.
fn open_grid_obj(n: usize) -> String {
    let mut s = String::new();
    let mut v = 0;
    for i in 0..n {
        for j in 0..n {
            let (x, z) = (i as f32 * 6.0, j as f32 * 6.0);
            s += &format!("o cube_{i}_{j}\n");
            for k in 0..8 {
                s += &format!("v {} {} {}\n", x + (k >> 2 & 1) as f32, (k >> 1 & 1) as f32, z + (k & 1) as f32);
            }
            let c = |dx: usize, dy: usize, dz: usize| v + 1 + dx * 4 + dy * 2 + dz;
            for q in [
                [c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0)],
                [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)],
                [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)],
                [c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0)],
                [c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0)],
                [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)],
            ] {
                s += &format!("f {} {} {} {}\n", q[0], q[1], q[2], q[3]);
            }
            v += 8;
        }
    }
    s
}

#[test]
fn with_nothing_occluded_chcpp_stays_within_five_percent_of_vfc() {
    let dir = TempDir::new("open");
    let obj = dir.join("grid.obj");
    std::fs::write(&obj, open_grid_obj(30)).unwrap();
    let path = dir.join("above.path");
    std::fs::write(
        &path,
        "frames 60\nfov 60\nnear 0.5\nfar 1000\nkey 80 150 80 87 0 87\nkey 95 150 90 87 0 87\nkey 90 150 95 87 0 87\n",
    )
    .unwrap();
    let s = scenes::load(obj.to_str().unwrap(), Scale::Tiny, 1).unwrap();
    let setup = Setup {
        path: s.path(path.to_str().unwrap()).unwrap(),
        scene: &s,
        profile: vislab::profiles::load("gf8800").unwrap(),
        width: 320,
        height: 240,
        frames: 60,
        shader_mode: ShaderMode::Materials,
        // Small leaves, so there are many nodes to query.
        hierarchy: HierarchyParams { leaf_triangles: 120, ..HierarchyParams::default() },
    };
    let algorithms: Vec<Algorithm> =
        ["vfc", "chcpp"].iter().map(|a| Algorithm::parse(a, &[], 0, 50).unwrap()).collect();
    let rows = run(&setup, &algorithms, None, &indicatif::ProgressBar::hidden()).unwrap().0;
    let mean = |k: usize| rows[k].iter().map(|r| r.stats.frame_ms).sum::<f64>() / rows[k].len() as f64;
    assert!(rows[0][0].visible_leaves > 50, "the grid should span many leaves: {}", rows[0][0].visible_leaves);
    assert!(rows.iter().flatten().all(|r| r.wrong_pixels == 0));
    assert!(mean(1) <= 1.05 * mean(0), "CHC++ {:.4} ms against VFC {:.4} ms", mean(1), mean(0));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 12, ..Default::default() })]

    /// Property: on random camera paths through the tiny city, conservative CHC++ draws
    /// every visible leaf (a superset of the visible set) on every frame.
    #[test]
    fn conservative_chcpp_draws_a_superset_of_the_visible_leaves(keys in proptest::collection::vec((0.0f32..300.0, 1.0f32..80.0, 0.0f32..300.0, 0.0f32..300.0, 0.0f32..300.0), 2..5)) {
        let s = scenes::load("city", Scale::Tiny, 1).unwrap();
        let path = vislab::walkthrough::CameraPath {
            name: "random".into(),
            frames: 24,
            fov_deg: 60.0,
            near: 0.1,
            far: 1000.0,
            keys: keys.iter().map(|&(x, y, z, tx, tz)| vislab::walkthrough::Key { eye: glam::Vec3::new(x, y, z), target: glam::Vec3::new(tx + 0.5, 1.0, tz + 0.5) }).collect(),
        };
        let setup = Setup { path, scene: &s, profile: vislab::profiles::load("gf8800").unwrap(), width: 96, height: 72, frames: 24, shader_mode: ShaderMode::Materials, hierarchy: HierarchyParams::default() };
        let rows = run(&setup, &[Algorithm::parse("chcpp", &[], 0, 50).unwrap()], None, &indicatif::ProgressBar::hidden()).unwrap().0;
        for (f, r) in rows[0].iter().enumerate() {
            proptest::prop_assert_eq!(r.false_negative_leaves, 0, "frame {}", f);
            proptest::prop_assert_eq!(r.wrong_pixels, 0, "frame {}", f);
        }
    }
}
