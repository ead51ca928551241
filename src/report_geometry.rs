//! The report's geometry-aligned planes part (thesis 3.4.5.5, fig. 3.11 right): AV-S on
//! the office rotated by 30° with and without the planes of its polygons.

use crate::error::Result;
use crate::experiment::{progress, OutDir};
use crate::report_viewcells::ViewCellPlan;
use crate::scenes;
use crate::viewcells::{run, ViewCellSetup};
use crate::viewcells_geometry::study;
use std::fmt::Write as _;
use vislab_culling::pvs::render_cost::RenderCostModel;

/// The rotation of the study's office, as in the thesis.
const DEGREES: f32 = 30.0;

/// Runs the study on the rotated office at the plan's scale; returns the HTML.
pub fn geometry_section(out: &OutDir, plan: &ViewCellPlan, model: RenderCostModel) -> Result<String> {
    let mut s = scenes::load("office", plan.scale, 1)?;
    scenes::rotate(&mut s, DEGREES);
    let setup = ViewCellSetup {
        methods: vec!["avs".into()],
        ..ViewCellSetup::new(&s, plan.samples, plan.eval_samples, plan.cells, plan.cells, model)
    };
    let sub = "viewcells_office_rotated";
    let dir = OutDir::create(&out.root().join(sub), true)?;
    let bar = progress(0, "geometry-aligned planes");
    let r = run(&setup, &|step| bar.set_message(step.to_string()))?;
    let g = study(&dir, &setup, &r)?;
    bar.finish_and_clear();
    let command = format!(
        "vislab viewcells --scene office --rotate {DEGREES} --scale {} --samples {} --eval-samples {} --cells {} --elementary {} --methods avs --geometry-study --out DIR",
        plan.scale.name(),
        plan.samples,
        plan.eval_samples,
        plan.cells,
        plan.cells
    );
    let mut html = format!(
        "<h3>Geometry-aligned planes: the office rotated by {DEGREES}° (3.4.5.5)</h3>\n<p><code>{command}</code> — raw data: <a href=\"{sub}/geometry_planes.csv\">geometry_planes.csv</a>. \
AV-S with axis-aligned planes only against AV-S that also tries {} planes of the largest polygons cutting each cell (a random subset above that, as in the thesis); \
such cells are convex polytopes. AV-S took {:.1} s and {:.1} s.</p>\n<table><tr><th>cells</th><th>axis-aligned (µs)</th><th>geometry-aligned (µs)</th><th>ratio</th></tr>\n",
        g.planes, g.axis_s, g.geometry_s
    );
    for &(n, a, b) in &g.points {
        let _ = writeln!(html, "<tr><td>{n}</td><td>{a:.1}</td><td>{b:.1}</td><td>{:.3}</td></tr>", a / b);
    }
    html += "</table>\n";
    // One cell is the whole view space either way.
    let ratios: Vec<f64> = g.points.iter().filter(|p| p.0 > 1).map(|&(_, a, b)| a / b).collect();
    let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
    let claims = [
        (
            "geometry-aligned planes lower the render cost of a non-axis-aligned scene",
            format!("ratio {lo:.3} to {hi:.3}"),
            lo > 1.0,
        ),
        ("their benefit is 4–15% (ratio 1.04–1.15)", format!("ratio {lo:.3} to {hi:.3}"), lo >= 1.04 && hi <= 1.15),
        (
            "they cost more construction time",
            format!("{:.1} s against {:.1} s", g.geometry_s, g.axis_s),
            g.geometry_s > g.axis_s,
        ),
    ];
    html += &crate::report::claims_table(&claims);
    let _ = writeln!(
        html,
        "<figure><img src=\"{sub}/geometry_planes.svg\" alt=\"geometry-aligned planes\" width=\"520\"><figcaption>Render cost of axis-aligned AV-S relative to AV-S with geometry-aligned planes \
(above 1: the geometry-aligned planes help; fig. 3.11 right).<br><code>{command}</code></figcaption></figure>"
    );
    Ok(html)
}
