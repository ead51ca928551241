//! Triangle setup and rasterization never panic, whatever the coordinates: up to ±1e30,
//! NaN, infinities, zero area, and many triangles at once.
#![no_main]
use glam::{Mat4, Vec3};
use libfuzzer_sys::fuzz_target;
use vislab_raster::{Aabb, Camera, Channels, Mesh, QueryMode, Rasterizer};

fuzz_target!(|data: &[u8]| {
    let floats: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| {
            let v = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            // Map most inputs into a useful range, keep the special values.
            if v.is_finite() && v.abs() > 1e30 { v.signum() * 1e30 } else { v }
        })
        .collect();
    let positions: Vec<Vec3> = floats.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])).collect();
    if positions.len() < 3 {
        return;
    }
    let n = positions.len() as u32;
    let triangles = (0..n / 3).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    let mesh = Mesh { positions, triangles };
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 1.0, 0.1, 100.0);
    for channels in [Channels::default(), Channels { ids: true, gbuffer: true }] {
        let mut r = Rasterizer::new(67, 45, channels);
        r.begin_frame(cam.view(), cam.projection(67.0 / 45.0));
        r.draw(&mesh, &Mat4::IDENTITY, Some(&Mat4::from_rotation_y(0.1)), 0, 0, data.first().is_some_and(|b| b & 1 == 1));
        let b = Aabb::new(mesh.positions[0].min(mesh.positions[1]), mesh.positions[0].max(mesh.positions[1]));
        let q = r.query(&[b], QueryMode::Count);
        let _ = r.result(q);
        let f = r.frame();
        assert!(f.depth.iter().all(|d| !d.is_nan()));
    }
});
