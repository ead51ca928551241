//! The rasterizer kernels of `vislab bench raster` under criterion.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{Mat4, Vec3};
use std::hint::black_box;
use vislab::bench::{random_triangles, CITY, RANDOM};
use vislab::scenes::{self, Scale};
use vislab_raster::{Aabb, Camera, Channels, Mesh, QueryMode, Rasterizer};

fn random(c: &mut Criterion) {
    for (name, legs, f2b) in RANDOM {
        let mesh = random_triangles(100_000, legs, f2b);
        let mut r = Rasterizer::new(1920, 1080, Channels::default());
        c.bench_function(name, |b| {
            b.iter(|| {
                r.begin_frame(Mat4::IDENTITY, Mat4::IDENTITY);
                r.draw(&mesh, &Mat4::IDENTITY, None, 0, 0, false);
                black_box(r.stats().written)
            })
        });
    }
}

fn city_frame(c: &mut Criterion) {
    let city = scenes::load("city", Scale::Default, 1).expect("city");
    let cam = city.path("city/street").expect("path").camera(0);
    let mut r = Rasterizer::new(1024, 768, Channels { ids: true, gbuffer: false });
    c.bench_function(CITY, |b| b.iter(|| black_box(vislab::render::render_all(&mut r, &city, &cam, 0).depth.len())));
}

fn queries(c: &mut Criterion) {
    let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.1, 100.0);
    let wall = Mesh {
        positions: vec![
            Vec3::new(-100.0, -100.0, -2.0),
            Vec3::new(100.0, -100.0, -2.0),
            Vec3::new(100.0, 100.0, -2.0),
            Vec3::new(-100.0, 100.0, -2.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    let hidden = Aabb::new(Vec3::new(-0.2, -0.1, -10.5), Vec3::new(0.2, 0.1, -9.5));
    let mut r = Rasterizer::new(1920, 1080, Channels::default());
    // Time only the queries; the frame is reset every 1,000 so its arenas stay small.
    c.bench_function("query_hiz_reject", |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let batch = left.min(1000);
                r.begin_frame(cam.view(), cam.projection(16.0 / 9.0));
                r.draw(&wall, &Mat4::IDENTITY, None, 0, 0, false);
                r.flush();
                let t = std::time::Instant::now();
                for _ in 0..batch {
                    let q = r.query(&[hidden], QueryMode::Count);
                    black_box(r.result(q));
                }
                total += t.elapsed();
                left -= batch;
            }
            total
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = random, city_frame, queries
}
criterion_main!(benches);
