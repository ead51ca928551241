//! The `vislab` command line. Errors print one line, `vislab: error: ...`, and exit
//! with code 2.

use crate::error::{Error, Result};
use crate::experiment::OutDir;
use crate::scenes::{self, LoadedScene, Scale};
use clap::{Args, Parser, Subcommand};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use vislab_culling::HierarchyParams;

#[derive(Parser, Debug)]
#[command(
    name = "vislab",
    version,
    about = "A laboratory for visibility algorithms in real-time rendering",
    long_about = "vislab reproduces and compares the visibility algorithms of Mattausch's thesis \
(view cells, CHC++ occlusion culling, temporal SSAO) on procedural scenes, deterministically.\n\n\
Start with `vislab report`, which runs the default experiments and writes out/report/index.html."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Refuse runs whose frame buffers (or view cells' visibility samples) would need more
    /// than this many MiB.
    #[arg(long, global = true, default_value_t = 4096)]
    pub max_memory_mb: u64,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// List the procedural scenes with triangle, object and hierarchy counts.
    Scenes {
        /// Scale to generate the scenes at: tiny, default or large.
        #[arg(long, default_value = "default")]
        scale: String,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Print one scene's statistics and geometry hash as JSON.
    SceneInfo(SceneArgs),
    /// List a scene's walkthroughs; with --out, write each as a path file.
    Paths {
        #[command(flatten)]
        scene: SceneArgs,
        /// Folder to write `<name>.path` files into (see the path file format in the README).
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        force: bool,
    },
    /// Render one frame of a walkthrough without culling: color.png, ids.png, depth.exr, gbuffer.exr.
    Render {
        #[command(flatten)]
        view: ViewArgs,
        #[command(flatten)]
        size: SizeArgs,
        /// sim (the CPU rasterizer: all four images) or wgpu (real hardware or lavapipe:
        /// ids.png and depth.exr, read back from the GPU).
        #[arg(long, default_value = "sim")]
        backend: String,
        /// wgpu: the first adapter whose name contains this (default: VISLAB_ADAPTER, or any).
        #[arg(long)]
        adapter: Option<String>,
        #[command(flatten)]
        output: OutArgs,
    },
    /// Measure the cost model's parameters on a wgpu adapter with micro-benchmarks and
    /// write them as a profile file (draw, triangle, fragment, query, readback latency,
    /// state change and CPU costs), for `--profile FILE` on the simulated device.
    Calibrate {
        /// Only wgpu can be calibrated.
        #[arg(long, default_value = "wgpu")]
        backend: String,
        /// The first adapter whose name contains this (default: VISLAB_ADAPTER, or any).
        #[arg(long)]
        adapter: Option<String>,
        /// The profile's name (default: the file name without .toml).
        #[arg(long)]
        name: Option<String>,
        /// The profile file to write (e.g. profiles/lavapipe.toml); nothing else is written.
        #[arg(long)]
        out: PathBuf,
    },
    /// Benchmarks printed as JSON: `raster` (rasterizer workloads), `device` (the
    /// simulated device's bookkeeping against plain rasterization), `ao` (thesis table
    /// 5.2: SSAO and TSSAO frame times).
    Bench {
        /// Which benchmark: raster, device or ao.
        what: String,
        /// Thread count, 1 to 1024 (raster: both 1 and 2 when not given, taking turns run
        /// by run; ao: 2; device: the pool's).
        #[arg(long)]
        threads: Option<usize>,
        /// raster: run only the workloads whose name contains this text.
        #[arg(long, default_value = "")]
        only: String,
        /// raster: the block kernels to draw with, scalar, avx2 or avx512 (default: avx2
        /// where the CPU has it, else scalar; every set gives the same images).
        #[arg(long)]
        kernels: Option<String>,
    },
    /// Replay a device command script for one frame on the simulated device and write its
    /// timeline: trace.json (Chrome trace format, opens in Perfetto), timeline.png/svg
    /// (Gantt chart), summary.json (frame statistics). Script format: see the README.
    Trace(crate::trace_cli::TraceArgs),
    /// Online occlusion culling on the simulated device: every algorithm over one
    /// walkthrough, frame by frame, with ground truth. Writes summary.json, frames.csv and
    /// charts (frame times, queries, state changes); --studies adds the ablation, batch
    /// size, threshold, shader, frustum-handling and p_keep studies.
    Cull(Box<crate::cull_cli::CullArgs>),
    /// Ambient occlusion on the rasterizer's G-buffers: SSAO estimators (Crytek, Fox &
    /// Compton, Ritschel, HBAO) and temporal SSAO over one walkthrough, against a
    /// ray-traced and a converged screen-space reference. Writes summary.json, frames.csv,
    /// sweep.csv, side-by-side images, TSSAO invalidation/convergence maps and charts
    /// (convergence, flicker, ghosting, speed against accuracy).
    Ao(Box<crate::ao_cli::AoArgs>),
    /// View cells from sampled global visibility (thesis 3.2–3.4): AV-S, AV-M and the
    /// baselines KD-CASM, KD-LASM, KD-VT and auto-partition BSP at equal cell counts,
    /// judged by the expected render cost with separate evaluation samples. Writes
    /// summary.json, render_cost.csv, charts (fig. 3.8) and a cut through AV-M's cells.
    Viewcells(Box<crate::viewcells_cli::ViewcellsArgs>),
    /// The interleaved view space and object space subdivision (thesis 3.5): INT against
    /// SEQ-k (SAH objects, then AV-S view cells) at one memory budget, judged with
    /// separate evaluation samples. Writes summary.json, curves.csv, table.md (table
    /// 3.2), charts (fig. 3.17, 3.18), a cut through INT's view cells and its objects in
    /// colour (fig. 3.19), and viewcells_int.txt for vislab cull --pvs.
    Subdivide(Box<crate::subdivide_cli::SubdivideArgs>),
    /// Teaching views of one frame as single images, each with a two-line caption:
    /// `classification` (CHC and CHC++ node classification and CHC++'s multi-query
    /// groups, thesis fig. 2.16 and 4.2), `timelines` (CPU/GPU timelines of every
    /// algorithm, stalls red, GPU starvation grey), `tssao` (TSSAO's invalidation ages and
    /// convergence, fig. 5.7) or `viewcells` (a cut through AV-M's cells with the camera's
    /// cell and its PVS, fig. 3.3).
    Explain {
        /// Which teaching view: classification, timelines, tssao or viewcells.
        what: String,
        #[command(flatten)]
        view: ViewArgs,
        /// Cost profile: gf8800, modern-desktop, tiler-mobile, or a profile file.
        #[arg(long, default_value = "gf8800")]
        profile: String,
        #[command(flatten)]
        size: SizeArgs,
        #[command(flatten)]
        output: OutArgs,
    },
    /// Compare the golden images and figures in golden/ (renders; the culling, AO, view cell and subdivision figures of figures.json) with fresh runs; --bless rewrites them.
    Golden {
        /// Rewrite the golden files (images and figures.json) from fresh runs (review them
        /// before committing).
        #[arg(long)]
        bless: bool,
        /// Folder holding the golden files.
        #[arg(long, default_value = "golden")]
        dir: PathBuf,
    },
    /// Run the default experiments and write an HTML report.
    Report {
        /// Output folder.
        #[arg(long, default_value = "out/report")]
        out: PathBuf,
        /// Small scales, for a first look and CI (about two minutes).
        #[arg(long)]
        quick: bool,
        /// Write into a non-empty folder that vislab did not create.
        #[arg(long)]
        force: bool,
    },
}

/// One frame of a walkthrough of a scene: what render, trace and explain look at.
#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Walkthrough name (see `vislab paths`) or a path file.
    #[arg(long)]
    pub path: String,
    /// Frame of the walkthrough (0-based); culling algorithms run up to it.
    #[arg(long, default_value_t = 0)]
    pub frame: u32,
}

/// Image size of the commands that render.
#[derive(Args, Debug, Clone, Copy)]
pub struct SizeArgs {
    /// Width in pixels.
    #[arg(long, default_value_t = 1024)]
    pub width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 768)]
    pub height: u32,
}

/// The output folder of the commands that write files.
#[derive(Args, Debug, Clone)]
pub struct OutArgs {
    /// Output folder; nothing is written outside it.
    #[arg(long)]
    pub out: PathBuf,
    /// Write into a non-empty folder that vislab did not create.
    #[arg(long)]
    pub force: bool,
}

impl OutArgs {
    pub fn create(&self) -> Result<OutDir> {
        OutDir::create(&self.out, self.force)
    }
}

/// The scene options every command that takes a scene shares.
#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// A procedural scene (city, powerplant, office, cathedral) or a path to an .obj file.
    #[arg(long)]
    pub scene: String,
    /// tiny (tests), default (experiments) or large (≥ 5M triangles).
    #[arg(long, default_value = "default")]
    pub scale: String,
    /// Seed of the procedural generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Accept scenes above the triangle limit (20M triangles).
    #[arg(long)]
    pub allow_large: bool,
    /// Rotate the scene by this many degrees about the vertical axis through its centre
    /// (the office by 30° is the geometry-aligned planes study of fig. 3.11 right).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub rotate: f32,
}

/// Scenes larger than this need `--allow-large`.
pub const TRIANGLE_LIMIT: usize = 20_000_000;

impl SceneArgs {
    pub fn load(&self) -> Result<LoadedScene> {
        if !self.rotate.is_finite() {
            return Err(Error::new(
                format!("--rotate {}", self.rotate),
                "the angle must be a finite number of degrees",
            ));
        }
        let mut s = scenes::load(&self.scene, Scale::parse(&self.scale)?, self.seed)?;
        scenes::rotate(&mut s, self.rotate);
        let n = s.scene.triangle_count();
        if n > TRIANGLE_LIMIT && !self.allow_large {
            return Err(Error::new(
                format!("--scene {}", self.scene),
                format!("{n} triangles, over the limit of {TRIANGLE_LIMIT} (pass --allow-large to go on)"),
            ));
        }
        Ok(s)
    }
}

/// A clap error's message as one line: its first paragraph (the usage and the hint that
/// follow it are left out), so a list such as the missing arguments stays in it.
fn one_line(text: &str) -> String {
    let message: Vec<&str> = text.lines().take_while(|l| !l.trim().is_empty()).map(str::trim).collect();
    let joined = message.join(" ");
    let joined = joined.trim_start_matches("error: ");
    if joined.is_empty() {
        "invalid arguments".to_string()
    } else {
        joined.to_string()
    }
}

/// Parses the process arguments and runs the command.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            eprintln!("vislab: error: {} (see vislab --help)", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match run(cli.command, cli.max_memory_mb << 20) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vislab: error: {e}");
            ExitCode::from(2)
        }
    }
}

pub fn run(command: Command, memory_limit: u64) -> Result<()> {
    match command {
        Command::Scenes { scale, seed } => {
            let scale = Scale::parse(&scale)?;
            crate::say!(
                "{:<11} {:>11} {:>8} {:>8} {:>10} {:>9}  description",
                "scene",
                "triangles",
                "objects",
                "dynamic",
                "bvh_nodes",
                "bvh_ms"
            );
            for (name, about) in scenes::SCENES {
                let s = scenes::load(name, scale, seed)?;
                let t = Instant::now();
                let h = crate::build_hierarchy(&s.scene, 0, HierarchyParams::default());
                let ms = t.elapsed().as_secs_f64() * 1e3;
                let dynamic = s.scene.objects.iter().filter(|o| o.is_dynamic()).count();
                crate::say!(
                    "{:<11} {:>11} {:>8} {:>8} {:>10} {:>9.1}  {about}",
                    name,
                    s.scene.triangle_count(),
                    s.scene.objects.len(),
                    dynamic,
                    h.nodes.len(),
                    ms
                );
            }
            Ok(())
        }
        Command::SceneInfo(args) => {
            let s = args.load()?;
            crate::say!(
                "{}",
                serde_json::to_string_pretty(&scene_info(&s)).map_err(|e| Error::new("scene-info", e.to_string()))?
            );
            Ok(())
        }
        Command::Paths { scene, out, force } => {
            let s = scene.load()?;
            let dir = out.map(|o| OutDir::create(&o, force)).transpose()?;
            for p in &s.paths {
                crate::say!("{:<20} {:>6} frames  {} keys", p.name, p.frames, p.keys.len());
                if let Some(d) = &dir {
                    d.write(&format!("{}.path", p.name.replace('/', "_")), p.to_text())?;
                }
            }
            Ok(())
        }
        Command::Render {
            view: ViewArgs { scene, path, frame },
            size: SizeArgs { width, height },
            backend,
            adapter,
            output,
        } => {
            let backend = crate::cull::Backend::parse(&backend, adapter)?;
            let channels = vislab_raster::Channels { ids: true, gbuffer: true };
            crate::render::check_resolution(width, height, channels, 1, memory_limit)?;
            let s = scene.load()?;
            let cam = crate::render::camera_at(&s.path(&path)?, frame)?;
            if let crate::cull::Backend::Wgpu { adapter } = backend {
                return crate::render::render_wgpu(
                    &output.create()?,
                    &s,
                    &cam,
                    frame,
                    width,
                    height,
                    adapter.as_deref(),
                );
            }
            let dir = output.create()?;
            let mut r = vislab_raster::Rasterizer::new(width, height, channels);
            let f = crate::render::render_all(&mut r, &s, &cam, frame);
            write_frame(&dir, &f, &s.scene.materials)?;
            crate::say!("wrote color.png, ids.png, depth.exr, gbuffer.exr to {}", dir.root().display());
            Ok(())
        }
        Command::Bench { what, threads, only, kernels } => {
            if let Some(k) = kernels.as_ref().filter(|_| what != "raster") {
                return Err(Error::new(format!("--kernels {k}"), "only `bench raster` chooses block kernels"));
            }
            if !only.is_empty() && what != "raster" {
                return Err(Error::new(format!("--only {only}"), "only `bench raster` selects workloads"));
            }
            if what == "ao" {
                let pool = crate::bench::thread_pool(threads.unwrap_or(2))?;
                for k2 in [8, 16] {
                    let v = pool.install(|| crate::ao_bench::ao(k2))?;
                    crate::say!(
                        "{}",
                        serde_json::to_string_pretty(&v).map_err(|e| Error::new("bench", e.to_string()))?
                    );
                }
                return Ok(());
            }
            if what == "device" {
                let v = match threads {
                    Some(n) => crate::bench::thread_pool(n)?.install(crate::bench::device)?,
                    None => crate::bench::device()?,
                };
                crate::say!("{}", serde_json::to_string_pretty(&v).map_err(|e| Error::new("bench", e.to_string()))?);
                return Ok(());
            }
            if what != "raster" {
                return Err(Error::new(format!("bench {what}"), "unknown benchmark (expected raster, device or ao)"));
            }
            let threads = threads.map_or(vec![1, 2], |n| vec![n]);
            let k = crate::bench::block_kernels(kernels.as_deref())?;
            let v = crate::bench::raster(&threads, &only, k)?;
            crate::say!("{}", serde_json::to_string_pretty(&v).map_err(|e| Error::new("bench", e.to_string()))?);
            Ok(())
        }
        Command::Trace(args) => crate::trace_cli::run(args, memory_limit),
        Command::Cull(args) => crate::cull_cli::run(*args, memory_limit),
        Command::Calibrate { backend, adapter, name, out } => {
            if backend != "wgpu" {
                return Err(Error::new(format!("--backend {backend}"), "only wgpu can be calibrated"));
            }
            let name = name
                .unwrap_or_else(|| out.file_stem().map_or("calibrated".into(), |s| s.to_string_lossy().into_owned()));
            // Checked first: the measurement takes a while, and its result goes to this file.
            let folder = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
            if !folder.is_dir() {
                return Err(Error::new(
                    format!("--out {}", out.display()),
                    format!("folder {} does not exist", folder.display()),
                ));
            }
            let c = crate::calibrate::calibrate(adapter.as_deref())?;
            let text = crate::calibrate::profile_text(&c, &name);
            std::fs::write(&out, &text).map_err(|e| Error::io(&out, e))?;
            for (field, value, _) in &c.fields {
                crate::say!("{field:<24} {value:12.4}");
            }
            crate::say!("wrote profile {name} of {} to {}", c.adapter, out.display());
            Ok(())
        }
        Command::Ao(args) => crate::ao_cli::run(&args, memory_limit),
        Command::Viewcells(args) => crate::viewcells_cli::run(&args, memory_limit),
        Command::Subdivide(args) => crate::subdivide_cli::run(&args, memory_limit),
        Command::Explain {
            what,
            view: ViewArgs { scene, path, frame },
            profile,
            size: SizeArgs { width, height },
            output,
        } => {
            if !["classification", "timelines", "tssao", "viewcells"].contains(&what.as_str()) {
                return Err(Error::new(
                    format!("explain {what}"),
                    "unknown view (expected classification, timelines, tssao or viewcells)",
                ));
            }
            crate::render::check_resolution(
                width,
                height,
                vislab_raster::Channels { ids: true, gbuffer: true },
                1,
                memory_limit,
            )?;
            let profile = crate::profiles::load(&profile)?;
            let s = scene.load()?;
            let walk = s.path(&path)?;
            crate::render::camera_at(&walk, frame)?;
            let dir = output.create()?;
            match what.as_str() {
                "tssao" => return crate::explain_tssao::write(&dir, &s, &walk, frame, width, height),
                "viewcells" => return crate::explain_viewcells::write(&dir, &s, &walk, frame),
                _ => {}
            }
            let setup = crate::cull::Setup {
                scene: &s,
                path: walk,
                profile,
                width,
                height,
                frames: frame + 1,
                shader_mode: vislab_raster::device::ShaderMode::Materials,
                hierarchy: vislab_culling::HierarchyParams::default(),
            };
            crate::explain::write_view(&dir, &setup, &what, frame)
        }
        Command::Golden { bless, dir } => {
            let mut failed = vec![];
            for (scene, path, frame) in crate::golden::VIEWS {
                let name = crate::golden::view_name(path, frame);
                if bless {
                    crate::golden::bless(&dir, scene, path, frame)?;
                    crate::say!("blessed {}", dir.join(&name).display());
                } else {
                    let c = crate::golden::compare(&dir, &dir.join("diff"), scene, path, frame)?;
                    crate::say!(
                        "{name}: depth {:.4}% colour {:.4}% ids {:.4}% differing{}",
                        100.0 * c.depth_differing,
                        100.0 * c.colour_differing,
                        100.0 * c.ids_differing,
                        if c.passes() { "" } else { "  FAIL" }
                    );
                    if !c.passes() {
                        failed.push(name);
                    }
                }
            }
            if !failed.is_empty() {
                let images = failed.join(", ");
                failed = vec![format!("{images} (diff images in {})", dir.join("diff").display())];
            }
            let figures = dir.join(crate::golden_figures::FILE);
            if bless {
                crate::golden_figures::bless(&dir)?;
                crate::say!("blessed {}", figures.display());
            } else {
                let moved = crate::golden_figures::compare(&dir)?;
                for d in &moved {
                    crate::say!("{}: golden {}, now {}  FAIL", d.figure, d.golden, d.now);
                }
                crate::say!("{}: {} of its figures differ", figures.display(), moved.len());
                if !moved.is_empty() {
                    failed.push(format!("{} ({} moved)", crate::golden_figures::FILE, moved.len()));
                }
            }
            if failed.is_empty() {
                Ok(())
            } else {
                Err(Error::new(dir.display().to_string(), format!("golden files differ: {}", failed.join(", "))))
            }
        }
        Command::Report { out, quick, force } => crate::report::run_report(&OutDir::create(&out, force)?, quick),
    }
}

/// The `scene-info` JSON: counts, bounds and the stable geometry hash.
pub fn scene_info(s: &LoadedScene) -> serde_json::Value {
    let h = crate::build_hierarchy(&s.scene, 0, HierarchyParams::default());
    let b = s.scene.bounds(0);
    json!({
        "scene": s.scene.name,
        "scale": s.scale.name(),
        "seed": s.seed,
        "triangles": s.scene.triangle_count(),
        "objects": s.scene.objects.len(),
        "bvh_nodes": h.nodes.len(),
        "bounds": {"min": b.min.to_array(), "max": b.max.to_array()},
        "hash": format!("{:016x}", s.scene.geometry_hash()),
    })
}

/// Writes a frame's images into `dir`: color.png, ids.png, depth.exr and gbuffer.exr.
pub fn write_frame(dir: &OutDir, f: &vislab_raster::Frame, materials: &[vislab_raster::Material]) -> Result<()> {
    use vislab_raster::images;
    let fail = |e: String| Error::new(dir.root().display().to_string(), e);
    images::write_png(&dir.path("color.png")?, f.width, f.height, &images::shade(f, materials, &[])).map_err(fail)?;
    images::write_png(&dir.path("ids.png")?, f.width, f.height, &images::id_colours(&f.ids)).map_err(fail)?;
    images::write_frame_exr(dir.root(), f).map_err(fail)
}

/// A frame's statistics as JSON, keys as in `FrameStats`.
pub fn frame_stats_json(f: &vislab_raster::device::FrameStats) -> serde_json::Value {
    json!({
        "frame_ms": f.frame_ms, "cpu_busy_ms": f.cpu_busy_ms, "cpu_stall_ms": f.cpu_stall_ms,
        "gpu_busy_ms": f.gpu_busy_ms, "gpu_idle_ms": f.gpu_idle_ms, "draw_calls": f.draw_calls,
        "triangles": f.triangles, "fragments": f.fragments, "shaded_fragments": f.shaded_fragments,
        "single_queries": f.single_queries, "multi_queries": f.multi_queries, "query_boxes": f.query_boxes,
        "query_fragments": f.query_fragments, "state_changes": f.state_changes, "polls": f.polls,
        "nodes": f.nodes, "sorted_items": f.sorted_items,
    })
}
