//! The rasterizer kernels of `vislab bench raster` under criterion.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Mat4;
use std::hint::black_box;
use vislab::bench::{random_triangles, QueryScene, CITY, QUERIES, QUERY_SCREEN, RANDOM};
use vislab::scenes::{self, Scale};
use vislab_raster::{Channels, Rasterizer};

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
    let (w, h) = QUERY_SCREEN;
    let mut r = Rasterizer::new(w, h, Channels::default());
    for (name, covered) in QUERIES {
        let scene = QueryScene::new(covered);
        // One iteration is one query; each pass starts a frame and queries up to all the
        // workload's boxes, as `vislab bench raster` does.
        c.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                let mut left = iters as usize;
                while left > 0 {
                    let batch = left.min(scene.boxes.len());
                    total += scene.time_queries(&mut r, &scene.boxes[..batch]);
                    left -= batch;
                }
                total
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = random, city_frame, queries
}
criterion_main!(benches);
