//! `vislab bench ao`: the timings of thesis table 5.2 on the CPU — deferred shading (the
//! G-buffer render) alone, SSAO with 32 samples, and TSSAO once converged (still camera,
//! frozen scene) and along the walkthrough — at 1024×768,
//! 800×600 and 800×600 with half-resolution AO, on the cathedral at default scale. Wall
//! clock, median of several frames (a benchmark, never a test); converged TSSAO frames
//! alternate with SSAO frames, and their ratio is the median of the pairs' ratios.

use crate::ao_experiment::{median, render_frame};
use crate::scenes::{self, Scale};
use serde_json::{json, Value};
use std::time::Instant;
use vislab_ao::guard::GuardBand;
use vislab_ao::{resolution, Blur, Estimator, GBuffer, Kernel, Samples, Ssao, Tssao, TssaoParams};
use vislab_raster::{Channels, Rasterizer};

/// Frames timed per figure.
const RUNS: usize = 7;
/// Frames TSSAO runs on a still camera before it is timed as converged.
const WARM_UP: u32 = 60;

/// Runs the table 5.2 workloads on the current thread pool.
pub fn ao(k2: u32) -> crate::Result<Value> {
    let s = scenes::load("cathedral", Scale::Default, 1)?;
    let walk = s.path("cathedral/orbit")?;
    let frame = 120;
    let camera = walk.camera(frame);
    let samples = Samples::default();
    let mut rows = vec![];
    for (w, h, half) in [(1024u32, 768u32, false), (800, 600, false), (800, 600, true)] {
        let band = GuardBand::new(w, h, 0.0);
        let mut r = Rasterizer::new(w, h, Channels { ids: true, gbuffer: true });
        let mut deferred = vec![];
        let mut g = None;
        for _ in 0..RUNS {
            let t = Instant::now();
            g = Some(render_frame(&mut r, &s, &camera, frame, &band)?.outer);
            deferred.push(ms(t));
        }
        let g = g.expect("RUNS > 0");
        let low = half.then(|| resolution::half(&g));
        let src: &GBuffer = low.as_ref().unwrap_or(&g);
        let ssao =
            Ssao { estimator: Estimator::Ritschel, kernel: Kernel::default(), samples: 32, blur: Blur::Weak, first: 0 };
        let unblurred = Ssao { blur: Blur::None, ..ssao };
        let noblur_ms = median((0..RUNS).map(|_| timed(|| drop(unblurred.run(src, &samples)))).collect());
        let params = TssaoParams { k2, ..TssaoParams::default() };
        // Converged: a still camera on the scene frozen at this frame (no motion).
        let mut still = src.clone();
        still.motion.iter_mut().for_each(|m| *m = glam::Vec3::ZERO);
        still.moving.iter_mut().for_each(|m| *m = false);
        let up = low.as_ref().map(|l| (l, &g));
        let c = converged(params, &still, up, |input| {
            let img = ssao.run(input, &samples);
            if let Some((low, full)) = up {
                std::hint::black_box(resolution::upsample(&img.ao, low, full, 0.25));
            }
            img.taps
        });
        // The walkthrough: frames after a warm-up, with camera motion and animation.
        let (walk_ms, walk_taps) = walkthrough_tssao(params, &s, &walk, &mut r, &band, half)?;
        let pixels = src.valid.iter().filter(|&&v| v).count().max(1) as f64;
        // The ratio of each TSSAO frame to the SSAO frame beside it.
        let ratio = median(c.tssao_ms.iter().zip(&c.ssao_ms).map(|(t, s)| t / s).collect());
        let (ssao_median, tssao_ms) = (median(c.ssao_ms), median(c.tssao_ms));
        let (taps, tssao_taps) = (c.ssao_taps, c.tssao_taps);
        rows.push(json!({
            "resolution": format!("{w}x{h}{}", if half { " halfres" } else { "" }),
            "deferred_ms": median(deferred),
            "ssao32_ms": ssao_median,
            "ssao32_no_blur_ms": noblur_ms,
            "tssao_converged_ms": tssao_ms,
            "tssao_converged_over_ssao32": ratio,
            "tssao_walkthrough_ms": walk_ms,
            "ssao32_reads_per_pixel": taps as f64 / pixels,
            "tssao_converged_reads_per_pixel": tssao_taps as f64 / pixels,
            "tssao_walkthrough_reads_per_pixel": walk_taps as f64 / pixels,
            "ssao32_ns_per_read": ssao_median * 1e6 / taps.max(1) as f64,
        }));
    }
    Ok(json!({
        "machine": crate::bench::machine(),
        "scene": "cathedral",
        "frame": frame,
        "threads": rayon::current_num_threads(),
        "tssao_k2": k2,
        "rows": rows,
    }))
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn timed(f: impl FnOnce()) -> f64 {
    let t = Instant::now();
    f();
    ms(t)
}

/// Median ms and buffer reads of TSSAO over walkthrough frames after `WARM_UP` frames.
fn walkthrough_tssao(
    params: TssaoParams,
    s: &crate::scenes::LoadedScene,
    walk: &crate::walkthrough::CameraPath,
    r: &mut Rasterizer,
    band: &GuardBand,
    half: bool,
) -> crate::Result<(f64, u64)> {
    let mut tssao = Tssao::new(params);
    let (mut times, mut taps) = (vec![], 0);
    for frame in 0..WARM_UP + RUNS as u32 {
        let g = render_frame(r, s, &walk.camera(frame), frame, band)?.outer;
        let low = half.then(|| resolution::half(&g));
        let src = low.clone().unwrap_or_else(|| g.clone());
        let t = Instant::now();
        let f = tssao.step(src);
        if let Some(low) = &low {
            std::hint::black_box(resolution::upsample(&f.ao, low, &g, 0.25));
        }
        if frame >= WARM_UP {
            times.push(ms(t));
            taps = f.taps;
        }
    }
    Ok((median(times), taps))
}

/// Frame times (ms) and buffer reads of SSAO and of converged TSSAO.
struct Converged {
    ssao_ms: Vec<f64>,
    tssao_ms: Vec<f64>,
    ssao_taps: u64,
    tssao_taps: u64,
}

/// TSSAO frames after it converged on a still camera (upsampled to `up.1` when running
/// at half resolution), each next to a frame of `ssao` (which returns its reads), so
/// both see the same state of this shared machine and their ratio is stable.
fn converged(
    params: TssaoParams,
    src: &GBuffer,
    up: Option<(&GBuffer, &GBuffer)>,
    ssao: impl Fn(&GBuffer) -> u64,
) -> Converged {
    let mut tssao = Tssao::new(params);
    for _ in 0..WARM_UP {
        tssao.step(src.clone());
    }
    let mut c = Converged { ssao_ms: vec![], tssao_ms: vec![], ssao_taps: 0, tssao_taps: 0 };
    for _ in 0..RUNS {
        let t = Instant::now();
        c.ssao_taps = ssao(src);
        c.ssao_ms.push(ms(t));
        let input = src.clone();
        let t = Instant::now();
        let f = tssao.step(input);
        if let Some((low, full)) = up {
            std::hint::black_box(resolution::upsample(&f.ao, low, full, 0.25));
        }
        c.tssao_ms.push(ms(t));
        c.tssao_taps = f.taps;
    }
    c
}
