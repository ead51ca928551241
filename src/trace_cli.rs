//! `vislab trace`: one frame on the simulated device, from a command script or a culling
//! algorithm, written as a timeline (Chrome trace, Gantt chart) and frame statistics.

use crate::cli::{frame_stats_json, OutArgs, SizeArgs, ViewArgs};
use crate::error::{Error, Result};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;

/// Options of `vislab trace`.
#[derive(Args, Debug, Clone)]
pub struct TraceArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// The command script (or use --algorithm).
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Trace a real frame of a culling algorithm instead of a script: vfc, sw, chc,
    /// chcpp, nohc or opt, run from frame 0 up to --frame.
    #[arg(long)]
    pub algorithm: Option<String>,
    /// Cost profile: gf8800, modern-desktop, tiler-mobile, or a profile file.
    #[arg(long, default_value = "gf8800")]
    pub profile: String,
    #[command(flatten)]
    pub size: SizeArgs,
    #[command(flatten)]
    pub output: OutArgs,
}

/// Runs `vislab trace`.
pub fn run(args: TraceArgs, memory_limit: u64) -> Result<()> {
    let TraceArgs {
        view: ViewArgs { scene, path, frame },
        script,
        algorithm,
        profile,
        size: SizeArgs { width, height },
        output,
    } = args;
    use vislab_raster::device::{Device, SimDevice};
    let channels = vislab_raster::Channels::default();
    crate::render::check_resolution(width, height, channels, 1, memory_limit)?;
    let profile = crate::profiles::load(&profile)?;
    let s = scene.load()?;
    let cam = crate::render::camera_at(&s.path(&path)?, frame)?;
    let (stats, timeline, results) = match (&script, &algorithm) {
        (Some(script), None) => {
            let text = crate::input::read_text(script)?;
            let steps = crate::trace::parse(&text, &script.display().to_string(), &s.scene)?;
            let mut d = SimDevice::new(&s.scene, profile.clone(), width, height, channels);
            d.record_timeline(true);
            d.begin_frame(&cam, frame);
            let results = crate::trace::run(&steps, &mut d, &s.scene, frame);
            let stats = d.end_frame();
            (stats, d.timeline().clone(), results)
        }
        (None, Some(name)) => {
            let spec =
                crate::cull::Algorithm::named(name).map_err(|e| Error { input: format!("--algorithm {name}"), ..e })?;
            let setup = crate::cull::Setup {
                scene: &s,
                path: s.path(&path)?,
                profile: profile.clone(),
                width,
                height,
                frames: frame + 1,
                shader_mode: vislab_raster::device::ShaderMode::Materials,
                hierarchy: vislab_culling::HierarchyParams::default(),
            };
            let (stats, timeline, _) = crate::cull::trace_algorithm(&setup, &spec, frame)?;
            (stats, timeline, vec![])
        }
        _ => return Err(Error::new("--script/--algorithm", "give exactly one of --script FILE and --algorithm NAME")),
    };
    let dir = output.create()?;
    dir.write("trace.json", timeline.to_chrome_trace())?;
    let what = algorithm.as_deref().unwrap_or("script");
    crate::gantt::save(
        &dir,
        "timeline",
        &format!("{} frame {frame}, {what}, profile {}", s.scene.name, profile.name),
        &timeline,
    )?;
    let results: Vec<_> = results.iter().map(|(q, r)| json!({"query": q, "result": r})).collect();
    let summary = json!({"scene": s.scene.name, "path": path, "frame": frame, "profile": profile.name, "stats": frame_stats_json(&stats), "results": results});
    dir.write_json("summary.json", &summary)?;
    crate::say!("frame {:.4} ms (CPU busy {:.4}, stall {:.4}; GPU busy {:.4}, idle {:.4}); wrote trace.json, timeline.png, summary.json to {}", stats.frame_ms, stats.cpu_busy_ms, stats.cpu_stall_ms, stats.gpu_busy_ms, stats.gpu_idle_ms, dir.root().display());
    Ok(())
}
