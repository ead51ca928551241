//! Ambient occlusion: the ray-traced reference against an independent quadrature, the
//! screen-space estimators against the reference, determinism, and TSSAO's convergence
//! and invalidation on still, cut and moving views.

mod ao_common;

use ao_common::*;
use glam::{Mat4, Vec3};
use std::f64::consts::PI;
use vislab_ao::metrics::rmse;
use vislab_ao::{Estimator, GBuffer, Invalidation, Kernel, RayTracer, Tssao, TssaoParams};

/// AO at height ~0 on a floor at distance `h` from an infinite wall, by midpoint
/// quadrature of eq. 5.1 with the linear falloff (independent of the sampler).
fn wall_ao(h: f64, radius: f64) -> f64 {
    let (nt, np) = (400, 800);
    let mut occ = 0.0;
    for i in 0..nt {
        let th = (i as f64 + 0.5) / nt as f64 * PI / 2.0;
        for j in 0..np {
            let ph = (j as f64 + 0.5) / np as f64 * 2.0 * PI;
            let wx = libm::sin(th) * libm::cos(ph);
            if wx < 0.0 {
                let t = h / -wx;
                if t < radius {
                    occ += (1.0 - t / radius) * libm::cos(th) * libm::sin(th);
                }
            }
        }
    }
    1.0 - occ * (PI / 2.0 / nt as f64) * (2.0 * PI / np as f64) / PI
}

/// A 1-pixel-high G-buffer of floor points at distances `hs` from the wall x = 0.
fn floor_points(hs: &[f32]) -> GBuffer {
    let mut g = GBuffer::background(hs.len() as u32, 1, Mat4::IDENTITY, Mat4::IDENTITY);
    g.position = hs.iter().map(|&h| Vec3::new(h, 0.0, -5.0)).collect();
    g.normal = vec![Vec3::Y; hs.len()];
    g.valid = vec![true; hs.len()];
    g.depth = vec![1e-3; hs.len()];
    g.inv_depth = vec![1e3; hs.len()];
    g
}

#[test]
fn ray_traced_reference_matches_the_quadrature_next_to_a_wall() {
    let tris = |m: vislab_raster::Mesh| -> Vec<[Vec3; 3]> {
        m.triangles.iter().map(|t| t.map(|i| m.positions[i as usize])).collect()
    };
    let mut all = tris(vislab::scenes::shapes::cuboid(Vec3::new(-1.0, -0.2, -50.0), Vec3::new(50.0, 0.0, 50.0)));
    all.extend(tris(vislab::scenes::shapes::cuboid(Vec3::new(-1.0, 0.0, -50.0), Vec3::new(0.0, 50.0, 50.0))));
    let rt = RayTracer::new(&all);
    let hs = [0.05, 0.2, 0.45, 0.8, 1.5];
    let ao = rt.ambient_occlusion(&floor_points(&hs), &Kernel::default(), 1024);
    for (h, got) in hs.iter().zip(&ao) {
        let want = wall_ao(*h as f64, 1.0);
        assert!((*got as f64 - want).abs() < 0.01, "h {h}: ray traced {got}, quadrature {want}");
    }
    assert_eq!(ao[4], 1.0, "beyond the radius nothing occludes");
}

#[test]
fn screen_space_estimators_see_the_corner() {
    let s = scene(corner());
    let cam = camera(Vec3::new(4.0, 2.5, 5.0), Vec3::new(0.5, 0.0, 0.0));
    let g = gbuffer(&s, &cam, 0, 160, 120);
    let rt =
        RayTracer::new(&vislab::ao_experiment::world_triangles(&s, 0)).ambient_occlusion(&g, &Kernel::default(), 256);
    // Ritschel's estimator has the reference's expectation for thick occluders.
    let ritschel = converged(&g, Estimator::Ritschel);
    let e = rmse(&ritschel, &rt, &g);
    assert!(e < 0.05, "Ritschel vs ray traced RMSE {e}");
    // Every estimator: darker next to the wall than in the open floor (Fox & Compton's
    // cosine weighting darkens least).
    let floor_at = |x: f32, z: f32| {
        let (px, py) = g.project(g.view.transform_point3(Vec3::new(x, 0.0, z)));
        g.pixel_clamped(px, py)
    };
    let (near, open) = (floor_at(0.1, 0.0), floor_at(2.0, 1.0));
    for est in Estimator::ALL {
        let ao = converged(&g, est);
        assert!(in_unit_range(&ao), "{est:?}");
        assert!(ao[near] < ao[open] - 0.05, "{est:?}: near {} open {}", ao[near], ao[open]);
    }
    // Crytek's sphere is half inside flat surfaces: the open floor is grey.
    let crytek = converged(&g, Estimator::Crytek);
    assert!((crytek[open] - 0.5).abs() < 0.1, "{}", crytek[open]);
    assert!(ritschel[open] > 0.95 && rt[open] > 0.99);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let s = scene(corner());
    let cam = camera(Vec3::new(4.0, 2.5, 5.0), Vec3::new(0.5, 0.0, 0.0));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let g = gbuffer(&s, &cam, 0, 96, 72);
            let mut t = Tssao::new(TssaoParams::default());
            let a = t.step(g.clone()).ao;
            let b = t.step(g.clone()).ao;
            let rt = RayTracer::new(&vislab::ao_experiment::world_triangles(&s, 0)).ambient_occlusion(
                &g,
                &Kernel::default(),
                64,
            );
            let blurred = vislab_ao::Ssao {
                estimator: Estimator::Hbao,
                kernel: Kernel::default(),
                samples: 16,
                blur: vislab_ao::Blur::Strong,
                first: 0,
            }
            .run(&g, &vislab_ao::Samples::default());
            (a, b, rt, blurred)
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn tssao_converges_on_a_still_view_below_ssao_with_256_samples() {
    let s = scene(corner());
    let cam = camera(Vec3::new(4.0, 2.5, 5.0), Vec3::new(0.5, 0.0, 0.0));
    let g = gbuffer(&s, &cam, 0, 128, 96);
    let reference = converged(&g, Estimator::Ritschel);
    let mut t = Tssao::new(TssaoParams::default());
    let mut errors = vec![];
    for _ in 0..80 {
        let f = t.step(g.clone());
        assert!(in_unit_range(&f.ao));
        errors.push(rmse(&f.ao, &reference, &g));
    }
    let ssao256 = rmse(&ssao(&g, Estimator::Ritschel, 256), &reference, &g);
    let ssao32 = rmse(&ssao(&g, Estimator::Ritschel, 32), &reference, &g);
    let last = *errors.last().unwrap();
    assert!(last <= ssao256, "TSSAO after 80 frames {last} vs SSAO-256 {ssao256}");
    // Frame 0 has 32 samples and the full 9×9 filter, whose blur costs a little here.
    assert!(errors[0] < ssao32 * 1.5, "first frame {} vs SSAO-32 {ssao32}", errors[0]);
    assert!(errors[5] < ssao32, "after 5 frames {} vs SSAO-32 {ssao32}", errors[5]);
    assert!(errors[40] < errors[5]);
}

#[test]
fn a_camera_cut_invalidates_and_a_still_camera_keeps_everything() {
    let s = scene(corner());
    let a = camera(Vec3::new(4.0, 2.5, 5.0), Vec3::new(0.5, 0.0, 0.0));
    let b = camera(Vec3::new(-6.0, 8.0, -7.0), Vec3::new(3.0, 0.0, 4.0));
    let mut t = Tssao::new(TssaoParams::default());
    let ga = gbuffer(&s, &a, 0, 96, 72);
    let covered = ga.valid.iter().filter(|&&v| v).count();
    t.step(ga.clone());
    let still = t.step(ga.clone());
    let valid = |f: &vislab_ao::TssaoFrame, g: &GBuffer| {
        (0..g.len()).filter(|&i| g.valid[i] && f.invalidation[i] == Invalidation::Valid).count()
    };
    assert_eq!(valid(&still, &ga), covered, "a still camera on a static scene invalidates nothing");
    let gb = gbuffer(&s, &b, 0, 96, 72);
    let cut = t.step(gb.clone());
    let kept = valid(&cut, &gb) as f64 / gb.valid.iter().filter(|&&v| v).count() as f64;
    assert!(kept < 0.05, "after a cut {:.1}% of pixels kept their history", 100.0 * kept);
    assert!(in_unit_range(&cut.ao));
}

#[test]
fn reprojection_maps_static_points_to_where_they_were() {
    let s = scene(corner());
    let (a, b) = (
        camera(Vec3::new(4.0, 2.5, 5.0), Vec3::new(0.5, 0.0, 0.0)),
        camera(Vec3::new(3.7, 2.4, 5.3), Vec3::new(0.4, 0.1, 0.2)),
    );
    let (old, new) = (gbuffer(&s, &a, 0, 160, 120), gbuffer(&s, &b, 0, 160, 120));
    let m = vislab_ao::reproject::view_to_previous(&old, &new);
    let footprint = 2.0 * libm::tanf(30f32.to_radians()) / 120.0;
    let (mut near, mut total) = (0, 0);
    for p in (0..new.len()).filter(|&p| new.valid[p]) {
        let Some((x, y, d)) = vislab_ao::reproject::locate(&old, &new, &m, p) else { continue };
        let q = old.pixel_clamped(x, y);
        if !old.valid[q] {
            continue;
        }
        total += 1;
        // The reprojected depth is the point's depth in the old view ...
        let expect = -old.view.transform_point3(new.world(p)).z;
        assert!((d - expect).abs() < 1e-3 * expect, "{d} vs {expect}");
        // ... and the old pixel there shows the same point, within a pixel.
        if (new.world(p) - old.world(q)).length() < 1.5 * footprint * d {
            near += 1;
        }
    }
    assert!(near as f64 > 0.98 * total as f64, "{near} of {total}");
}
