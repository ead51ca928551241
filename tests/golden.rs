//! Fresh renders match the golden images in golden/, and fresh culling runs its figures
//! (both rewritten only by `vislab golden --bless`); the comparisons do catch a wrong
//! image and a moved figure.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use vislab::{golden, golden_figures};

#[test]
fn renders_match_the_golden_images() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    let diff = Path::new(env!("CARGO_TARGET_TMPDIR")).join("golden-diff");
    for (scene, path, frame) in golden::VIEWS {
        let c = golden::compare(&dir, &diff, scene, path, frame).unwrap();
        assert!(c.passes(), "{path} frame {frame}: {c:?}; diff images in {}", diff.display());
    }
}

/// An empty folder `name` under the test target's scratch space.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_wrong_golden_image_fails_and_leaves_a_diff() {
    let tmp = scratch("golden-wrong");
    // Bless the street view, then put another frame's files under its name.
    golden::bless(&tmp, "city", "city/street", 30).unwrap();
    let from = tmp.join(golden::view_name("city/street", 30));
    let to = tmp.join(golden::view_name("city/street", 10));
    std::fs::rename(&from, &to).unwrap();
    let c = golden::compare(&tmp, &tmp.join("diff"), "city", "city/street", 10).unwrap();
    assert!(!c.passes(), "{c:?}");
    assert!(tmp.join("diff").join("diff_city_street_10_depth.png").exists());
}

#[test]
fn golden_files_of_another_size_are_an_error_naming_the_file() {
    let tmp = scratch("golden-size");
    golden::bless(&tmp, "city", "city/street", 10).unwrap();
    let view = tmp.join(golden::view_name("city/street", 10));
    for file in ["color.png", "ids.png"] {
        let blessed = std::fs::read(view.join(file)).unwrap();
        vislab_raster::images::write_png(&view.join(file), 32, 24, &[[0, 0, 0]; 32 * 24]).unwrap();
        let e = golden::compare(&tmp, &tmp.join("diff"), "city", "city/street", 10).unwrap_err().to_string();
        assert!(e.contains(file) && e.contains("32x24, expected 320x240"), "{e}");
        std::fs::write(view.join(file), blessed).unwrap();
    }
    assert!(golden::compare(&tmp, &tmp.join("diff"), "city", "city/street", 10).unwrap().passes());
}

/// The figures freshly run, once for every test of this file that needs them.
fn fresh() -> &'static Value {
    static FRESH: OnceLock<Value> = OnceLock::new();
    FRESH.get_or_init(|| golden_figures::figures().unwrap())
}

#[test]
fn fresh_runs_match_the_golden_figures() {
    let golden = golden_figures::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("golden")).unwrap();
    // The reference itself holds what the culling tests assert of every run.
    golden_figures::conservative(&golden).unwrap();
    let moved = golden_figures::differences(&golden, fresh());
    assert!(moved.is_empty(), "figures moved (`vislab golden` lists them): {moved:?}");
}

#[test]
fn a_moved_or_missing_figure_is_named() {
    // Fresh figures written with three changed, read back and compared with them: a
    // count off by one, a figure gone and an RMSE moved by a few ulps are each named.
    let tmp = scratch("golden-figures");
    std::fs::create_dir_all(&tmp).unwrap();
    let mut v = fresh().clone();
    let chcpp = v["culling"]["city/street"]["chcpp"].as_object_mut().unwrap();
    let queries = chcpp["queries"].as_u64().unwrap();
    chcpp["queries"] = (queries + 1).into();
    let idle = chcpp.remove("gpu_idle_ms").unwrap();
    let tssao = &mut v["ao"]["cathedral/orbit"]["tssao"]["rmse_vs_raytraced"];
    let rmse = tssao.clone();
    *tssao = (rmse.as_f64().unwrap() * (1.0 + 1e-15)).into();
    let file = tmp.join(golden_figures::FILE);
    std::fs::write(&file, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let moved = golden_figures::differences(&golden_figures::read(&tmp).unwrap(), fresh());
    let named: Vec<_> = moved.iter().map(|d| (d.figure.as_str(), d.golden.clone(), d.now.clone())).collect();
    assert_eq!(
        named,
        [
            ("culling/city/street/chcpp/queries", (queries + 1).into(), queries.into()),
            ("culling/city/street/chcpp/gpu_idle_ms", Value::Null, idle),
            (
                "ao/cathedral/orbit/tssao/rmse_vs_raytraced",
                v["ao"]["cathedral/orbit"]["tssao"]["rmse_vs_raytraced"].clone(),
                rmse
            ),
        ]
    );
    std::fs::remove_file(&file).unwrap();
    let e = golden_figures::read(&tmp).unwrap_err().to_string();
    assert!(e.contains("figures.json"), "{e}");
}
