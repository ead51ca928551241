//! The view cell experiment (`vislab viewcells`, thesis 3.4.5): global visibility sampling,
//! then AV-S, AV-M and the baselines at equal cell counts, each judged by its expected
//! render cost with separate evaluation samples.

use crate::charts::{self, Chart, Series};
use crate::error::{Error, Result};
use crate::experiment::OutDir;
use crate::scenes::LoadedScene;
use serde_json::{json, Map};
use std::time::Instant;
use vislab_culling::pvs::auto_bsp;
use vislab_culling::pvs::avm::{self, MergeHistory};
use vislab_culling::pvs::avs::{self, AvsParams};
use vislab_culling::pvs::bsp::{ObjectInfo, ViewCells};
use vislab_culling::pvs::geometry_planes::{self, GeometryPlane};
use vislab_culling::pvs::kd::{self, KdParams, Order};
use vislab_culling::pvs::render_cost::RenderCostModel;
use vislab_culling::pvs::sampling::{Distribution, SceneRays, Segment};
use vislab_raster::Aabb;

/// The construction methods, by their names in the thesis.
pub const METHODS: [&str; 6] = ["avs", "avm", "kd-casm", "kd-lasm", "kd-vt", "bsp"];

/// Everything one run needs.
pub struct ViewCellSetup<'a> {
    pub scene: &'a LoadedScene,
    pub view_space: Aabb,
    pub samples: u32,
    pub eval_samples: u32,
    pub cells: usize,
    /// Elementary cells AV-M merges from (made by AV-S).
    pub elementary: usize,
    pub methods: Vec<String>,
    pub distribution: Distribution,
    pub model: RenderCostModel,
    /// KD-VT's PVS termination threshold (entries).
    pub vt_threshold: usize,
    /// Geometry-aligned planes AV-S tries per cell (0: axis-aligned planes only).
    pub geometry_planes: usize,
}

impl<'a> ViewCellSetup<'a> {
    /// Every method on the scene's whole view space from a sample mixture, KD-VT's
    /// threshold 50; the options of `vislab viewcells` change what they name.
    pub fn new(
        scene: &'a LoadedScene,
        samples: u32,
        eval_samples: u32,
        cells: usize,
        elementary: usize,
        model: RenderCostModel,
    ) -> ViewCellSetup<'a> {
        ViewCellSetup {
            scene,
            view_space: default_view_space(scene),
            samples,
            eval_samples,
            cells,
            elementary,
            methods: METHODS.iter().map(|m| m.to_string()).collect(),
            distribution: Distribution::Mixture,
            model,
            vt_threshold: 50,
            geometry_planes: 0,
        }
    }
}

/// One method's result.
pub struct MethodResult {
    pub name: String,
    pub cells: usize,
    pub render_cost: f64,
    pub build_s: f64,
    pub memory_bytes: u64,
    /// (cells, render cost with evaluation samples) along the construction.
    pub curve: Vec<(usize, f64)>,
}

/// The render cost model of the view cell experiments: the profile's draw, triangle and
/// fragment costs on the walkthroughs' 1024×768 screen with a 60° vertical field of view.
pub fn cost_model(profile: &vislab_raster::device::CostProfile) -> RenderCostModel {
    RenderCostModel::from_profile(profile, 1024, 768, 60f32.to_radians())
}

/// The view space of a scene: its bounds at frame 0 (interiors of solids are excluded by
/// the sampling's empty-space detection).
pub fn default_view_space(s: &LoadedScene) -> Aabb {
    s.scene.bounds(0)
}

/// What the cost model needs of each object of the scene (at frame 0).
pub fn objects(s: &LoadedScene) -> Vec<ObjectInfo> {
    s.scene
        .objects
        .iter()
        .map(|o| ObjectInfo { triangles: o.mesh.triangle_count() as u64, bounds: o.bounds(0) })
        .collect()
}

/// Checks the parameters; errors name the option.
pub fn validate(setup: &ViewCellSetup<'_>) -> Result<()> {
    if setup.samples == 0 {
        return Err(Error::new("--samples 0", "need at least one construction sample"));
    }
    if setup.eval_samples == 0 {
        return Err(Error::new("--eval-samples 0", "need at least one evaluation sample"));
    }
    if setup.cells == 0 {
        return Err(Error::new("--cells 0", "need at least one view cell"));
    }
    // AV-S subdivides to the larger of the two counts (AV-M merges from there); a limit of
    // one cell per sample only stops counts no sampling could inform.
    let (option, most) =
        if setup.cells >= setup.elementary { ("--cells", setup.cells) } else { ("--elementary", setup.elementary) };
    if most > setup.samples as usize {
        return Err(Error::new(
            format!("{option} {most}"),
            format!("more view cells than construction samples ({}): at most one cell per sample", setup.samples),
        ));
    }
    if setup.scene.scene.triangle_count() == 0 {
        return Err(Error::new(format!("--scene {}", setup.scene.scene.name), "the scene has no triangles"));
    }
    let e = setup.view_space.max - setup.view_space.min;
    if !(e.min_element() > 0.0 && e.is_finite()) {
        return Err(Error::new("view space", format!("degenerate box {:?}", setup.view_space)));
    }
    for m in &setup.methods {
        if !METHODS.contains(&m.as_str()) {
            return Err(Error::new(
                format!("--methods {m}"),
                format!("unknown method (expected {})", METHODS.join(", ")),
            ));
        }
    }
    Ok(())
}

/// The sampling distribution named by `--distribution`.
pub fn distribution(name: &str) -> Result<Distribution> {
    Distribution::parse(name).ok_or_else(|| {
        Error::new(
            format!("--distribution {name}"),
            "unknown distribution (expected point-direction, two-point, object-surface or mixture)",
        )
    })
}

/// Refuses sample counts whose visibility segments alone (construction and evaluation
/// samples are kept whole, one segment or more each) would take more than `limit` bytes.
pub fn check_sample_memory(samples: u32, eval_samples: u32, limit: u64) -> Result<()> {
    let bytes = (samples as u64 + eval_samples as u64) * std::mem::size_of::<Segment>() as u64;
    let input = format!("--samples {samples} --eval-samples {eval_samples}");
    crate::render::check_memory(input, "their visibility segments alone", bytes, limit)
}

/// Cell counts along each method's curve: halvings of the target down to 1/32 of it.
fn counts(cells: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..6).map(|k| (cells >> k).max(1)).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// A run's results, AV-M's elementary cells and merge history, and the timings of thesis
/// table 3.1 (construction and evaluation sampling, AV-S to the elementary cells, merging).
pub struct ViewCellRun {
    pub results: Vec<MethodResult>,
    pub segments: Vec<vislab_culling::pvs::sampling::Segment>,
    pub eval: Vec<vislab_culling::pvs::sampling::Segment>,
    pub elementary: ViewCells,
    pub history: MergeHistory,
    pub sampling_s: f64,
    pub subdivision_s: f64,
    pub merging_s: f64,
}

/// Runs every method; `progress` names each step as it starts.
pub fn run(setup: &ViewCellSetup<'_>, progress: &dyn Fn(&str)) -> Result<ViewCellRun> {
    validate(setup)?;
    progress("sampling");
    let t = Instant::now();
    let rays = SceneRays::new(&setup.scene.scene, 0);
    let vs = setup.view_space;
    let (segments, eval) = sample(&rays, setup.distribution, &vs, setup.samples, setup.eval_samples);
    let sampling_s = t.elapsed().as_secs_f64();
    let objects = objects(setup.scene);
    let model = &setup.model;
    let mut results = vec![];
    let curve_of = |vc: &ViewCells| prefix_curve(vc, setup.cells, &eval, &objects, model);
    let finish = |name: &str, vc: &ViewCells, build_s: f64| MethodResult {
        name: name.to_string(),
        cells: vc.cell_count(),
        render_cost: vc.render_cost(&eval, &objects, model),
        build_s: sampling_s + build_s,
        memory_bytes: vc.memory_bytes(),
        curve: curve_of(vc),
    };
    // AV-S to the elementary count: AV-M merges those; AV-S itself is cut at `cells`.
    progress("avs");
    let t = Instant::now();
    let avs_params = AvsParams {
        max_cells: setup.elementary.max(setup.cells),
        geometry_planes: setup.geometry_planes,
        ..AvsParams::default()
    };
    let planes = scene_planes(setup);
    let elementary = avs::subdivide_with_planes(vs, &segments, &objects, model, &avs_params, &planes);
    let avs_s = t.elapsed().as_secs_f64();
    progress("avm");
    let t = Instant::now();
    let history = avm::merge(&elementary, &objects, model);
    let avm_s = t.elapsed().as_secs_f64();
    for name in &setup.methods {
        progress(name);
        let t = Instant::now();
        let r = match name.as_str() {
            "avs" => {
                let params = AvsParams { max_cells: setup.cells, ..avs_params };
                let cut = avs::subdivide_with_planes(vs, &segments, &objects, model, &params, &planes);
                finish("avs", &cut, t.elapsed().as_secs_f64())
            }
            "avm" => {
                let leaves = &history.leaf_nodes;
                let at =
                    |n: usize| elementary.grouped_render_cost(leaves, &history.partition(n), &eval, &objects, model);
                let groups = history.partition(setup.cells);
                let cells = groups.iter().copied().max().map_or(0, |g| g + 1);
                MethodResult {
                    name: "avm".into(),
                    cells,
                    render_cost: at(setup.cells),
                    build_s: sampling_s + avs_s + avm_s,
                    memory_bytes: merged_memory(&elementary, leaves, &groups),
                    curve: counts(setup.cells).into_iter().map(|n| (n, at(n))).collect(),
                }
            }
            "kd-casm" => finish(
                name,
                &kd::subdivide(vs, &segments, &objects, model, &KdParams::casm(setup.cells)),
                t.elapsed().as_secs_f64(),
            ),
            "kd-lasm" => finish(
                name,
                &kd::subdivide(vs, &segments, &objects, model, &KdParams::lasm(setup.cells)),
                t.elapsed().as_secs_f64(),
            ),
            "kd-vt" => {
                let p = KdParams::vt(setup.cells, setup.vt_threshold, Order::DepthFirst);
                finish(name, &kd::subdivide(vs, &segments, &objects, model, &p), t.elapsed().as_secs_f64())
            }
            "bsp" => {
                let polygons = auto_bsp::polygons(&setup.scene.scene, 0);
                let vc = auto_bsp::subdivide(vs, &polygons, &segments, &objects, model, setup.cells);
                finish(name, &vc, t.elapsed().as_secs_f64())
            }
            _ => unreachable!("validated"),
        };
        results.push(r);
    }
    Ok(ViewCellRun { results, segments, eval, elementary, history, sampling_s, subdivision_s: avs_s, merging_s: avm_s })
}

/// The candidates for geometry-aligned planes: the planes with the most polygon area,
/// none when the setup asks for none.
fn scene_planes(setup: &ViewCellSetup<'_>) -> Vec<GeometryPlane> {
    if setup.geometry_planes == 0 {
        return vec![];
    }
    geometry_planes::from_scene(&setup.scene.scene, 0, GEOMETRY_PLANE_POOL)
}

/// How many of the scene's largest planes AV-S considers at all.
pub const GEOMETRY_PLANE_POOL: usize = 4096;

/// c_r with `eval` along a construction: the partitions after its first splits, at the
/// cell counts of the curves.
pub(crate) fn prefix_curve(
    vc: &ViewCells,
    cells: usize,
    eval: &[vislab_culling::pvs::sampling::Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
) -> Vec<(usize, f64)> {
    counts(cells)
        .into_iter()
        .filter(|&n| n <= vc.split_order.len() + 1)
        .map(|n| {
            let (leaves, groups) = vc.prefix(n - 1);
            (n, vc.grouped_render_cost(&leaves, &groups, eval, objects, model))
        })
        .collect()
}

/// The PVS of each group of leaves (`groups[k]` for `leaves[k]`): the sorted union of
/// its leaves' construction PVSs.
fn group_pvs(cells: &ViewCells, leaves: &[usize], groups: &[usize]) -> Vec<Vec<u32>> {
    let n = groups.iter().copied().max().map_or(0, |g| g + 1);
    let mut pvs: Vec<Vec<u32>> = vec![vec![]; n];
    for (&l, &g) in leaves.iter().zip(groups) {
        if let Some(c) = cells.leaf(l) {
            pvs[g].extend(&c.pvs);
        }
    }
    for p in &mut pvs {
        p.sort_unstable();
        p.dedup();
    }
    pvs
}

/// PVS storage of a merged partition: 4 bytes per entry of each merged cell's PVS.
fn merged_memory(cells: &ViewCells, leaves: &[usize], groups: &[usize]) -> u64 {
    group_pvs(cells, leaves, groups).iter().map(|p| 4 * p.len() as u64).sum()
}

/// Writes summary.json, render_cost.csv and the charts.
pub fn write_outputs(out: &OutDir, setup: &ViewCellSetup<'_>, run: &ViewCellRun) -> Result<()> {
    let results = &run.results;
    out.write_json(
        "timings.json",
        &json!({
            "sampling_s": run.sampling_s,
            "subdivision_s": run.subdivision_s,
            "elementary_cells": run.elementary.cell_count(),
            "merging_s": run.merging_s,
            "hierarchy_pvs_entries": run.history.initial_entries,
            "hierarchy_compressed_entries": run.history.compressed_entries(&run.elementary),
        }),
    )?;
    let mut methods = Map::new();
    for r in results {
        methods.insert(
            r.name.clone(),
            json!({"cells": r.cells, "render_cost": r.render_cost, "build_s": r.build_s, "memory_bytes": r.memory_bytes}),
        );
    }
    let summary = json!({
        "scene": setup.scene.scene.name,
        "samples": setup.samples,
        "eval_samples": setup.eval_samples,
        "methods": methods,
    });
    out.write_json("summary.json", &summary)?;
    let rows: Vec<Vec<String>> = results
        .iter()
        .flat_map(|r| r.curve.iter().map(|(n, c)| vec![r.name.clone(), n.to_string(), format!("{c:.4}")]))
        .collect();
    out.write_csv("render_cost.csv", &["method", "cells", "render_cost_us"], &rows)?;
    let title = format!("{}: expected render cost against view cells (fig. 3.8)", setup.scene.scene.name);
    let series: Vec<Series> = results
        .iter()
        .map(|r| Series { label: r.name.clone(), points: r.curve.iter().map(|&(n, c)| (n as f64, c)).collect() })
        .collect();
    charts::save(
        out,
        "render_cost",
        &Chart::Line {
            title,
            x_label: "view cells".into(),
            y_label: "expected render cost (µs)".into(),
            series: series.clone(),
        },
    )?;
    if let Some(avm) = results.iter().find(|r| r.name == "avm") {
        let ratio: Vec<Series> = series
            .iter()
            .map(|s| Series {
                label: s.label.clone(),
                points: s
                    .points
                    .iter()
                    .filter_map(|&(n, c)| avm.curve.iter().find(|p| p.0 as f64 == n).map(|p| (n, c / p.1)))
                    .collect(),
            })
            .collect();
        charts::save(
            out,
            "render_cost_ratio",
            &Chart::Line {
                title: format!("{}: render cost relative to AV-M (fig. 3.8)", setup.scene.scene.name),
                x_label: "view cells".into(),
                y_label: "render cost / AV-M's".into(),
                series: ratio,
            },
        )?;
    }
    Ok(())
}

/// The studies of thesis 3.4.5: stability over construction sample counts (fig. 3.7), the
/// render cost over volume histogram of AV-M and breadth-first KD-VT (fig. 3.10), and
/// merging applied to a KD-VT subdivision (fig. 3.11 left). Writes studies.csv and charts.
pub fn run_studies(out: &OutDir, setup: &ViewCellSetup<'_>, run: &ViewCellRun, progress: &dyn Fn(&str)) -> Result<()> {
    let rays = SceneRays::new(&setup.scene.scene, 0);
    let objects = objects(setup.scene);
    let (vs, model) = (setup.view_space, &setup.model);
    let curve = |cells: &ViewCells, h: &MergeHistory| -> Vec<(f64, f64)> {
        counts(setup.cells)
            .into_iter()
            .map(|n| (n as f64, cells.grouped_render_cost(&h.leaf_nodes, &h.partition(n), &run.eval, &objects, model)))
            .collect()
    };
    let mut rows = vec![];
    let mut stability = vec![];
    let mut pvs_error = vec![];
    let mut sample_counts = vec![50_000u32.min(setup.samples), 200_000u32.min(setup.samples), setup.samples];
    sample_counts.dedup();
    for n in sample_counts {
        progress(&format!("stability {n}"));
        let segs = rays.samples(setup.distribution, &vs, 0, n);
        let params = AvsParams { max_cells: setup.elementary.max(setup.cells), ..AvsParams::default() };
        let cells = avs::subdivide(vs, &segs, &objects, model, &params);
        let history = avm::merge(&cells, &objects, model);
        let points = curve(&cells, &history);
        rows.extend(
            points
                .iter()
                .map(|&(c, r)| vec!["stability".into(), format!("avm {n} samples"), c.to_string(), format!("{r:.4}")]),
        );
        stability.push(Series { label: format!("AV-M, {n} samples"), points });
        progress(&format!("PVS rendering {n}"));
        let wrong = pvs_wrong_pixels(setup, &pvs_cells(setup.scene, &cells, &history, setup.cells))?;
        rows.push(vec!["pvs_error".into(), "wrong pixels %".into(), n.to_string(), format!("{wrong:.4}")]);
        pvs_error.push((n as f64, wrong));
    }
    let name = &setup.scene.scene.name;
    charts::save(
        out,
        "stability",
        &Chart::Line {
            title: format!("{name}: AV-M with different construction sample counts (fig. 3.7)"),
            x_label: "view cells".into(),
            y_label: "expected render cost (µs)".into(),
            series: stability,
        },
    )?;
    charts::save(
        out,
        "pvs_error",
        &Chart::Line {
            title: format!("{name}: PVS rendering along {}: wrong pixels against construction samples", PVS_WALK.0),
            x_label: "construction samples".into(),
            y_label: "wrong pixels (% of all pixels)".into(),
            series: vec![Series { label: format!("AV-M, {} cells", setup.cells), points: pvs_error }],
        },
    )?;
    progress("histogram");
    let total = vislab_culling::pvs::render_cost::volume(&vs);
    let weighted = |costs: Vec<(f64, f64)>| costs.into_iter().map(|(v, r)| (r, v / total)).collect::<Vec<_>>();
    let avm_costs = weighted(run.elementary.grouped_costs(
        &run.history.leaf_nodes,
        &run.history.partition(setup.cells),
        &run.eval,
        &objects,
        model,
    ));
    let vt_bf = kd::subdivide(
        vs,
        &run.segments,
        &objects,
        model,
        &KdParams::vt(setup.cells, setup.vt_threshold, Order::BreadthFirst),
    );
    let leaves = vt_bf.leaf_nodes();
    let identity: Vec<usize> = (0..leaves.len()).collect();
    let vt_costs = weighted(vt_bf.grouped_costs(&leaves, &identity, &run.eval, &objects, model));
    for (m, c) in [("avm", &avm_costs), ("kd-vt-bf", &vt_costs)] {
        rows.extend(
            c.iter().map(|&(r, w)| vec!["histogram".into(), m.to_string(), format!("{w:.6}"), format!("{r:.4}")]),
        );
    }
    charts::save(
        out,
        "cost_histogram",
        &Chart::WeightedHistogram {
            title: format!("{name}: render cost over view space volume, {} cells (fig. 3.10)", setup.cells),
            x_label: "render cost of the view cell (µs)".into(),
            y_label: "share of view space volume".into(),
            series: vec![("AV-M".into(), avm_costs), ("KD-VT breadth-first".into(), vt_costs)],
            bins: 30,
        },
    )?;
    progress("kd-vt merging");
    let vt_elem = kd::subdivide(
        vs,
        &run.segments,
        &objects,
        model,
        &KdParams::vt(setup.elementary, setup.vt_threshold, Order::BreadthFirst),
    );
    let vt_merged = curve(&vt_elem, &avm::merge(&vt_elem, &objects, model));
    let vt_plain: Vec<(f64, f64)> =
        prefix_curve(&vt_bf, setup.cells, &run.eval, &objects, model).into_iter().map(|(n, c)| (n as f64, c)).collect();
    let avm_curve = curve(&run.elementary, &run.history);
    for (m, c) in [("kd-vt-bf", &vt_plain), ("kd-vt-bf merged", &vt_merged), ("avm", &avm_curve)] {
        rows.extend(
            c.iter().map(|&(n, r)| vec!["kdvt_merging".into(), m.to_string(), n.to_string(), format!("{r:.4}")]),
        );
    }
    charts::save(
        out,
        "kdvt_merging",
        &Chart::Line {
            title: format!("{name}: merging applied to a KD-VT subdivision (fig. 3.11 left)"),
            x_label: "view cells".into(),
            y_label: "expected render cost (µs)".into(),
            series: vec![
                Series { label: "KD-VT breadth-first".into(), points: vt_plain },
                Series { label: "KD-VT + merging".into(), points: vt_merged },
                Series { label: "AV-M".into(), points: avm_curve },
            ],
        },
    )?;
    out.write_csv("studies.csv", &["study", "series", "x", "render_cost_us"], &rows)?;
    Ok(())
}

/// The walkthrough frames and resolution of the PVS error study.
const PVS_WALK: (&str, u32, u32, u32) = ("the first walkthrough", 60, 320, 240);

/// Renders the scene's first walkthrough with PVS rendering from `cells` on the simulated
/// device; returns the share of wrong pixels (against the full render) in percent.
fn pvs_wrong_pixels(setup: &ViewCellSetup<'_>, cells: &vislab_culling::pvs::file::PvsCells) -> Result<f64> {
    let s = setup.scene;
    let path = s.paths.first().cloned().ok_or_else(|| Error::new(&s.scene.name, "the scene has no walkthrough"))?;
    let (_, frames, width, height) = PVS_WALK;
    let cull = crate::cull::Setup {
        scene: s,
        frames: frames.min(path.frames),
        path,
        profile: crate::profiles::load("gf8800")?,
        width,
        height,
        shader_mode: vislab_raster::device::ShaderMode::Materials,
        hierarchy: vislab_culling::HierarchyParams::default(),
    };
    let spec = crate::cull::Algorithm::Pvs(std::sync::Arc::new(cells.clone()));
    let (rows, _) = crate::cull::run(&cull, &[spec], None, &indicatif::ProgressBar::hidden())?;
    let wrong: u64 = rows[0].iter().map(|r| r.wrong_pixels).sum();
    Ok(100.0 * wrong as f64 / (rows[0].len().max(1) as f64 * width as f64 * height as f64))
}

/// AV-M's `count` cells as a view cell file: every elementary box with its merged cell,
/// and each merged cell's PVS from the construction samples.
pub fn pvs_cells(
    s: &LoadedScene,
    cells: &ViewCells,
    history: &MergeHistory,
    count: usize,
) -> vislab_culling::pvs::file::PvsCells {
    let groups = history.partition(count);
    let pvs = group_pvs(cells, &history.leaf_nodes, &groups);
    let leaves: Vec<_> =
        history.leaf_nodes.iter().zip(&groups).filter_map(|(&leaf, &g)| cells.leaf(leaf).map(|c| (g, c))).collect();
    let boxes = leaves.iter().map(|&(g, c)| (g as u32, c.bounds)).collect();
    let cuts = leaves.iter().enumerate().flat_map(|(k, (_, c))| c.cuts.iter().map(move |&p| (k, p))).collect();
    vislab_culling::pvs::file::PvsCells { scene: s.scene.name.clone(), hash: s.scene.geometry_hash(), boxes, cuts, pvs }
}

/// A horizontal cut through AV-M's `count` view cells at height `y` (fig. 3.3, 3.6): each
/// cell coloured by its render cost r(PVS) from the construction samples, from blue
/// (cheapest) to yellow (most expensive); boundaries black.
pub fn cut_image(
    cells: &ViewCells,
    history: &MergeHistory,
    objects: &[ObjectInfo],
    model: &RenderCostModel,
    count: usize,
    y: f32,
    width: u32,
) -> (u32, u32, Vec<[u8; 3]>) {
    let vs = cells.view_space;
    let groups = history.partition(count);
    let mut group_of_node = vec![usize::MAX; cells.nodes.len()];
    for (&n, &g) in history.leaf_nodes.iter().zip(&groups) {
        group_of_node[n] = g;
    }
    let pvs = group_pvs(cells, &history.leaf_nodes, &groups);
    let mut bounds: Vec<Option<Aabb>> = vec![None; pvs.len()];
    for (&n, &g) in history.leaf_nodes.iter().zip(&groups) {
        if let Some(c) = cells.leaf(n) {
            bounds[g] = Some(
                bounds[g].map_or(c.bounds, |b| Aabb { min: b.min.min(c.bounds.min), max: b.max.max(c.bounds.max) }),
            );
        }
    }
    let cost: Vec<f64> = pvs
        .iter()
        .zip(&bounds)
        .map(|(p, b)| {
            let b = b.unwrap_or(vs);
            p.iter().map(|&o| vislab_culling::pvs::bsp::object_cost(objects, o, model, &b)).sum()
        })
        .collect();
    cost_cut(&vs, y, width, |p| Some(group_of_node[cells.locate(p)]).filter(|&g| g != usize::MAX), &cost)
}

/// A horizontal cut at height `y` through view cells, `width` pixels across the view
/// space: each cell (`locate` gives it for a point) coloured from blue (lowest render
/// cost) to yellow (highest), cell borders black.
pub fn cost_cut(
    vs: &Aabb,
    y: f32,
    width: u32,
    locate: impl Fn(glam::Vec3) -> Option<usize>,
    cost: &[f64],
) -> (u32, u32, Vec<[u8; 3]>) {
    let e = vs.max - vs.min;
    let height = ((width as f32 * e.z / e.x).round() as u32).clamp(1, 4096);
    let (lo, hi) = cost.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &c| (a.min(c), b.max(c)));
    let at = |px: u32, pz: u32| {
        let p = glam::Vec3::new(
            vs.min.x + (px as f32 + 0.5) / width as f32 * e.x,
            y,
            vs.min.z + (pz as f32 + 0.5) / height as f32 * e.z,
        );
        locate(p)
    };
    let mut pixels = Vec::with_capacity((width * height) as usize);
    for pz in 0..height {
        for px in 0..width {
            let g = at(px, pz);
            let edge = (px + 1 < width && at(px + 1, pz) != g) || (pz + 1 < height && at(px, pz + 1) != g);
            let Some(g) = g.filter(|_| !edge) else {
                pixels.push([0, 0, 0]);
                continue;
            };
            let t = ((cost.get(g).copied().unwrap_or(lo) - lo) / (hi - lo).max(1e-9)) as f32;
            pixels.push([(30.0 + 225.0 * t) as u8, (60.0 + 160.0 * t) as u8, (200.0 * (1.0 - t)) as u8]);
        }
    }
    (width, height, pixels)
}

/// `samples` construction segments and `eval_samples` evaluation segments; the evaluation
/// samples continue the sequence, so none is a construction sample.
pub fn sample(
    rays: &SceneRays,
    distribution: Distribution,
    view_space: &Aabb,
    samples: u32,
    eval_samples: u32,
) -> (Vec<Segment>, Vec<Segment>) {
    (rays.samples(distribution, view_space, 0, samples), rays.samples(distribution, view_space, samples, eval_samples))
}
