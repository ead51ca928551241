//! The ambient occlusion experiment (`vislab ao`): every method over one walkthrough on the
//! rasterizer's G-buffers, against the ray-traced and the converged screen-space
//! references, with flicker, ghosting and cost per frame.

use crate::error::{Error, Result};
use crate::scenes::LoadedScene;
use crate::walkthrough::CameraPath;
use glam::{Mat4, Vec3};
use std::time::Instant;
use vislab_ao::guard::GuardBand;
use vislab_ao::metrics::{self, Ghosting};
use vislab_ao::{resolution, Blur, Estimator, GBuffer, RayTracer, Samples, Ssao, Tssao, TssaoFrame, TssaoParams};
use vislab_raster::{Camera, Channels, Rasterizer};

/// Modeled cost of one buffer read in nanoseconds, for `--timing modeled`: the median
/// cost per read of SSAO (Ritschel, 32 samples) at 1024×768 on 2 threads measured by
/// `vislab bench ao` on the development machine (see the README).
pub const MODELED_NS_PER_TAP: f64 = 3.0;

/// One AO method of the experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    Ssao(Estimator),
    Tssao,
}

impl Method {
    pub fn parse(s: &str) -> Result<Method> {
        Ok(match s {
            "ssao-crytek" => Method::Ssao(Estimator::Crytek),
            "ssao-fc" => Method::Ssao(Estimator::FoxCompton),
            "ssao-ritschel" => Method::Ssao(Estimator::Ritschel),
            "hbao" => Method::Ssao(Estimator::Hbao),
            "tssao" => Method::Tssao,
            _ => {
                return Err(Error::new(
                    format!("--methods {s}"),
                    "unknown method (expected ssao-crytek, ssao-fc, ssao-ritschel, hbao or tssao)",
                ))
            }
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Ssao(Estimator::Crytek) => "ssao-crytek",
            Method::Ssao(Estimator::FoxCompton) => "ssao-fc",
            Method::Ssao(Estimator::Ritschel) => "ssao-ritschel",
            Method::Ssao(Estimator::Hbao) => "hbao",
            Method::Tssao => "tssao",
        }
    }
}

/// Where `ms_per_frame` comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Timing {
    /// Wall-clock time of the AO passes (noisy; the default).
    Measured,
    /// Buffer reads × [`MODELED_NS_PER_TAP`]: deterministic, for byte-exact comparisons.
    Modeled,
}

/// Everything one AO experiment needs.
#[derive(Clone, Debug)]
pub struct AoSetup<'a> {
    pub scene: &'a LoadedScene,
    pub path: CameraPath,
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub methods: Vec<Method>,
    /// Depth fetches per pixel of the SSAO baselines.
    pub samples: u32,
    pub blur: Blur,
    pub tssao: TssaoParams,
    /// References (and the error metrics) on every n-th frame.
    pub reference_every: u32,
    pub raytrace_spp: u32,
    pub converged_samples: u32,
    pub half_resolution: bool,
    /// Guard band on each side as a fraction of the screen (0: none).
    pub guard_band: f32,
    pub timing: Timing,
}

impl AoSetup<'_> {
    /// Checks the parameters; errors name the option.
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &str, v: u32| {
            if v == 0 {
                Err(Error::new(format!("--{name} 0"), "must be at least 1"))
            } else {
                Ok(())
            }
        };
        positive("samples", self.samples)?;
        positive("reference-every", self.reference_every)?;
        positive("raytrace-spp", self.raytrace_spp)?;
        positive("converged-samples", self.converged_samples)?;
        positive("frames", self.frames)?;
        let at_most = |name: &str, v: u32, max: u32, why: &str| {
            if v > max {
                Err(Error::new(format!("--{name} {v}"), format!("at most {max} per pixel ({why})")))
            } else {
                Ok(())
            }
        };
        let table = vislab_ao::kernel::TABLE as u32;
        at_most("samples", self.samples, table, "the sample table's size")?;
        at_most("converged-samples", self.converged_samples, table, "the sample table's size")?;
        at_most("raytrace-spp", self.raytrace_spp, vislab_ao::raytraced::MAX_SPP, "a bound against mistyped counts")?;
        if self.methods.is_empty() {
            return Err(Error::new("--methods", "name at least one method"));
        }
        if !(0.0..=0.5).contains(&self.guard_band) {
            return Err(Error::new(format!("--guard-band {}", self.guard_band), "must be in [0, 0.5]"));
        }
        self.tssao.validate().map_err(|e| Error::new("TSSAO parameters", e))
    }

    /// The estimator each method's converged reference uses.
    pub fn estimator_of(&self, m: Method) -> Estimator {
        match m {
            Method::Ssao(e) => e,
            Method::Tssao => self.tssao.estimator,
        }
    }
}

/// One method's figures for one frame (errors only on reference frames).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AoRow {
    pub frame: u32,
    pub ms: f64,
    pub taps: u64,
    /// Mean change against the previous frame on static pixels (none on frame 0).
    pub flicker: Option<f64>,
    pub rmse_vs_raytraced: Option<f64>,
    pub rmse_vs_converged: Option<f64>,
    pub ssim_vs_raytraced: Option<f64>,
    pub ssim_vs_converged: Option<f64>,
}

/// What a run keeps for the pictures: the images of the chosen frames.
#[derive(Clone, Debug, Default)]
pub struct Pictures {
    /// (frame, name, AO image) for methods and references.
    pub ao: Vec<(u32, String, Vec<f32>)>,
    /// (frame, TSSAO output) for the invalidation and convergence maps.
    pub tssao: Vec<(u32, TssaoFrame)>,
    /// (frame, shaded colour with TSSAO's AO).
    pub shaded: Vec<(u32, Vec<[u8; 3]>)>,
}

/// The results of a run.
#[derive(Clone, Debug)]
pub struct AoResults {
    pub rows: Vec<Vec<AoRow>>,
    pub ghosting: Vec<Ghosting>,
    pub pictures: Pictures,
    /// Speed against accuracy: SSAO configurations on the reference frames.
    pub sweep: Vec<SweepPoint>,
    /// How much the converged estimate of the same static surface points changes from one
    /// reference frame to the next: (frame, RMSE) — the view dependence of screen-space AO
    /// that TSSAO's history averages over.
    pub view_change: Vec<(u32, f64)>,
}

/// One point of the speed-accuracy sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    pub label: String,
    /// SSAO samples (0 for TSSAO points).
    pub samples: u32,
    pub blur: Blur,
    /// TSSAO's n_max (TSSAO points only).
    pub n_max: Option<u32>,
    pub ms: f64,
    pub rmse_vs_raytraced: f64,
    pub rmse_vs_converged: f64,
}

/// Sample counts and blurs of the speed-accuracy chart.
pub const SWEEP_SAMPLES: [u32; 5] = [8, 16, 32, 64, 128];
/// TSSAO's n_max values of the sweep: noise (small) against history drift (large).
pub const SWEEP_N_MAX: [u32; 5] = [50, 150, 500, 1000, 1500];

/// A method's per-frame state.
enum Runner {
    Ssao(Ssao),
    Tssao(Box<Tssao>),
}

/// The G-buffer of one frame: the one the methods see (enlarged by the guard band) and
/// the displayed part.
pub struct FrameBuffers {
    pub outer: GBuffer,
    pub inner: GBuffer,
    pub colour_frame: vislab_raster::Frame,
}

/// Renders the G-buffers of `frame` (with the guard band, if any).
pub fn render_frame(
    r: &mut Rasterizer,
    s: &LoadedScene,
    camera: &Camera,
    frame: u32,
    band: &GuardBand,
) -> Result<FrameBuffers> {
    let aspect = band.width as f32 / band.height as f32;
    let projection = camera.projection(aspect);
    let outer_projection = band.projection(projection);
    r.begin_frame(camera.view(), outer_projection);
    let calls: Vec<_> = s
        .scene
        .objects
        .iter()
        .enumerate()
        .map(|(id, o)| vislab_raster::DrawCall {
            mesh: &o.mesh,
            model: o.transform(frame),
            previous: o.is_dynamic().then(|| o.previous_transform(frame)),
            object: id as u32,
            material: o.material,
        })
        .collect();
    r.draw_many(&calls, true);
    let f = r.frame();
    let outer = GBuffer::new(&f, camera.view(), outer_projection).map_err(|e| Error::new("G-buffer", e))?;
    let inner = band.crop_gbuffer(&outer, projection);
    let colour_frame = crop_frame(&f, band);
    Ok(FrameBuffers { outer, inner, colour_frame })
}

/// The displayed part of an enlarged frame (for the shaded pictures).
fn crop_frame(f: &vislab_raster::Frame, band: &GuardBand) -> vislab_raster::Frame {
    vislab_raster::Frame {
        width: band.width,
        height: band.height,
        depth: band.crop(&f.depth),
        ids: band.crop(&f.ids),
        linear_depth: band.crop(&f.linear_depth),
        normal: band.crop(&f.normal),
        material: band.crop(&f.material),
        motion: band.crop(&f.motion),
    }
}

/// The scene's triangles in world space at `frame` (dynamic objects moved), for rays.
pub fn world_triangles(s: &LoadedScene, frame: u32) -> Vec<[Vec3; 3]> {
    let mut out = Vec::with_capacity(s.scene.triangle_count());
    for o in &s.scene.objects {
        let m: Mat4 = o.transform(frame);
        let p: Vec<Vec3> = o.mesh.positions.iter().map(|&v| m.transform_point3(v)).collect();
        out.extend(o.mesh.triangles.iter().filter_map(|t| {
            let [a, b, c] = t.map(|i| p.get(i as usize).copied());
            Some([a?, b?, c?])
        }));
    }
    out
}

/// Runs a method on `g` (at half resolution if asked), timing only the AO passes (not
/// the copy of the G-buffer TSSAO keeps as history); returns the AO of `g`, the buffer
/// reads, the wall-clock ms and, for a `picture` frame, TSSAO's frame at the size of `g`.
fn run_method(
    runner: &mut Runner,
    g: &GBuffer,
    (half, picture): (bool, bool),
    samples: &Samples,
    sigma: f32,
) -> (Vec<f32>, u64, f64, Option<TssaoFrame>) {
    let low = half.then(|| resolution::half(g));
    let src = low.as_ref().unwrap_or(g);
    let (ao, taps, start, t) = match runner {
        Runner::Ssao(s) => {
            let start = Instant::now();
            let img = s.run(src, samples);
            (img.ao, img.taps, start, None)
        }
        Runner::Tssao(t) => {
            let input = src.clone();
            let start = Instant::now();
            let f = t.step(input);
            (f.ao.clone(), f.taps, start, Some(f))
        }
    };
    let (ao, taps) = match &low {
        Some(low) => (resolution::upsample(&ao, low, g, sigma), taps + 4 * g.len() as u64),
        None => (ao, taps),
    };
    let ms = start.elapsed().as_secs_f64() * 1e3;
    // The pictures show TSSAO's maps at the displayed resolution.
    let t = t.filter(|_| picture).map(|f| match &low {
        Some(low) => TssaoFrame {
            ao: ao.clone(),
            convergence: resolution::nearest(&f.convergence, low, g),
            age: resolution::nearest(&f.age, low, g),
            invalidation: resolution::nearest(&f.invalidation, low, g),
            taps: f.taps,
        },
        None => f,
    });
    (ao, taps, ms, t)
}

/// Frames whose pictures are kept: about a half and three quarters into the walk,
/// rounded to reference frames.
pub fn picture_frames(frames: u32, every: u32) -> Vec<u32> {
    let mut v: Vec<u32> = [frames / 2, frames * 3 / 4].iter().map(|&f| (f / every * every).min(frames - 1)).collect();
    v.dedup();
    v
}

/// Runs the experiment; `progress` is told each finished frame.
pub fn run(setup: &AoSetup<'_>, progress: &dyn Fn(u32)) -> Result<AoResults> {
    setup.validate()?;
    let band = GuardBand::new(setup.width, setup.height, setup.guard_band);
    let (ow, oh) = band.outer();
    let mut r = Rasterizer::new(ow, oh, Channels { ids: true, gbuffer: true });
    let samples = Samples::default();
    let kernel = setup.tssao.kernel;
    let sigma = setup.tssao.filter_sigma * kernel.radius;
    let mut runners: Vec<Runner> = setup
        .methods
        .iter()
        .map(|m| match m {
            Method::Ssao(e) => {
                Runner::Ssao(Ssao { estimator: *e, kernel, samples: setup.samples, blur: setup.blur, first: 0 })
            }
            Method::Tssao => Runner::Tssao(Box::new(Tssao::new(setup.tssao))),
        })
        .collect();
    let mut rows = vec![Vec::new(); runners.len()];
    let mut ghosting = vec![Ghosting::default(); runners.len()];
    let mut previous: Option<(GBuffer, Vec<Vec<f32>>, Vec<u32>)> = None;
    let mut pictures = Pictures::default();
    let keep = picture_frames(setup.frames, setup.reference_every);
    let mut sweep_acc = sweep_configs(setup);
    let mut reference_frames = 0u32;
    let mut view_change = vec![];
    let mut last_reference: Option<(GBuffer, Vec<f32>)> = None;
    for frame in 0..setup.frames {
        let camera = setup.path.camera(frame);
        let fb = render_frame(&mut r, setup.scene, &camera, frame, &band)?;
        let age = metrics::disocclusion_age(previous.as_ref().map(|(g, _, a)| (g, a.as_slice())), &fb.inner);
        let reference = frame % setup.reference_every == 0;
        // References: ray traced, and each needed estimator converged.
        let refs = if reference {
            reference_frames += 1;
            let rt = RayTracer::new(&world_triangles(setup.scene, frame));
            let traced = rt.ambient_occlusion(&fb.inner, &kernel, setup.raytrace_spp);
            let mut converged: Vec<(Estimator, Vec<f32>)> = vec![];
            for m in &setup.methods {
                let e = setup.estimator_of(*m);
                if converged.iter().all(|(x, _)| *x != e) {
                    let full = Ssao {
                        estimator: e,
                        kernel,
                        samples: setup.converged_samples,
                        blur: Blur::None,
                        first: vislab_ao::ssao::REFERENCE_FIRST,
                    };
                    converged.push((e, band.crop(&full.run(&fb.outer, &samples).ao)));
                }
            }
            Some((traced, converged))
        } else {
            None
        };
        let mut images = Vec::with_capacity(runners.len());
        for (i, runner) in runners.iter_mut().enumerate() {
            let picture = keep.contains(&frame);
            let (ao, taps, wall, tframe) =
                run_method(runner, &fb.outer, (setup.half_resolution, picture), &samples, sigma);
            let ao = band.crop(&ao);
            let ms = match setup.timing {
                Timing::Measured => wall,
                Timing::Modeled => taps as f64 * MODELED_NS_PER_TAP * 1e-6,
            };
            let mut row = AoRow { frame, ms, taps, ..AoRow::default() };
            if let Some((pg, pao, _)) = &previous {
                row.flicker = Some(metrics::flicker(pg, &pao[i], &fb.inner, &ao));
            }
            if let Some((traced, converged)) = &refs {
                let e = setup.estimator_of(setup.methods[i]);
                let conv = &converged.iter().find(|(x, _)| *x == e).expect("reference per estimator").1;
                row.rmse_vs_raytraced = Some(metrics::rmse(&ao, traced, &fb.inner));
                row.rmse_vs_converged = Some(metrics::rmse(&ao, conv, &fb.inner));
                row.ssim_vs_raytraced = Some(metrics::ssim(&ao, traced, setup.width, setup.height));
                row.ssim_vs_converged = Some(metrics::ssim(&ao, conv, setup.width, setup.height));
                ghosting[i].add(&ao, conv, &age, frame, &fb.inner);
            }
            if picture {
                pictures.ao.push((frame, setup.methods[i].name().to_string(), ao.clone()));
                if let Some(t) = tframe {
                    let crop = |v: &[f32]| band.crop(v);
                    let t = TssaoFrame {
                        ao: crop(&t.ao),
                        convergence: crop(&t.convergence),
                        age: band.crop(&t.age),
                        invalidation: band.crop(&t.invalidation),
                        taps: t.taps,
                    };
                    let shaded = vislab_raster::images::shade(&fb.colour_frame, &setup.scene.scene.materials, &t.ao);
                    pictures.shaded.push((frame, shaded));
                    pictures.tssao.push((frame, t));
                }
            }
            rows[i].push(row);
            images.push(ao);
        }
        let tssao_refs = refs.as_ref().and_then(|(traced, converged)| {
            let e = setup.tssao.estimator;
            converged.iter().find(|(x, _)| *x == e).map(|(_, c)| (traced.as_slice(), c.as_slice()))
        });
        if refs.is_none() || tssao_refs.is_some() {
            sweep_frame(setup, &fb, &band, &samples, tssao_refs, &mut sweep_acc);
        }
        if let Some((_, converged)) = &refs {
            let e = setup.tssao.estimator;
            if let Some((_, now)) = converged.iter().find(|(x, _)| *x == e) {
                if let Some((g, then)) = &last_reference {
                    view_change.push((frame, metrics::static_change(g, then, &fb.inner, now)));
                }
                last_reference = Some((fb.inner.clone(), now.clone()));
            }
        }
        if let Some((traced, converged)) = &refs {
            if keep.contains(&frame) {
                pictures.ao.push((frame, "raytraced".into(), traced.clone()));
                for (e, c) in converged {
                    pictures.ao.push((frame, format!("converged-{}", e.name()), c.clone()));
                }
            }
        }
        previous = Some((fb.inner, images, age));
        progress(frame);
    }
    let n = reference_frames.max(1) as f64;
    let sweep = sweep_acc
        .into_iter()
        .map(|a| SweepPoint {
            label: a.label,
            samples: a.samples,
            blur: a.blur,
            n_max: match &a.runner {
                Runner::Tssao(t) => Some(t.params.n_max),
                Runner::Ssao(_) => None,
            },
            ms: median(a.ms),
            rmse_vs_raytraced: a.rmse_vs_raytraced / n,
            rmse_vs_converged: a.rmse_vs_converged / n,
        })
        .collect();
    Ok(AoResults { rows, ghosting, pictures, sweep, view_change })
}

/// The configurations of the speed-accuracy chart: SSAO with TSSAO's estimator over
/// sample counts and blurs, its 256-sample point for the convergence claim, and TSSAO
/// over n_max.
fn sweep_configs(setup: &AoSetup<'_>) -> Vec<SweepAcc> {
    let e = setup.tssao.estimator;
    let acc = |label: String, samples: u32, blur: Blur, runner: Runner| SweepAcc {
        label,
        samples,
        blur,
        runner,
        ms: vec![],
        rmse_vs_raytraced: 0.0,
        rmse_vs_converged: 0.0,
    };
    let ssao = |samples: u32, blur: Blur| {
        let runner = Runner::Ssao(Ssao { estimator: e, kernel: setup.tssao.kernel, samples, blur, first: 0 });
        acc(format!("ssao-{} {samples} {}", e.name(), blur.name()), samples, blur, runner)
    };
    let mut v: Vec<SweepAcc> =
        [Blur::Weak, Blur::Strong].into_iter().flat_map(|b| SWEEP_SAMPLES.map(|s| ssao(s, b))).collect();
    v.push(ssao(256, Blur::None));
    for n_max in SWEEP_N_MAX {
        let t = Tssao::new(TssaoParams { n_max, ..setup.tssao });
        v.push(acc(format!("tssao n_max {n_max}"), 0, Blur::None, Runner::Tssao(Box::new(t))));
    }
    v
}

/// A sweep configuration and its sums over reference frames.
struct SweepAcc {
    label: String,
    samples: u32,
    blur: Blur,
    runner: Runner,
    ms: Vec<f64>,
    rmse_vs_raytraced: f64,
    rmse_vs_converged: f64,
}

/// Runs every sweep configuration that needs this frame (TSSAO every frame, SSAO on
/// reference frames) and adds its errors on reference frames.
fn sweep_frame(
    setup: &AoSetup<'_>,
    fb: &FrameBuffers,
    band: &GuardBand,
    samples: &Samples,
    refs: Option<(&[f32], &[f32])>,
    acc: &mut [SweepAcc],
) {
    for a in acc.iter_mut() {
        if refs.is_none() && matches!(a.runner, Runner::Ssao(_)) {
            continue;
        }
        let (ao, taps, wall, _) = run_method(&mut a.runner, &fb.outer, (false, false), samples, 1.0);
        if let Some((traced, conv)) = refs {
            a.ms.push(match setup.timing {
                Timing::Measured => wall,
                Timing::Modeled => taps as f64 * MODELED_NS_PER_TAP * 1e-6,
            });
            let ao = band.crop(&ao);
            a.rmse_vs_raytraced += metrics::rmse(&ao, traced, &fb.inner);
            a.rmse_vs_converged += metrics::rmse(&ao, conv, &fb.inner);
        }
    }
}

/// Median of a list (0 when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}
