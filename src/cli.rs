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
}

impl SceneArgs {
    pub fn load(&self) -> Result<LoadedScene> {
        scenes::load(&self.scene, Scale::parse(&self.scale)?, self.seed)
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
            let text = e.render().to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("invalid arguments")
                .trim_start_matches("error: ");
            eprintln!("vislab: error: {first} (see vislab --help)");
            return ExitCode::from(2);
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vislab: error: {e}");
            ExitCode::from(2)
        }
    }
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Scenes { scale, seed } => {
            let scale = Scale::parse(&scale)?;
            println!(
                "{:<11} {:>11} {:>8} {:>8} {:>10} {:>9}  description",
                "scene", "triangles", "objects", "dynamic", "bvh_nodes", "bvh_ms"
            );
            for (name, about) in scenes::SCENES {
                let s = scenes::load(name, scale, seed)?;
                let t = Instant::now();
                let h = crate::build_hierarchy(&s.scene, 0, HierarchyParams::default());
                let ms = t.elapsed().as_secs_f64() * 1e3;
                let dynamic = s.scene.objects.iter().filter(|o| o.is_dynamic()).count();
                println!(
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
            println!(
                "{}",
                serde_json::to_string_pretty(&scene_info(&s))
                    .map_err(|e| Error::new("scene-info", e.to_string()))?
            );
            Ok(())
        }
        Command::Paths { scene, out, force } => {
            let s = scene.load()?;
            let dir = out.map(|o| OutDir::create(&o, force)).transpose()?;
            for p in &s.paths {
                println!(
                    "{:<20} {:>6} frames  {} keys",
                    p.name,
                    p.frames,
                    p.keys.len()
                );
                if let Some(d) = &dir {
                    d.write(&format!("{}.path", p.name.replace('/', "_")), p.to_text())?;
                }
            }
            Ok(())
        }
        Command::Report { out, quick, force } => {
            crate::report::run(&OutDir::create(&out, force)?, quick)
        }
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
