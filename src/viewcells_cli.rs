//! `vislab viewcells`: its options and the run.

use crate::cli::{OutArgs, SceneArgs};
use crate::error::{Error, Result};
use crate::viewcells::{cut_image, write_outputs, ViewCellSetup};
use clap::Args;

/// Options of `vislab viewcells`.
#[derive(Args, Debug, Clone)]
pub struct ViewcellsArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Construction samples (visibility segments are cast from them).
    #[arg(long, default_value_t = 1_000_000)]
    pub samples: u32,
    /// Evaluation samples, separate from the construction samples.
    #[arg(long, default_value_t = 1_000_000)]
    pub eval_samples: u32,
    /// View cells of every method (at most --samples).
    #[arg(long, default_value_t = 1000)]
    pub cells: usize,
    /// Elementary cells AV-S makes for AV-M to merge from (at most --samples).
    #[arg(long, default_value_t = 5000)]
    pub elementary: usize,
    /// Comma-separated: avs, avm, kd-casm, kd-lasm, kd-vt, bsp.
    #[arg(long, default_value = "avs,avm,kd-casm,kd-lasm,kd-vt,bsp", value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Sample distribution: point-direction, two-point, object-surface or mixture.
    #[arg(long, default_value = "mixture")]
    pub distribution: String,
    /// Cost profile whose draw, triangle and fragment costs give r̄'s constants.
    #[arg(long, default_value = "gf8800")]
    pub profile: String,
    /// KD-VT stops splitting cells whose PVS has fewer entries.
    #[arg(long, default_value_t = 50)]
    pub vt_threshold: usize,
    /// Also run the studies: stability over sample counts (fig. 3.7), the render cost over
    /// volume histogram (fig. 3.10) and merging of a KD-VT subdivision (fig. 3.11 left).
    #[arg(long)]
    pub studies: bool,
    /// AV-S also tries, per cell, up to this many planes of scene polygons that cut it
    /// (a random subset above that, from the 4096 largest planes; geometry-aligned
    /// planes, thesis 3.4.3.1; cells become convex polytopes); 0: axis-aligned only.
    #[arg(long, default_value_t = 0)]
    pub geometry_planes: usize,
    /// Also compare AV-S with and without geometry-aligned planes (150 per cell, or
    /// --geometry-planes): fig. 3.11 right, best on a rotated scene (--rotate 30).
    #[arg(long)]
    pub geometry_study: bool,
    /// Height of the horizontal cut picture above the view space's floor.
    #[arg(long, default_value_t = 1.7, allow_negative_numbers = true)]
    pub cut_height: f32,
    #[command(flatten)]
    pub output: OutArgs,
}

/// Parses the options, runs the experiment and writes its outputs.
pub fn run(a: &ViewcellsArgs, memory_limit: u64) -> Result<()> {
    crate::viewcells::check_sample_memory(a.samples, a.eval_samples, memory_limit)?;
    crate::experiment::named_once("--methods", &a.methods)?;
    let distribution = crate::viewcells::distribution(&a.distribution)?;
    let profile = crate::profiles::load(&a.profile)?;
    let s = a.scene.load()?;
    let model = crate::viewcells::cost_model(&profile);
    let setup = ViewCellSetup {
        methods: a.methods.clone(),
        distribution,
        vt_threshold: a.vt_threshold,
        geometry_planes: a.geometry_planes,
        ..ViewCellSetup::new(&s, a.samples, a.eval_samples, a.cells, a.elementary, model)
    };
    crate::viewcells::validate(&setup)?;
    let dir = a.output.create()?;
    let bar = crate::experiment::progress(0, "viewcells");
    let run = crate::viewcells::run(&setup, &|step| bar.set_message(step.to_string()))?;
    write_outputs(&dir, &setup, &run)?;
    if a.studies {
        crate::viewcells::run_studies(&dir, &setup, &run, &|step| bar.set_message(step.to_string()))?;
    }
    let geometry = if a.geometry_study {
        bar.set_message("geometry-aligned planes");
        Some(crate::viewcells_geometry::study(&dir, &setup, &run)?)
    } else {
        None
    };
    bar.finish_and_clear();
    let y = setup.view_space.min.y + a.cut_height;
    let file = crate::viewcells::pvs_cells(&s, &run.elementary, &run.history, a.cells);
    dir.write("viewcells.txt", file.to_text())?;
    let objects = crate::viewcells::objects(&s);
    let (w, h, px) = cut_image(&run.elementary, &run.history, &objects, &setup.model, a.cells, y, 800);
    vislab_raster::images::write_png(&dir.path("cut_avm.png")?, w, h, &px).map_err(|e| Error::new("cut_avm.png", e))?;
    crate::say!(
        "sampling {:.2} s ({} + {} samples), AV-S subdivision {:.2} s ({} cells), merging {:.2} s",
        run.sampling_s,
        a.samples,
        a.eval_samples,
        run.subdivision_s,
        run.elementary.cell_count(),
        run.merging_s
    );
    for r in &run.results {
        crate::say!(
            "{:>8}: {:>6} cells  render cost {:10.2} µs  build {:6.2} s  PVS memory {:>10} bytes",
            r.name,
            r.cells,
            r.render_cost,
            r.build_s,
            r.memory_bytes
        );
    }
    if let Some(g) = &geometry {
        for &(n, axis, geo) in &g.points {
            crate::say!(
                "geometry study: {n:>6} cells  axis-aligned {axis:10.2} µs  with {} geometry planes {geo:10.2} µs  ratio {:.3}",
                g.planes,
                axis / geo
            );
        }
        crate::say!("geometry study: AV-S {:.2} s axis-aligned, {:.2} s with geometry planes", g.axis_s, g.geometry_s);
    }
    crate::say!(
        "wrote summary.json, render_cost.csv, timings.json, charts, cut_avm.png and viewcells.txt (AV-M's cells, for vislab cull --pvs) to {}",
        dir.root().display()
    );
    Ok(())
}
