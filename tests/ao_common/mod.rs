//! Scenes, cameras and references shared by the AO tests.

use glam::Vec3;
use vislab::ao_experiment::render_frame;
use vislab::scenes::shapes::cuboid;
use vislab::scenes::{LoadedScene, Scale};
use vislab_ao::guard::GuardBand;
use vislab_ao::ssao::REFERENCE_FIRST;
use vislab_ao::{Blur, Estimator, GBuffer, Kernel, Samples, Ssao};
use vislab_raster::{Camera, Channels, Material, Motion, Object, Rasterizer, Scene};

/// A scene of the given objects, one grey material.
pub fn scene(objects: Vec<Object>) -> LoadedScene {
    let materials = vec![Material { name: "grey".into(), albedo: Vec3::splat(0.7), shader_cost: 1.0 }];
    LoadedScene { scene: Scene { name: "test".into(), objects, materials }, scale: Scale::Tiny, seed: 1, paths: vec![] }
}

/// A static box.
pub fn solid(name: &str, min: Vec3, max: Vec3) -> Object {
    Object::new(name, cuboid(min, max), 0, Motion::Static)
}

/// A 20 m floor with a wall along x = 0 (the corner of the AO tests).
pub fn corner() -> Vec<Object> {
    vec![
        solid("floor", Vec3::new(-10.0, -0.2, -10.0), Vec3::new(10.0, 0.0, 10.0)),
        solid("wall", Vec3::new(-0.5, 0.0, -10.0), Vec3::new(0.0, 4.0, 10.0)),
    ]
}

pub fn camera(eye: Vec3, target: Vec3) -> Camera {
    Camera::look_at(eye, target, 60f32.to_radians(), 0.05, 200.0)
}

/// Renders the G-buffer of `frame`.
pub fn gbuffer(s: &LoadedScene, cam: &Camera, frame: u32, w: u32, h: u32) -> GBuffer {
    let mut r = Rasterizer::new(w, h, Channels { ids: true, gbuffer: true });
    render_frame(&mut r, s, cam, frame, &GuardBand::new(w, h, 0.0)).expect("render").outer
}

/// The converged same-estimator reference (1024 samples of its own, no blur).
pub fn converged(g: &GBuffer, e: Estimator) -> Vec<f32> {
    Ssao { estimator: e, kernel: Kernel::default(), samples: 1024, blur: Blur::None, first: REFERENCE_FIRST }
        .run(g, &Samples::default())
        .ao
}

/// SSAO with `n` samples and no blur.
pub fn ssao(g: &GBuffer, e: Estimator, n: u32) -> Vec<f32> {
    Ssao { estimator: e, kernel: Kernel::default(), samples: n, blur: Blur::None, first: 0 }
        .run(g, &Samples::default())
        .ao
}

/// Every value is a number in [0, 1].
pub fn in_unit_range(ao: &[f32]) -> bool {
    ao.iter().all(|v| (0.0..=1.0).contains(v))
}
