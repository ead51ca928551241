//! Path files, cost profiles, device scripts and view cell files never panic on any text.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(path) = vislab::walkthrough::CameraPath::parse(text, "fuzz.path") {
        for f in [0, path.frames / 2, path.frames.saturating_sub(1)] {
            let _ = path.camera(f);
        }
    }
    let _ = vislab_raster::device::CostProfile::parse(text, "fuzz.toml");
    let scene = vislab_raster::Scene::default();
    let _ = vislab::trace::parse(text, "fuzz.script", &scene);
    if let Ok(cells) = vislab_culling::pvs::file::PvsCells::parse(text) {
        let _ = cells.cell_at(glam::Vec3::ZERO);
        let _ = cells.to_text();
    }
});
