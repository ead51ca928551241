//! The geometry-aligned planes study (thesis 3.4.5.5, fig. 3.11 right): AV-S with
//! axis-aligned planes only against AV-S that also tries the planes of the scene's
//! largest polygons, both judged with the same evaluation samples. Meant for a scene
//! whose walls are not axis-aligned (`--scene office --rotate 30`).

use crate::charts::{self, Chart, Series};
use crate::error::Result;
use crate::experiment::OutDir;
use crate::viewcells::{objects, prefix_curve, ViewCellRun, ViewCellSetup, GEOMETRY_PLANE_POOL};
use std::time::Instant;
use vislab_culling::pvs::avs::{self, AvsParams};
use vislab_culling::pvs::geometry_planes;

/// Geometry-aligned planes tried per cell when the setup names none (the thesis' 150).
pub const DEFAULT_PLANES: usize = 150;

/// The study's result: render costs along the cell counts and both build times.
pub struct GeometryStudy {
    pub planes: usize,
    /// (cells, axis-aligned only, with geometry-aligned planes), µs.
    pub points: Vec<(usize, f64, f64)>,
    pub axis_s: f64,
    pub geometry_s: f64,
}

/// Runs both AV-S variants to `setup.cells` on the run's construction segments and
/// writes `geometry_planes.csv` and the chart `geometry_planes` (the ratio of the
/// axis-aligned render cost to the geometry-aligned one, fig. 3.11 right).
pub fn study(out: &OutDir, setup: &ViewCellSetup<'_>, run: &ViewCellRun) -> Result<GeometryStudy> {
    let planes = if setup.geometry_planes > 0 { setup.geometry_planes } else { DEFAULT_PLANES };
    let objects = objects(setup.scene);
    let (vs, model) = (setup.view_space, &setup.model);
    let candidates = geometry_planes::from_scene(&setup.scene.scene, 0, GEOMETRY_PLANE_POOL);
    let build = |k: usize| {
        let t = Instant::now();
        let params = AvsParams { max_cells: setup.cells, geometry_planes: k, ..AvsParams::default() };
        let cells = avs::subdivide_with_planes(vs, &run.segments, &objects, model, &params, &candidates);
        let s = t.elapsed().as_secs_f64();
        (prefix_curve(&cells, setup.cells, &run.eval, &objects, model), s)
    };
    let ((axis, axis_s), (geometric, geometry_s)) = (build(0), build(planes));
    // Cell counts both constructions reached.
    let points: Vec<(usize, f64, f64)> =
        axis.iter().filter_map(|&(n, a)| geometric.iter().find(|g| g.0 == n).map(|&(_, g)| (n, a, g))).collect();
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|&(n, a, g)| vec![n.to_string(), format!("{a:.4}"), format!("{g:.4}"), format!("{:.4}", a / g)])
        .collect();
    out.write_csv("geometry_planes.csv", &["cells", "axis_aligned_us", "geometry_aligned_us", "ratio"], &rows)?;
    let name = &setup.scene.scene.name;
    charts::save(
        out,
        "geometry_planes",
        &Chart::Line {
            title: format!("{name}: axis-aligned over geometry-aligned AV-S (fig. 3.11 right)"),
            x_label: "view cells".into(),
            y_label: "render cost ratio (axis-aligned / geometry-aligned)".into(),
            series: vec![Series {
                label: "axis-aligned only".into(),
                points: points.iter().map(|&(n, a, g)| (n as f64, a / g)).collect(),
            }],
        },
    )?;
    Ok(GeometryStudy { planes, points, axis_s, geometry_s })
}
