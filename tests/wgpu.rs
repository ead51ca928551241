//! Cross-checks of the wgpu backend against the simulated device (issue 9): depth, query
//! classification and CHC++'s visible sets agree on fixed frames of every scene. They
//! need a wgpu adapter — Mesa's lavapipe on a machine without a GPU. In CI (`CI` set) a
//! missing adapter fails; elsewhere these tests skip with a message.

mod common;

use common::TempDir;
use vislab::scenes::{self, LoadedScene, Scale};
use vislab_culling::chcpp::{ChcPlusPlus, ChcPlusPlusParams};
use vislab_culling::culler::{Culler, FrameInput};
use vislab_culling::HierarchyParams;
use vislab_raster::device::gpu::GpuDevice;
use vislab_raster::device::{CostProfile, Device, SimDevice};
use vislab_raster::{Channels, Frustum, NO_OBJECT};

const W: u32 = 160;
const H: u32 = 120;
/// Pixels an object may cover on one backend only (edge rules may differ).
const EDGE_PIXELS: usize = 4;

fn gpu<'a>(s: &'a LoadedScene) -> Option<GpuDevice<'a>> {
    match GpuDevice::new(&s.scene, W, H, None) {
        Ok(d) => Some(d),
        Err(e) if std::env::var_os("CI").is_some() => panic!("CI needs a wgpu adapter: {e}"),
        Err(e) => {
            eprintln!("skipping the wgpu cross-check: {e}");
            None
        }
    }
}

fn sim(s: &LoadedScene) -> SimDevice<'_> {
    SimDevice::new(&s.scene, CostProfile::zero("cross-check"), W, H, Channels { ids: true, gbuffer: false })
}

/// Frames a quarter and three quarters into each scene's first walkthrough.
fn views(s: &LoadedScene) -> Vec<(vislab_raster::Camera, u32)> {
    let p = &s.paths[0];
    [p.frames / 4, 3 * p.frames / 4].into_iter().map(|f| (p.camera(f), f)).collect()
}

#[test]
fn depth_of_full_renders_matches_the_cpu_rasterizer() {
    for name in ["city", "powerplant", "office", "cathedral"] {
        let s = scenes::load(name, Scale::Tiny, 1).unwrap();
        let Some(mut g) = gpu(&s) else { return };
        let mut c = sim(&s);
        for (camera, frame) in views(&s) {
            for d in [&mut c as &mut dyn Device, &mut g] {
                d.begin_frame(&camera, frame);
                (0..s.scene.objects.len() as u32).for_each(|o| d.draw(o));
            }
            let gf = g.read_frame();
            g.end_frame();
            let cf = c.frame_buffers();
            c.end_frame();
            let differ =
                cf.depth.iter().zip(&gf.depth).filter(|(a, b)| (**a - **b).abs() > 1e-5 * a.abs().max(1e-3)).count();
            let ids_differ = cf.ids.iter().zip(&gf.ids).filter(|(a, b)| a != b).count();
            let n = (W * H) as usize;
            let covered = gf.ids.iter().filter(|&&i| i != NO_OBJECT).count();
            assert!(covered * 10 >= n, "{name} frame {frame}: the GPU drew only {covered} pixels");
            assert!(
                differ * 1000 <= n && ids_differ * 1000 <= n,
                "{name} frame {frame} on {}: {differ} depth and {ids_differ} id pixels of {n} differ",
                g.adapter
            );
        }
    }
}

#[test]
fn queries_classify_hierarchy_nodes_alike() {
    for name in ["city", "powerplant", "office", "cathedral"] {
        let s = scenes::load(name, Scale::Tiny, 1).unwrap();
        let Some(mut g) = gpu(&s) else { return };
        let mut c = sim(&s);
        let h = vislab::build_hierarchy(&s.scene, 0, HierarchyParams::default());
        let (mut agree, mut total) = (0usize, 0usize);
        for (camera, frame) in views(&s) {
            let mut answers = vec![];
            for d in [&mut c as &mut dyn Device, &mut g] {
                d.begin_frame(&camera, frame);
                // Half the objects drawn, then every node queried against that depth.
                (0..s.scene.objects.len() as u32).step_by(2).for_each(|o| d.draw(o));
                let handles: Vec<_> = h.nodes.iter().map(|n| d.issue_query(&[n.bounds])).collect();
                answers.push(handles.into_iter().map(|q| d.wait(q) > 0).collect::<Vec<bool>>());
                d.end_frame();
            }
            let visible = answers[1].iter().filter(|&&v| v).count();
            assert!(
                visible > 0 && visible < answers[1].len(),
                "{name}: {visible} visible nodes, nothing to tell apart"
            );
            agree += answers[0].iter().zip(&answers[1]).filter(|(a, b)| a == b).count();
            total += h.nodes.len();
        }
        assert!(agree * 1000 >= total * 995, "{name}: {agree} of {total} query classifications agree on {}", g.adapter);
    }
}

#[test]
fn chcpp_renders_the_same_visible_set_on_both_backends() {
    for name in ["city", "office"] {
        let s = scenes::load(name, Scale::Tiny, 1).unwrap();
        let Some(mut g) = gpu(&s) else { return };
        let mut c = sim(&s);
        let mut h = vislab::build_hierarchy(&s.scene, 0, HierarchyParams::default());
        let materials: Vec<u32> = s.scene.objects.iter().map(|o| o.material).collect();
        let mut cullers =
            [ChcPlusPlus::new(ChcPlusPlusParams::default()), ChcPlusPlus::new(ChcPlusPlusParams::default())];
        let path = &s.paths[0];
        for frame in 0..path.frames.min(12) {
            let bounds: Vec<_> = s.scene.objects.iter().map(|o| o.bounds(frame)).collect();
            h.rebuild_dynamic(&bounds);
            let camera = path.camera(frame);
            let frustum = Frustum::from_view_projection(&camera.view_projection(W as f32 / H as f32));
            let input = FrameInput {
                hierarchy: &h,
                camera: &camera,
                frustum,
                frame,
                visible_leaves: &[],
                materials: &materials,
                potentially_visible: None,
            };
            c.begin_frame(&camera, frame);
            cullers[0].render_frame(&input, &mut c);
            let cpu_ids = c.frame_buffers().ids;
            c.end_frame();
            g.begin_frame(&camera, frame);
            cullers[1].render_frame(&input, &mut g);
            let gpu_ids = g.read_frame().ids;
            g.end_frame();
            // The same visible set up to edge rules: an object covering a few pixels on
            // one backend may be missing on the other; anything larger must be on both.
            let pixels = |ids: &[u32]| {
                let mut count = std::collections::BTreeMap::<u32, usize>::new();
                ids.iter().filter(|&&i| i != NO_OBJECT).for_each(|&i| *count.entry(i).or_default() += 1);
                count
            };
            let (a, b) = (pixels(&cpu_ids), pixels(&gpu_ids));
            for (one, other) in [(&a, &b), (&b, &a)] {
                for (o, &n) in one {
                    assert!(
                        n <= EDGE_PIXELS || other.contains_key(o),
                        "{name} frame {frame}: object {o} ({n} px) on one backend only"
                    );
                }
            }
            let differ = cpu_ids.iter().zip(&gpu_ids).filter(|(x, y)| x != y).count();
            assert!(differ * 1000 <= cpu_ids.len(), "{name} frame {frame}: {differ} id pixels differ");
        }
    }
}

#[test]
fn calibration_measures_a_profile_the_simulator_accepts() {
    let s = scenes::load("cathedral", Scale::Tiny, 1).unwrap();
    if gpu(&s).is_none() {
        return;
    }
    let c = vislab::calibrate::calibrate(None).unwrap();
    let p = CostProfile::parse(&vislab::calibrate::profile_text(&c, "measured"), "measured.toml").unwrap();
    assert_eq!(p.name, "measured");
    // Drawing, querying and waiting for a result cost time on any adapter.
    assert!(p.cpu_draw_us + p.gpu_draw_us > 0.0 && p.cpu_query_us > 0.0 && p.readback_latency_us > 0.0, "{p:?}");
}

#[test]
fn cull_on_wgpu_reports_the_fidelity_of_the_simulator() {
    let s = scenes::load("office", Scale::Tiny, 1).unwrap();
    if gpu(&s).is_none() {
        return;
    }
    let tmp = TempDir::new("wgpu-cull");
    let dir = tmp.join("out");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vislab"))
        .args(["cull", "--scene", "office", "--scale", "tiny", "--path", "orbit", "--frames", "8", "--width", "96"])
        .args(["--height", "72", "--algorithms", "vfc,chcpp", "--backend", "wgpu", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("fidelity.json")).unwrap()).unwrap();
    let keys: Vec<&str> = v["algorithms"]["chcpp"].as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["frame_ms", "queries", "state_changes", "draw_calls"]);
    // Both backends ran the same algorithm code on the same frames: CHC++ issues queries
    // on both, and VFC's draw calls are identical frame by frame.
    assert!(v["algorithms"]["chcpp"]["queries"]["mean_ratio"].as_f64().unwrap() > 0.0, "{v}");
    assert!((v["algorithms"]["vfc"]["draw_calls"]["mean_ratio"].as_f64().unwrap() - 1.0).abs() < 1e-12, "{v}");
    assert!(dir.join("sim").join("summary.json").is_file());
}

#[test]
fn gpu_time_is_measured_where_the_adapter_has_timestamps() {
    let s = scenes::load("city", Scale::Tiny, 1).unwrap();
    let Some(mut g) = gpu(&s) else { return };
    let (camera, frame) = views(&s)[0];
    g.begin_frame(&camera, frame);
    (0..s.scene.objects.len() as u32).for_each(|o| g.draw(o));
    let stats = g.end_frame();
    if g.has_timestamps() {
        assert!(stats.gpu_busy_ms > 0.0 && stats.gpu_busy_ms <= stats.frame_ms, "{stats:?}");
    } else {
        eprintln!("{} has no timestamp queries: GPU time is not measured", g.adapter);
        assert_eq!(stats.gpu_busy_ms, 0.0);
    }
}
