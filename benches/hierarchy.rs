//! Object hierarchy construction on the default scenes.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use vislab::scenes::{self, Scale};
use vislab_culling::HierarchyParams;

fn build(c: &mut Criterion) {
    for name in ["city", "powerplant"] {
        let s = scenes::load(name, Scale::Default, 1).expect("scene");
        c.bench_function(&format!("hierarchy_build_{name}"), |b| {
            b.iter(|| black_box(vislab::build_hierarchy(&s.scene, 0, HierarchyParams::default())))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = build
}
criterion_main!(benches);
