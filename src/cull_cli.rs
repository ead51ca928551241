//! `vislab cull`: the online occlusion culling experiment's options and their checks,
//! run on the simulated device (with the studies) or on wgpu.

use crate::cli::{OutArgs, SceneArgs, SizeArgs};
use crate::error::{Error, Result};
use clap::Args;
use std::path::PathBuf;

/// Options of `vislab cull`.
#[derive(Args, Debug, Clone)]
pub struct CullArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Walkthrough name (see `vislab paths`) or a path file.
    #[arg(long)]
    pub path: String,
    /// Cost profile: gf8800, modern-desktop, tiler-mobile, or a profile file.
    #[arg(long, default_value = "gf8800")]
    pub profile: String,
    /// Comma-separated: vfc, sw, chc, chcpp, nohc, opt.
    #[arg(long, default_value = "vfc,sw,chc,chcpp,nohc,opt", value_delimiter = ',')]
    pub algorithms: Vec<String>,
    /// CHC++ components to switch off: B, R, TB, MQ, PFC, RQ.
    #[arg(long, value_delimiter = ',')]
    pub chcpp_off: Vec<String>,
    /// A view cell file (from `vislab viewcells` or `vislab subdivide`): adds the
    /// algorithms `pvs`, which renders the PVS of the camera's cell, and `chcpp-pvs`,
    /// CHC++ processing only the objects of that PVS (thesis 6.2.1).
    #[arg(long)]
    pub pvs: Option<PathBuf>,
    /// Visible pixels a query may report and still count as hidden (0: conservative).
    #[arg(long, default_value_t = 0)]
    pub threshold: u64,
    /// CHC++ batch size b for previously invisible nodes (table 4.2: 50).
    #[arg(long, default_value_t = 50)]
    pub batch: usize,
    #[command(flatten)]
    pub size: SizeArgs,
    /// Run only the first N frames of the walkthrough.
    #[arg(long)]
    pub frames: Option<u32>,
    /// Also run the studies (ablation, batch sizes, thresholds, shaders, frustum
    /// handling, p_keep) on the first --study-frames frames.
    #[arg(long)]
    pub studies: bool,
    #[arg(long, default_value_t = 200)]
    pub study_frames: u32,
    /// Where the algorithms run: sim (the simulated device, virtual clocks) or wgpu
    /// (real hardware, or Mesa's lavapipe; then the simulator runs too and
    /// fidelity.json compares them).
    #[arg(long, default_value = "sim")]
    pub backend: String,
    /// wgpu: the first adapter whose name contains this (default: VISLAB_ADAPTER, or any).
    #[arg(long)]
    pub adapter: Option<String>,
    #[command(flatten)]
    pub output: OutArgs,
}

/// Runs `vislab cull`.
pub fn run(args: CullArgs, memory_limit: u64) -> Result<()> {
    let CullArgs {
        scene,
        path,
        profile,
        mut algorithms,
        chcpp_off,
        pvs,
        threshold,
        batch,
        size: SizeArgs { width, height },
        frames,
        studies,
        study_frames,
        backend,
        adapter,
        output,
    } = args;
    let backend = crate::cull::Backend::parse(&backend, adapter)?;
    if studies && backend != crate::cull::Backend::Sim {
        return Err(Error::new("--studies", "the studies run on the simulated device (--backend sim)"));
    }
    if batch == 0 {
        return Err(Error::new("--batch 0", "batch size must be at least 1"));
    }
    if study_frames == 0 {
        return Err(Error::new("--study-frames 0", "frame count must be at least 1"));
    }
    if algorithms.is_empty() {
        return Err(Error::new("--algorithms", "name at least one algorithm"));
    }
    crate::experiment::named_once("--algorithms", &algorithms)?;
    // Every algorithm has its own device, plus the ground-truth render.
    let copies = algorithms.len() as u64 + 1 + 2 * pvs.is_some() as u64;
    crate::render::check_resolution(
        width,
        height,
        vislab_raster::Channels { ids: true, gbuffer: false },
        copies,
        memory_limit,
    )?;
    let mut specs = algorithms
        .iter()
        .map(|a| crate::cull::Algorithm::parse(a, &chcpp_off, threshold, batch))
        .collect::<Result<Vec<_>>>()?;
    let profile = crate::profiles::load(&profile)?;
    let s = scene.load()?;
    if let Some(file) = &pvs {
        let cells = crate::cull::load_pvs(file, &s)?;
        specs.push(crate::cull::Algorithm::Pvs(cells.clone()));
        specs.push(crate::cull::Algorithm::ChcPlusPlusPvs(cells));
        algorithms.extend(["pvs".into(), "chcpp-pvs".into()]);
    }
    let walk = s.path(&path)?;
    if frames == Some(0) {
        return Err(Error::new("--frames 0", "frame count must be at least 1"));
    }
    let dir = output.create()?;
    let setup = crate::cull::Setup {
        scene: &s,
        frames: frames.unwrap_or(walk.frames),
        path: walk,
        profile,
        width,
        height,
        shader_mode: vislab_raster::device::ShaderMode::Materials,
        hierarchy: vislab_culling::HierarchyParams::default(),
    };
    match backend {
        crate::cull::Backend::Sim => {
            crate::cull_studies::run_all(&dir, &setup, &algorithms, &specs, studies, study_frames)
        }
        crate::cull::Backend::Wgpu { adapter } => {
            crate::fidelity::cull_wgpu(&dir, &setup, &algorithms, &specs, adapter).map(|_| ())
        }
    }
}
