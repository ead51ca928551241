//! `vislab calibrate --backend wgpu`: measures the cost model's parameters on a wgpu
//! adapter with micro-benchmarks and writes them as a profile, so the simulator can be
//! compared with the hardware (issue 9). Each figure is the median of several runs.
//!
//! - draw overhead: frames of many draws of one tiny triangle; the CPU part is the time
//!   spent issuing, the GPU part the rest of the frame;
//! - per triangle: a mesh of many sub-pixel triangles against the tiny draw;
//! - per fragment: screen-filling quads at one depth (the first writes its fragments,
//!   the others are depth-tested and rejected);
//! - queries: frames of small-box queries waited for one by one; the latency is the time
//!   from issuing a query until its result is available;
//! - state changes: draws alternating with queries against both run alone;
//! - polls, traversal nodes and render-queue sorting: CPU loops on this machine;
//! - the frame constant: an empty frame.

use crate::error::{Error, Result};
use glam::Vec3;
use std::time::Instant;
use vislab_raster::device::gpu::GpuDevice;
use vislab_raster::device::Device;
use vislab_raster::{Camera, Material, Mesh, Motion, Object, Scene};

const RUNS: usize = 9;
const WIDTH: u32 = 512;
const HEIGHT: u32 = 512;

/// The measured parameters with the adapter's name.
pub struct Calibration {
    pub adapter: String,
    /// (field, value, how it was measured), in the profile's field order.
    pub fields: Vec<(&'static str, f64, String)>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The benchmark scene: a tiny triangle (object 0), a grid of sub-pixel triangles
/// (object 1), a screen-filling quad (object 2), all in front of the camera at the origin
/// looking down −z.
fn scene(grid: u32) -> Scene {
    let tiny = Mesh {
        positions: vec![Vec3::new(0.0, 0.0, -10.0), Vec3::new(0.001, 0.0, -10.0), Vec3::new(0.0, 0.001, -10.0)],
        triangles: vec![[0, 1, 2]],
    };
    let mut many = Mesh::default();
    for i in 0..grid * grid {
        let (x, y) = ((i % grid) as f32 / grid as f32 - 0.5, (i / grid) as f32 / grid as f32 - 0.5);
        let b = many.positions.len() as u32;
        many.positions.extend([Vec3::new(x, y, -10.0), Vec3::new(x + 0.002, y, -10.0), Vec3::new(x, y + 0.002, -10.0)]);
        many.triangles.push([b, b + 1, b + 2]);
    }
    let quad = Mesh {
        positions: vec![
            Vec3::new(-100.0, -100.0, -5.0),
            Vec3::new(100.0, -100.0, -5.0),
            Vec3::new(100.0, 100.0, -5.0),
            Vec3::new(-100.0, 100.0, -5.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    Scene {
        name: "calibration".into(),
        objects: vec![
            Object::new("tiny", tiny, 0, Motion::Static),
            Object::new("many", many, 0, Motion::Static),
            Object::new("quad", quad, 0, Motion::Static),
        ],
        materials: vec![Material { name: "plain".into(), albedo: Vec3::splat(0.7), shader_cost: 1.0 }],
    }
}

fn camera() -> Camera {
    Camera {
        position: Vec3::ZERO,
        forward: Vec3::NEG_Z,
        up: Vec3::Y,
        fov_y: 60f32.to_radians(),
        near: 0.1,
        far: 1000.0,
    }
}

/// Median wall time of a frame (ms) and of the CPU part inside `body` (ms).
fn frame_ms(d: &mut GpuDevice, body: &dyn Fn(&mut GpuDevice)) -> (f64, f64) {
    let (mut total, mut cpu) = (vec![], vec![]);
    for _ in 0..RUNS {
        let t = Instant::now();
        d.begin_frame(&camera(), 0);
        let c = Instant::now();
        body(d);
        cpu.push(c.elapsed().as_secs_f64() * 1e3);
        d.end_frame();
        total.push(t.elapsed().as_secs_f64() * 1e3);
    }
    (median(total), median(cpu))
}

/// Runs every micro-benchmark on the adapter matching `adapter`.
pub fn calibrate(adapter: Option<&str>) -> Result<Calibration> {
    let grid = 300u32;
    let s = scene(grid);
    let mut d = GpuDevice::new(&s, WIDTH, HEIGHT, adapter).map_err(|e| Error::new("--backend wgpu", e))?;
    let n = 2000u32;
    let (empty, _) = frame_ms(&mut d, &|_| {});
    let (draws, draws_cpu) = frame_ms(&mut d, &|d| (0..n).for_each(|_| d.draw(0)));
    let cpu_draw_us = draws_cpu * 1e3 / n as f64;
    let gpu_draw_us = ((draws - empty - draws_cpu) * 1e3 / n as f64).max(0.0);
    let copies = 20u32;
    let (many, _) = frame_ms(&mut d, &|d| (0..copies).for_each(|_| d.draw(1)));
    let (tiny, _) = frame_ms(&mut d, &|d| (0..copies).for_each(|_| d.draw(0)));
    let triangles = (copies * grid * grid) as f64;
    let gpu_triangle_ns = ((many - tiny) * 1e6 / triangles).max(0.0);
    // Quads at one depth: the first writes every fragment, the others fail the LESS test.
    let layers = 20u32;
    let (quads, _) = frame_ms(&mut d, &|d| (0..layers).for_each(|_| d.draw(2)));
    let (one_quad, _) = frame_ms(&mut d, &|d| d.draw(2));
    let fragments = (WIDTH * HEIGHT) as f64;
    let gpu_fragment_ns = ((quads - one_quad) * 1e6 / (fragments * (layers - 1) as f64)).max(0.0);
    let gpu_shaded_fragment_ns = ((one_quad - tiny / copies as f64 - empty) * 1e6 / fragments).max(0.0);
    let queries = 200u32;
    let small = vislab_raster::Aabb::new(Vec3::new(-0.01, -0.01, -10.1), Vec3::new(0.01, 0.01, -9.9));
    let issue_times = std::cell::RefCell::new(vec![]);
    let latencies = std::cell::RefCell::new(vec![]);
    let polls = std::cell::RefCell::new((0u64, 0.0f64));
    let (query_frame, _) = frame_ms(&mut d, &|d| {
        for _ in 0..queries {
            let t = Instant::now();
            let q = d.issue_query(&[small]);
            issue_times.borrow_mut().push(t.elapsed().as_secs_f64() * 1e6);
            loop {
                let p = Instant::now();
                let r = d.poll(q);
                let mut pc = polls.borrow_mut();
                pc.0 += 1;
                pc.1 += p.elapsed().as_secs_f64() * 1e6;
                if r.is_some() {
                    break;
                }
            }
            latencies.borrow_mut().push(t.elapsed().as_secs_f64() * 1e6);
        }
    });
    let cpu_query_us = median(issue_times.into_inner());
    let readback_latency_us = median(latencies.into_inner());
    let (poll_count, poll_us) = polls.into_inner();
    let cpu_poll_us = poll_us / poll_count.max(1) as f64;
    let gpu_query_us = ((query_frame - empty) * 1e3 / queries as f64 - readback_latency_us).max(0.0);
    let pairs = 200u32;
    let (mixed, mixed_cpu) = frame_ms(&mut d, &|d| {
        for _ in 0..pairs {
            d.draw(0);
            d.issue_query(&[small]);
        }
    });
    let (apart, apart_cpu) = frame_ms(&mut d, &|d| {
        (0..pairs).for_each(|_| d.draw(0));
        (0..pairs).for_each(|_| {
            d.issue_query(&[small]);
        });
    });
    // 2·pairs switches against 2 when run apart.
    let switches = (2 * pairs - 2) as f64;
    let cpu_state_change_us = ((mixed_cpu - apart_cpu) * 1e3 / switches).max(0.0);
    let gpu_state_change_us = (((mixed - mixed_cpu) - (apart - apart_cpu)) * 1e3 / switches).max(0.0);
    let (cpu_node_ns, cpu_sort_item_ns) = cpu_loops();
    let m = |s: &str| s.to_string();
    Ok(Calibration {
        adapter: d.adapter.clone(),
        fields: vec![
            ("cpu_draw_us", cpu_draw_us, m("time spent issuing 2000 draws of a 1-triangle mesh, per draw")),
            ("cpu_query_us", cpu_query_us, m("time spent issuing one small-box query (its submission included)")),
            (
                "cpu_state_change_us",
                cpu_state_change_us,
                m("issue time of 200 draw/query pairs alternating, less the same run apart, per switch"),
            ),
            ("cpu_poll_us", cpu_poll_us, m("time per non-blocking poll while waiting for query results")),
            ("cpu_node_ns", cpu_node_ns, m("a front-to-back heap push and pop on this CPU, per node")),
            ("cpu_sort_item_ns", cpu_sort_item_ns, m("sorting (material, object) pairs on this CPU, per item")),
            (
                "gpu_draw_us",
                gpu_draw_us,
                m("frame time of 2000 tiny draws beyond the CPU issue time and an empty frame, per draw"),
            ),
            (
                "gpu_triangle_ns",
                gpu_triangle_ns,
                m("20 draws of 90,000 sub-pixel triangles against 20 tiny draws, per triangle"),
            ),
            (
                "gpu_fragment_ns",
                gpu_fragment_ns,
                m("19 extra screen-filling quads at the same depth (depth-tested, rejected), per fragment"),
            ),
            (
                "gpu_shaded_fragment_ns",
                gpu_shaded_fragment_ns,
                m("one screen-filling quad written, per fragment (the backend's shader writes an id)"),
            ),
            (
                "gpu_query_us",
                gpu_query_us,
                m("frame time of 200 small-box queries waited for one by one, less their latency, per query"),
            ),
            (
                "gpu_query_fragment_ns",
                gpu_fragment_ns,
                m("as gpu_fragment_ns: query fragments are depth-tested without writes"),
            ),
            (
                "gpu_state_change_us",
                gpu_state_change_us,
                m("frame time of alternating draws and queries beyond the same run apart, per switch"),
            ),
            (
                "readback_latency_us",
                readback_latency_us,
                m("from issuing a small-box query until a poll returns its result"),
            ),
            ("frame_us", empty * 1e3, m("an empty frame: its clear pass, submission and synchronisation")),
        ],
    })
}

/// CPU costs of traversal steps and render-queue sorting, in ns per item.
fn cpu_loops() -> (f64, f64) {
    let n = 200_000u32;
    let mut heap = std::collections::BinaryHeap::new();
    let t = Instant::now();
    for i in 0..n {
        heap.push((std::cmp::Reverse(i.wrapping_mul(2_654_435_761) % 1000), i));
        if heap.len() > 64 {
            heap.pop();
        }
    }
    let node = t.elapsed().as_secs_f64() * 1e9 / n as f64;
    let mut items: Vec<(u32, u32)> = (0..n).map(|i| (i.wrapping_mul(2_654_435_761) % 97, i)).collect();
    let t = Instant::now();
    items.sort_unstable();
    let sort = t.elapsed().as_secs_f64() * 1e9 / n as f64;
    std::hint::black_box((heap.len(), items.len()));
    (node, sort)
}

/// The profile file of a calibration.
pub fn profile_text(c: &Calibration, name: &str) -> String {
    let mut s = format!(
        "# Cost profile measured by `vislab calibrate --backend wgpu` on {} ({}×{} target).\n# Each value is the median of {RUNS} runs of a micro-benchmark; how each was measured is noted.\nname = \"{name}\"\n",
        c.adapter, WIDTH, HEIGHT
    );
    for (field, value, how) in &c.fields {
        s += &format!("\n# {how}\n{field} = {value:.6}\n");
    }
    s
}
