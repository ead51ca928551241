//! `vislab ao`: its options (TSSAO's parameters with table 5.1 as defaults) and the run.

use crate::ao_experiment::{AoSetup, Method, Timing};
use crate::cli::{OutArgs, SceneArgs};
use crate::error::{Error, Result};
use clap::Args;
use vislab_ao::{Blur, Estimator, Kernel, TssaoParams};

/// Options of `vislab ao`.
#[derive(Args, Debug, Clone)]
pub struct AoArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Walkthrough name (see `vislab paths`) or a path file.
    #[arg(long)]
    pub path: String,
    /// Comma-separated: ssao-crytek, ssao-fc, ssao-ritschel, hbao, tssao.
    #[arg(long, default_value = "ssao-crytek,ssao-fc,ssao-ritschel,hbao,tssao", value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Width in pixels of the G-buffers and AO images.
    #[arg(long, default_value_t = 320)]
    pub width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 240)]
    pub height: u32,
    /// Run only the first N frames of the walkthrough.
    #[arg(long)]
    pub frames: Option<u32>,
    /// Depth fetches per pixel of the SSAO baselines.
    #[arg(long, default_value_t = 32)]
    pub samples: u32,
    /// Blur of the SSAO baselines: none, weak or strong.
    #[arg(long, default_value = "weak")]
    pub blur: String,
    /// AO radius in world units (metres in the procedural scenes).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub radius: f32,
    /// Compute the references and errors on every n-th frame.
    #[arg(long, default_value_t = 4)]
    pub reference_every: u32,
    /// Rays per pixel of the ray-traced reference.
    #[arg(long, default_value_t = 512)]
    pub raytrace_spp: u32,
    /// Samples per pixel of the converged screen-space reference.
    #[arg(long, default_value_t = 1024)]
    pub converged_samples: u32,
    /// Compute AO at half resolution and upsample (thesis table 5.2).
    #[arg(long)]
    pub half_resolution: bool,
    /// Guard band on each side, as a fraction of the screen (thesis: 0.05–0.1).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub guard_band: f32,
    /// ms_per_frame from the wall clock (measured) or from buffer reads (modeled,
    /// deterministic).
    #[arg(long, default_value = "measured")]
    pub timing: String,
    #[command(flatten)]
    pub tssao: TssaoArgs,
    #[command(flatten)]
    pub output: OutArgs,
}

/// TSSAO's parameters (defaults: table 5.1).
#[derive(Args, Debug, Clone)]
pub struct TssaoArgs {
    /// Estimator TSSAO refines: crytek, fc, ritschel or hbao.
    #[arg(long, default_value = "ritschel")]
    pub estimator: String,
    /// Samples per frame while conv < c_spatial.
    #[arg(long, default_value_t = 32)]
    pub k1: u32,
    /// Samples per frame once converged (table 5.1: 8–16).
    #[arg(long, default_value_t = 8)]
    pub k2: u32,
    /// Clamp of the sample count (table 5.1: 500–1500).
    #[arg(long, default_value_t = 1000)]
    pub n_max: u32,
    /// Convergence at which the spatial filter has shrunk to nothing (eq. 5.11).
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    pub c_adaptive: f32,
    /// Convergence from which a pixel takes k₂ samples instead of k₁ (5.2.5.2).
    #[arg(long, default_value_t = 0.3, allow_negative_numbers = true)]
    pub c_spatial: f32,
    /// Convergence from which the sampling pattern is no longer rotated per pixel (5.2.6).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub c_rot: f32,
    /// Spatial filter support in pixels (9 → 9×9).
    #[arg(long, default_value_t = 9)]
    pub filter_width: u32,
    /// ε of the relative depth test (eq. 5.8).
    #[arg(long, default_value_t = 0.02, allow_negative_numbers = true)]
    pub depth_epsilon: f32,
    /// ε of the neighbourhood test (eq. 5.9) as a fraction of the radius.
    #[arg(long, default_value_t = 0.02, allow_negative_numbers = true)]
    pub neighbourhood_epsilon: f32,
    /// n_max for one frame after a neighbourhood change (0: full invalidation).
    #[arg(long, default_value_t = 48)]
    pub smooth_invalidation: u32,
    /// Skip the neighbourhood test (fig. 5.5 left).
    #[arg(long)]
    pub no_neighbourhood_test: bool,
}

impl TssaoArgs {
    pub fn params(&self, radius: f32) -> Result<TssaoParams> {
        let estimator = Estimator::parse(&self.estimator).ok_or_else(|| {
            Error::new(
                format!("--estimator {}", self.estimator),
                "unknown estimator (expected crytek, fc, ritschel or hbao)",
            )
        })?;
        let p = TssaoParams {
            estimator,
            kernel: Kernel { radius, ..Kernel::default() },
            k1: self.k1,
            k2: self.k2,
            n_max: self.n_max,
            c_adaptive: self.c_adaptive,
            c_spatial: self.c_spatial,
            c_rot: self.c_rot,
            filter_width: self.filter_width,
            depth_epsilon: self.depth_epsilon,
            neighbourhood_epsilon: self.neighbourhood_epsilon,
            neighbourhood_test: !self.no_neighbourhood_test,
            smooth_invalidation: (self.smooth_invalidation > 0).then_some(self.smooth_invalidation),
            ..TssaoParams::default()
        };
        p.validate().map_err(|e| Error::new("TSSAO parameters", e))?;
        Ok(p)
    }
}

/// Parses the options, runs the experiment and writes its outputs.
pub fn run(a: &AoArgs, memory_limit: u64) -> Result<()> {
    crate::experiment::named_once("--methods", &a.methods)?;
    let methods = a.methods.iter().map(|m| Method::parse(m)).collect::<Result<Vec<_>>>()?;
    let blur = Blur::parse(&a.blur)
        .ok_or_else(|| Error::new(format!("--blur {}", a.blur), "unknown blur (expected none, weak or strong)"))?;
    let timing = match a.timing.as_str() {
        "measured" => Timing::Measured,
        "modeled" => Timing::Modeled,
        t => return Err(Error::new(format!("--timing {t}"), "expected measured or modeled")),
    };
    if !(a.radius > 0.0 && a.radius.is_finite()) {
        return Err(Error::new(format!("--radius {}", a.radius), "must be a positive number"));
    }
    // The methods' buffers, the references and the G-buffers of two frames.
    let copies = methods.len() as u64 * 2 + 6;
    let channels = vislab_raster::Channels { ids: true, gbuffer: true };
    crate::render::check_resolution(a.width, a.height, channels, copies, memory_limit)?;
    let tssao = a.tssao.params(a.radius)?;
    let s = a.scene.load()?;
    let path = s.path(&a.path)?;
    if a.frames == Some(0) {
        return Err(Error::new("--frames 0", "frame count must be at least 1"));
    }
    let setup = AoSetup {
        scene: &s,
        frames: a.frames.unwrap_or(path.frames).min(path.frames),
        path,
        width: a.width,
        height: a.height,
        methods,
        samples: a.samples,
        blur,
        tssao,
        reference_every: a.reference_every,
        raytrace_spp: a.raytrace_spp,
        converged_samples: a.converged_samples,
        half_resolution: a.half_resolution,
        guard_band: a.guard_band,
        timing,
    };
    setup.validate()?;
    let dir = a.output.create()?;
    let bar = crate::experiment::progress(setup.frames as u64, "ao");
    let res = crate::ao_experiment::run(&setup, &|_| bar.inc(1))?;
    bar.finish_and_clear();
    crate::ao_output::write_all(&dir, &setup, &res)?;
    let summary = crate::ao_output::summary(&setup, &res);
    for (name, m) in summary["methods"].as_object().into_iter().flatten() {
        crate::say!(
            "{name:>14}: {:8.3} ms/frame  RMSE vs ray-traced {:.4}  vs converged {:.4}  SSIM {:.3}  flicker {:.4}  ghost frames {}",
            m["ms_per_frame"].as_f64().unwrap_or(0.0),
            m["rmse_vs_raytraced"].as_f64().unwrap_or(0.0),
            m["rmse_vs_converged"].as_f64().unwrap_or(0.0),
            m["ssim_vs_raytraced"].as_f64().unwrap_or(0.0),
            m["flicker"].as_f64().unwrap_or(0.0),
            m["ghost_frames"]
        );
    }
    crate::say!("wrote summary.json, frames.csv, sweep.csv, images and charts to {}", dir.root().display());
    Ok(())
}
