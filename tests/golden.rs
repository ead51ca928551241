//! Fresh renders match the golden images in golden/ (rewritten only by
//! `vislab golden --bless`), and the comparison does catch a wrong image.

use std::path::{Path, PathBuf};
use vislab::golden;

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
