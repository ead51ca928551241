//! The culling algorithms on every walkthrough at tiny scale: conservative configurations
//! draw every visible leaf and leave no wrong pixel on any frame; CHC++ with all its
//! components off is CHC; results do not depend on the thread count.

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
