//! TSSAO stability where temporal methods fail (issue 6, item 5). Each scenario states
//! its pass criterion next to it. Common to all: AO stays in [0, 1] (never NaN), and the
//! error against the converged same-estimator reference (1024 samples) returns to the
//! converged level — that of SSAO with 256 samples on the same frame, ×1.25 — within a
//! stated number of frames of the event.

mod ao_common;

use ao_common::*;
use glam::Vec3;
use vislab::scenes::shapes::cuboid;
use vislab_ao::metrics::rmse;
use vislab_ao::{Estimator, GBuffer, Invalidation, Tssao, TssaoFrame, TssaoParams};
use vislab_raster::{Animation, Camera, Motion, Object};

const W: u32 = 112;
const H: u32 = 84;

/// One frame of a scenario: TSSAO's output and its errors.
struct Step {
    g: GBuffer,
    out: TssaoFrame,
    error: f64,
    /// The converged level of this frame (SSAO-256 against the same reference).
    level: f64,
    /// Plain 32-sample SSAO on this frame.
    ssao32: f64,
    reference: Vec<f32>,
}

/// Runs TSSAO over `cameras` (frame i uses camera i and the scene at frame i).
fn run(s: &vislab::scenes::LoadedScene, cameras: &[Camera], params: TssaoParams) -> Vec<Step> {
    let mut t = Tssao::new(params);
    cameras
        .iter()
        .enumerate()
        .map(|(i, cam)| {
            let g = gbuffer(s, cam, i as u32, W, H);
            let out = t.step(g.clone());
            assert!(in_unit_range(&out.ao), "frame {i}: AO outside [0, 1] or NaN");
            let reference = converged(&g, Estimator::Ritschel);
            let error = rmse(&out.ao, &reference, &g);
            let level = 1.25 * rmse(&ssao(&g, Estimator::Ritschel, 256), &reference, &g);
            let ssao32 = rmse(&ssao(&g, Estimator::Ritschel, 32), &reference, &g);
            Step { g, out, error, level, ssao32, reference }
        })
        .collect()
}

/// The first frame at or after `from` whose error is at the converged level.
fn recovered(steps: &[Step], from: usize) -> Option<usize> {
    (from..steps.len()).find(|&i| steps[i].error <= steps[i].level)
}

fn room() -> Vec<Object> {
    let mut o = corner();
    o.push(solid("crate", Vec3::new(1.0, 0.0, -1.0), Vec3::new(2.0, 1.0, 0.0)));
    o.push(solid("pillar", Vec3::new(2.5, 0.0, 1.5), Vec3::new(2.8, 3.0, 1.8)));
    o
}

fn still(cam: Camera, n: usize) -> Vec<Camera> {
    vec![cam; n]
}

/// Fast camera rotation: 6° per frame for 15 frames, then still. Pass: during the turn
/// never worse than 1.5× plain SSAO-32; converged level again within n_max / k₂ = 125
/// frames of the stop: the bilinear blur of each reprojection step stays in the history
/// until the n_max clamp lets it decay (thesis 5.2.3).
#[test]
fn fast_camera_rotation() {
    let s = scene(room());
    let eye = Vec3::new(5.0, 2.5, 5.0);
    let mut cams: Vec<Camera> = (0..15)
        .map(|i| {
            let a = (225.0 - 6.0 * i as f32).to_radians();
            camera(eye, eye + Vec3::new(libm::cosf(a), -0.35, libm::sinf(a)))
        })
        .collect();
    let last = *cams.last().unwrap();
    cams.extend(still(last, 130));
    let steps = run(&s, &cams, TssaoParams::default());
    for (i, st) in steps.iter().enumerate().take(15) {
        assert!(st.error <= 1.5 * st.ssao32, "frame {i}: {} vs SSAO-32 {}", st.error, st.ssao32);
    }
    let back = recovered(&steps, 15).expect("never recovered");
    assert!(back <= 15 + 125, "recovered at frame {back}");
}

/// A camera cut. Pass: ≥ 95% of pixels lose their history, error ≤ SSAO-32 right after
/// the cut ×1.5, converged level within 40 frames.
#[test]
fn camera_cut() {
    let s = scene(room());
    let mut cams = still(camera(Vec3::new(5.0, 2.5, 5.0), Vec3::new(0.5, 0.0, 0.0)), 30);
    cams.extend(still(camera(Vec3::new(-4.0, 6.0, -6.0), Vec3::new(2.0, 0.0, 2.0)), 60));
    let steps = run(&s, &cams, TssaoParams::default());
    let cut = &steps[30];
    let covered = cut.g.valid.iter().filter(|&&v| v).count();
    let kept = (0..cut.g.len()).filter(|&i| cut.g.valid[i] && cut.out.invalidation[i] == Invalidation::Valid).count();
    assert!((kept as f64) < 0.05 * covered as f64, "{kept} of {covered} kept");
    assert!(cut.error <= 1.5 * cut.ssao32, "{} vs {}", cut.error, cut.ssao32);
    let back = recovered(&steps, 30).expect("never recovered");
    assert!(back <= 30 + 40, "recovered at frame {back}");
}

/// Fig. 5.5: a box lifted off the floor. The floor around it is not disoccluded, only its
/// neighbourhood changes. Pass: the mean error on the floor around the box stays ≤ 0.03
/// from frame 3 on (the contact shadow follows within a few frames), and without the
/// neighbourhood test (eq. 5.9) it is larger (the stale shadow of fig. 5.5 left).
#[test]
fn box_lifted_off_the_floor() {
    let mut objects = vec![solid("floor", Vec3::new(-10.0, -0.2, -10.0), Vec3::new(10.0, 0.0, 10.0))];
    objects.push(Object::new(
        "box",
        cuboid(Vec3::new(-0.6, 0.0, -0.6), Vec3::new(0.6, 1.2, 0.6)),
        0,
        Motion::Dynamic(Animation::Lift { height: 1.5, period: 6.0 }),
    ));
    let s = scene(objects);
    let cams = still(camera(Vec3::new(3.0, 3.0, 3.5), Vec3::new(0.0, 0.3, 0.0)), 50);
    let contact_error = |steps: &[Step]| -> Vec<f64> {
        steps
            .iter()
            .map(|st| {
                let region: Vec<usize> = (0..st.g.len())
                    .filter(|&i| {
                        let w = st.g.world(i);
                        st.g.valid[i] && w.y.abs() < 1e-3 && w.x.abs().max(w.z.abs()) < 1.6
                    })
                    .collect();
                region.iter().map(|&i| (st.out.ao[i] - st.reference[i]).abs() as f64).sum::<f64>() / region.len() as f64
            })
            .collect()
    };
    let with = contact_error(&run(&s, &cams, TssaoParams::default()));
    let without = contact_error(&run(&s, &cams, TssaoParams { neighbourhood_test: false, ..TssaoParams::default() }));
    for (i, e) in with.iter().enumerate().skip(3) {
        assert!(*e <= 0.03, "frame {i}: contact error {e}");
    }
    let worst = |v: &[f64]| v.iter().skip(3).copied().fold(0.0, f64::max);
    assert!(worst(&without) > 2.0 * worst(&with), "without {} with {}", worst(&without), worst(&with));
}

/// A rotating object (a bar spinning above the floor). Pass: error ≤ 1.5× SSAO-32 on
/// every frame from frame 3 on — invalidation keeps up with the motion.
#[test]
fn rotating_object() {
    let mut objects = corner();
    let pivot = Vec3::new(2.0, 0.6, 0.0);
    objects.push(Object::new(
        "bar",
        cuboid(pivot - Vec3::new(1.0, 0.1, 0.1), pivot + Vec3::new(1.0, 0.1, 0.1)),
        0,
        Motion::Dynamic(Animation::Spin { pivot, axis: Vec3::Y, rate: 2.0 }),
    ));
    let s = scene(objects);
    let steps = run(&s, &still(camera(Vec3::new(4.5, 2.5, 4.0), Vec3::new(1.5, 0.3, 0.0)), 40), TssaoParams::default());
    for (i, st) in steps.iter().enumerate().skip(3) {
        assert!(st.error <= 1.5 * st.ssao32, "frame {i}: {} vs SSAO-32 {}", st.error, st.ssao32);
    }
}

/// The walking figure of the cathedral. Pass: error ≤ 1.5× SSAO-32 on every frame from
/// frame 3 on.
#[test]
fn walking_figure() {
    let s = vislab::scenes::load("cathedral", vislab::scenes::Scale::Tiny, 1).unwrap();
    let centre = Vec3::new(0.0, 0.0, 34.0);
    let cam = camera(centre + Vec3::new(7.0, 2.0, 4.0), centre + Vec3::new(3.0, 0.8, 0.0));
    let steps = run(&s, &still(cam, 40), TssaoParams::default());
    for (i, st) in steps.iter().enumerate().skip(3) {
        assert!(st.error <= 1.5 * st.ssao32, "frame {i}: {} vs SSAO-32 {}", st.error, st.ssao32);
    }
}

/// An object leaves the screen edge while the camera pans. Pass: every pixel in the
/// columns that scrolled in is invalidated as off screen, and the error stays ≤ 1.5×
/// SSAO-32.
#[test]
fn object_leaving_the_screen_edge() {
    let s = scene(room());
    let cams: Vec<Camera> = (0..30)
        .map(|i| {
            let x = 0.07 * i as f32;
            camera(Vec3::new(3.6 - x, 2.0, 6.0), Vec3::new(3.6 - x, 0.5, 0.0))
        })
        .collect();
    let steps = run(&s, &cams, TssaoParams::default());
    for (i, st) in steps.iter().enumerate().skip(1) {
        // Panning left, the leftmost column is new screen content.
        for y in 0..H {
            let p = (y * W) as usize;
            if st.g.valid[p] {
                assert_eq!(st.out.invalidation[p], Invalidation::Offscreen, "frame {i} row {y}");
            }
        }
        assert!(st.error <= 1.5 * st.ssao32, "frame {i}: {} vs SSAO-32 {}", st.error, st.ssao32);
    }
}

/// Thin geometry: 3 cm poles in front of the wall while the camera slides sideways, so
/// they disocclude the wall every frame. Pass: error ≤ 1.5× SSAO-32 on every frame.
#[test]
fn thin_geometry() {
    let mut objects = corner();
    for k in 0..8 {
        let x = 0.4 + 0.35 * k as f32;
        objects.push(solid("pole", Vec3::new(x, 0.0, 0.6), Vec3::new(x + 0.03, 2.5, 0.63)));
    }
    let s = scene(objects);
    let cams: Vec<Camera> = (0..30)
        .map(|i| {
            let z = 4.0 + 0.08 * i as f32;
            camera(Vec3::new(3.0, 1.5, z), Vec3::new(0.8, 1.0, z - 4.0))
        })
        .collect();
    let steps = run(&s, &cams, TssaoParams::default());
    for (i, st) in steps.iter().enumerate() {
        assert!(st.error <= 1.5 * st.ssao32, "frame {i}: {} vs SSAO-32 {}", st.error, st.ssao32);
    }
}

/// A huge depth range: near 0.01, far 10 km, ground with ascending terraces from 3 m to
/// 7 km (nothing is disoccluded moving forward). Pass: on a still camera no pixel loses
/// its history, and moving forward by 0.5 m per frame at least 99% of the pixels that were
/// on screen keep it — eq. 5.8's relative test holds at every depth; AO stays in [0, 1].
#[test]
fn huge_depth_range() {
    let mut objects = vec![solid("ground", Vec3::new(-4000.0, -1.0, -8000.0), Vec3::new(4000.0, 0.0, 10.0))];
    for k in 1..20 {
        let z = -(k as f32).powi(3) - 2.0;
        objects.push(solid("terrace", Vec3::new(-4000.0, 0.0, -8000.0), Vec3::new(4000.0, 0.05 * k as f32, z)));
    }
    let s = scene(objects);
    let cam = |z: f32| Camera::look_at(Vec3::new(0.0, 1.7, z), Vec3::new(0.0, 1.2, z - 100.0), 1.0, 0.01, 10_000.0);
    let kept = |cams: Vec<Camera>| {
        let steps = run(&s, &cams, TssaoParams::default());
        let st = steps.last().unwrap();
        let seen = (0..st.g.len()).filter(|&i| st.g.valid[i] && st.out.invalidation[i] != Invalidation::Offscreen);
        let (seen, kept) =
            seen.fold((0, 0), |(n, k), i| (n + 1, k + (st.out.invalidation[i] == Invalidation::Valid) as u32));
        kept as f64 / seen as f64
    };
    assert_eq!(kept(vec![cam(0.0); 3]), 1.0);
    let moving = kept((0..3).map(|i| cam(-0.5 * i as f32)).collect());
    assert!(moving >= 0.99, "{moving}");
}
