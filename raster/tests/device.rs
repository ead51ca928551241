//! The simulated device against hand-computed expectations.

use glam::Vec3;
use vislab_raster::device::{CostProfile, CpuWork, Device, ShaderMode, SimDevice};
use vislab_raster::{Aabb, Camera, Channels, Material, Mesh, Motion, Object, Scene};

/// 64×64 pixels; object 0 is a quad at distance 10 covering the whole screen, object 1
/// the same with another material, object 2 a small quad.
fn scene() -> Scene {
    let quad = |z: f32, h: f32| Mesh {
        positions: vec![Vec3::new(-h, -h, z), Vec3::new(h, -h, z), Vec3::new(h, h, z), Vec3::new(-h, h, z)],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    let m = |name: &str, cost: f32| Material { name: name.into(), albedo: Vec3::ONE, shader_cost: cost };
    Scene {
        name: "test".into(),
        objects: vec![
            Object::new("wall", quad(-10.0, 100.0), 0, Motion::Static),
            Object::new("wall2", quad(-10.0, 100.0), 1, Motion::Static),
            Object::new("small", quad(-5.0, 0.1), 0, Motion::Static),
        ],
        materials: vec![m("a", 1.0), m("b", 2.0)],
    }
}

fn camera() -> Camera {
    Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.5, 100.0)
}

fn profile() -> CostProfile {
    CostProfile {
        name: "hand".into(),
        cpu_draw_us: 1.0,
        cpu_query_us: 2.0,
        cpu_state_change_us: 3.0,
        cpu_poll_us: 0.5,
        cpu_node_ns: 10.0,
        cpu_sort_item_ns: 20.0,
        gpu_draw_us: 4.0,
        gpu_triangle_ns: 1000.0,
        gpu_fragment_ns: 1.0,
        gpu_shaded_fragment_ns: 2.0,
        gpu_query_us: 5.0,
        gpu_query_fragment_ns: 0.5,
        gpu_state_change_us: 6.0,
        readback_latency_us: 10.0,
        frame_us: 0.0,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// A box behind the wall whose front face covers the whole screen.
fn hidden_box() -> Aabb {
    Aabb::new(Vec3::new(-1000.0, -1000.0, -30.0), Vec3::new(1000.0, 1000.0, -20.0))
}

#[test]
fn one_draw() {
    let s = scene();
    let mut d = SimDevice::new(&s, profile(), 64, 64, Channels::default());
    d.begin_frame(&camera(), 0);
    d.draw(0);
    let f = d.end_frame();
    // CPU: state change 3 + draw 1 = 4 µs. GPU: state 3..9, then the draw from 9:
    // 4 + 2 triangles · 1 + 4096 fragments · 1 ns + 4096 shaded · 2 ns = 18.288 µs.
    assert_eq!((f.draw_calls, f.triangles, f.fragments, f.shaded_fragments, f.state_changes), (1, 2, 4096, 4096, 1));
    assert!(close(f.cpu_busy_ms, 0.004), "{f:?}");
    assert!(close(f.gpu_busy_ms, 0.006 + 0.018288), "{f:?}");
    assert!(close(f.frame_ms, 0.027288), "{f:?}");
    assert!(close(f.gpu_idle_ms, 0.003), "{f:?}");
    assert_eq!(f.cpu_stall_ms, 0.0);
}

#[test]
fn a_query_waited_on_at_once_stalls_for_queued_work_query_and_latency() {
    let s = scene();
    let mut d = SimDevice::new(&s, profile(), 64, 64, Channels::default());
    d.begin_frame(&camera(), 0);
    d.draw(0);
    let q = d.issue_query(&[hidden_box()]);
    assert_eq!(d.wait(q), 0, "the box is behind the wall");
    let f = d.end_frame();
    // CPU: state 3, draw 1, state 3, query 2, wait 0.5 → 9.5 µs.
    // GPU: 3..9 state, 9..27.288 draw, 27.288..33.288 state, query 33.288..38.288: the
    // box lies behind every tile's farthest depth, so hierarchical z rejects it before
    // any fragment (as coarse z-culling hardware does) and only the 5 µs fixed cost
    // counts. Available at 48.288; stall 48.288 − 9.5 = 38.788 µs.
    assert!(close(f.cpu_stall_ms, 0.038788), "{f:?}");
    assert!(close(f.frame_ms, 0.048288), "{f:?}");
    assert_eq!((f.single_queries, f.query_fragments, f.state_changes, f.polls), (1, 0, 2, 1));
}

#[test]
fn interleaved_draws_and_queries_keep_the_gpu_busy() {
    let s = scene();
    let mut p = CostProfile::zero("t");
    (p.cpu_draw_us, p.cpu_query_us, p.gpu_draw_us, p.gpu_query_us, p.readback_latency_us) = (1.0, 1.0, 3.0, 2.0, 4.0);
    let mut d = SimDevice::new(&s, p, 64, 64, Channels::default());
    d.begin_frame(&camera(), 0);
    d.draw(2); // CPU 0..1, GPU 1..4
    let q = d.issue_query(&[hidden_box()]); // CPU 1..2, GPU 4..6, available 10
    d.draw(2); // CPU 2..3, GPU 6..9
    assert_eq!(d.poll(q), None, "at 3 µs the result (10 µs) is not there");
    d.draw(2); // CPU 3..4, GPU 9..12
    let visible = d.wait(q); // CPU waits 4 → 10
    assert!(visible > 0, "the small quad does not hide the box");
    let f = d.end_frame();
    assert!(close(f.cpu_stall_ms, 0.006), "{f:?}");
    assert!(close(f.gpu_busy_ms, 0.011), "{f:?}");
    // The frame ends at max(CPU 10, GPU 12) = 12; the GPU idled only before the first
    // draw (0..1).
    assert!(close(f.frame_ms, 0.012), "{f:?}");
    assert!(close(f.gpu_idle_ms, 0.001), "{f:?}");
}

#[test]
fn query_fragments_cost_when_not_rejected_by_hierarchical_z() {
    let s = scene();
    let mut p = CostProfile::zero("t");
    (p.gpu_query_us, p.gpu_query_fragment_ns) = (1.0, 0.5);
    let mut d = SimDevice::new(&s, p, 64, 64, Channels::default());
    d.begin_frame(&camera(), 0);
    let q = d.issue_query(&[hidden_box()]);
    assert_eq!(d.wait(q), 4096, "nothing drawn: the whole front face passes");
    let f = d.end_frame();
    // 1 µs + 4096 · 0.5 ns.
    assert!(close(f.frame_ms, 0.003048), "{f:?}");
    assert_eq!(f.query_fragments, 4096);
}

#[test]
fn availability_starts_exactly_at_the_latency_boundary() {
    let s = scene();
    let mut p = CostProfile::zero("t");
    (p.gpu_query_us, p.readback_latency_us, p.cpu_node_ns) = (5.0, 10.0, 1000.0);
    let mut d = SimDevice::new(&s, p, 64, 64, Channels::default());
    d.begin_frame(&camera(), 0);
    let q = d.issue_query(&[hidden_box()]); // done at 5, available at 15
    assert_eq!(d.poll(q), None);
    d.cpu_work(CpuWork::Nodes, 14);
    assert_eq!(d.poll(q), None, "14 µs: one microsecond early");
    d.cpu_work(CpuWork::Nodes, 1);
    assert_eq!(d.poll(q), Some(4096), "15 µs: available");
    let f = d.end_frame();
    assert_eq!(f.nodes, 15);
    assert_eq!(f.cpu_stall_ms, 0.0);
}

#[test]
fn a_poll_loop_spins_until_the_result_arrives() {
    let s = scene();
    let mut p = CostProfile::zero("t");
    (p.gpu_query_us, p.readback_latency_us, p.cpu_poll_us) = (2.0, 5.0, 1.5);
    let mut d = SimDevice::new(&s, p, 64, 64, Channels::default());
    d.begin_frame(&camera(), 0);
    let q = d.issue_query(&[hidden_box()]); // available at 7
    let mut polls = 0;
    while d.poll(q).is_none() {
        polls += 1;
        assert!(polls < 100);
    }
    // Polls end at 1.5, 3, 4.5, 6 (not yet), 7.5 (there).
    assert_eq!(polls, 4);
    let f = d.end_frame();
    assert_eq!(f.polls, 5);
    assert!(close(f.cpu_busy_ms, 0.0075));
}

#[test]
fn state_changes_follow_materials_and_queries() {
    let s = scene();
    let run = |mode: ShaderMode| {
        let mut d = SimDevice::new(&s, profile(), 64, 64, Channels::default());
        d.shader_mode = mode;
        d.begin_frame(&camera(), 0);
        d.draw(0);
        d.draw(2); // same material as 0: no change
        d.draw(1); // material 1
        d.issue_query(&[hidden_box()]);
        d.issue_query(&[hidden_box(), hidden_box()]); // still in query mode
        d.draw(0);
        d.end_frame()
    };
    let f = run(ShaderMode::Materials);
    assert_eq!(f.state_changes, 4, "m0, m1, query, m0");
    assert_eq!((f.single_queries, f.multi_queries, f.query_boxes), (1, 1, 3));
    let f = run(ShaderMode::DepthOnly);
    assert_eq!(f.state_changes, 3, "shade, query, shade");
    assert_eq!(f.shaded_fragments, run(ShaderMode::Fixed).shaded_fragments);
}

#[test]
fn frames_chain_and_statistics_do_not_depend_on_threads() {
    let s = scene();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut d = SimDevice::new(&s, profile(), 64, 64, Channels::default());
            let mut all = vec![];
            for frame in 0..3 {
                d.begin_frame(&camera(), frame);
                d.draw(0);
                let q = d.issue_query(&[hidden_box()]);
                d.draw(2);
                d.wait(q);
                all.push(d.end_frame());
            }
            (all, d.now_us())
        })
    };
    let (a, end) = run(1);
    assert_eq!((a.clone(), end), run(2));
    let total: f64 = a.iter().map(|f| f.frame_ms).sum();
    assert!((total * 1e3 - end).abs() < 1e-9, "each frame starts where the last ended");
}

#[test]
fn the_frame_constant_is_paid_once_at_the_end_of_the_frame() {
    let s = scene();
    let mut p = CostProfile::zero("t");
    (p.cpu_draw_us, p.gpu_draw_us) = (1.0, 3.0);
    let frame = |frame_us: f64| {
        let mut d = SimDevice::new(&s, CostProfile { frame_us, ..p.clone() }, 64, 64, Channels::default());
        d.begin_frame(&camera(), 0);
        d.draw(2);
        d.end_frame()
    };
    let (without, with) = (frame(0.0), frame(250.0));
    assert!(close(with.frame_ms - without.frame_ms, 0.25), "{without:?} {with:?}");
    assert!(close(with.cpu_busy_ms - without.cpu_busy_ms, 0.25));
    assert!(close(with.gpu_busy_ms, without.gpu_busy_ms), "the GPU does not pay it");
}
