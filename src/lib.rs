//! # vislab
//!
//! A laboratory for visibility algorithms in real-time rendering, after O. Mattausch,
//! *Visibility Computations for Real-Time Rendering in General 3D Environments*
//! (TU Wien, 2010): scenes and walkthroughs, experiments, charts, the report and the CLI.
//! The rasterizer lives in `vislab-raster`, the culling algorithms in `vislab-culling`,
//! ambient occlusion in `vislab-ao`.

/// Prints a line to stdout; when stdout is a closed pipe (`vislab scenes | head`), the
/// program ends quietly instead of panicking.
#[macro_export]
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(0);
        }
    }};
}

pub mod ao_bench;
pub mod ao_cli;
pub mod ao_experiment;
pub mod ao_output;
pub mod bench;
pub mod calibrate;
pub mod charts;
pub mod cli;
pub mod cull;
pub mod cull_cli;
pub mod cull_output;
pub mod cull_studies;
pub mod error;
pub mod experiment;
pub mod explain;
pub mod explain_tssao;
pub mod explain_viewcells;
pub mod fidelity;
pub mod gantt;
pub mod golden;
pub mod golden_figures;
pub mod input;
pub mod malloc_policy;
pub mod obj;
pub mod profiles;
pub mod render;
pub mod report;
pub mod report_ao;
pub mod report_contents;
pub mod report_geometry;
pub mod report_raster;
pub mod report_subdivide;
pub mod report_viewcells;
pub mod report_wgpu;
pub mod rng;
pub mod scenes;
pub mod subdivide;
pub mod subdivide_cli;
pub mod subdivide_output;
pub mod trace;
pub mod trace_cli;
pub mod viewcells;
pub mod viewcells_cli;
pub mod viewcells_geometry;
pub mod walkthrough;

pub use error::{Error, Result};

use vislab_culling::{HierarchyParams, ObjectHierarchy};
use vislab_raster::Scene;

/// The culling hierarchy of `scene` at `frame` (dynamic objects at their place then).
pub fn build_hierarchy(scene: &Scene, frame: u32, params: HierarchyParams) -> ObjectHierarchy {
    let bounds: Vec<_> = scene.objects.iter().map(|o| o.bounds(frame)).collect();
    let tris: Vec<u64> = scene.objects.iter().map(|o| o.mesh.triangle_count() as u64).collect();
    let dynamic: Vec<bool> = scene.objects.iter().map(|o| o.is_dynamic()).collect();
    ObjectHierarchy::build(&bounds, &tris, &dynamic, params)
}
