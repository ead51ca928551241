//! Golden figures: what the simulated device counts and clocks for every culling algorithm
//! over canonical walkthroughs, the AO error of every estimator, and the render cost of
//! every view cell construction and of the interleaved subdivision against its sequential
//! baselines, all at tiny scale, kept in `golden/figures.json` beside the golden images.
//! Their clocks are virtual (the device's, AO's modelled time) and their random numbers
//! seeded, so on one platform every run gives the same figures: a change to an algorithm,
//! the cost model or the rasterizer that moves any of them shows here, figure by figure,
//! before it shows in a report. `vislab golden --bless` rewrites them with the images —
//! never done automatically.

use crate::ao_experiment::{AoSetup, Method, Timing};
use crate::cull::{run, Algorithm, FrameRow, Setup};
use crate::error::{Error, Result};
use crate::scenes::{self, Scale};
use crate::subdivide::SubdivideSetup;
use crate::viewcells::ViewCellSetup;
use serde_json::{json, Map, Value};
use std::path::Path;
use vislab_ao::{Blur, TssaoParams};
use vislab_culling::pvs::render_cost::RenderCostModel;
use vislab_culling::HierarchyParams;
use vislab_raster::device::ShaderMode;

/// The culling walkthroughs: scene and path.
pub const WALKS: [(&str, &str); 3] =
    [("city", "city/street"), ("powerplant", "powerplant/walk"), ("office", "office/walk")];

/// Frames of each culling walkthrough, image size and cost profile.
pub const FRAMES: u32 = 60;
pub const WIDTH: u32 = 160;
pub const HEIGHT: u32 = 120;
pub const PROFILE: &str = "gf8800";

/// The AO walkthrough (the scene with animated objects), its frames and methods.
pub const AO_WALK: (&str, &str) = ("cathedral", "cathedral/orbit");
pub const AO_FRAMES: u32 = 16;
pub const AO_METHODS: [&str; 5] = ["ssao-crytek", "ssao-fc", "ssao-ritschel", "hbao", "tssao"];

/// The view cell scene, its construction and evaluation samples, and cell counts.
pub const VIEW_CELL_SCENE: &str = "office";
pub const VIEW_CELL_SAMPLES: u32 = 20_000;
pub const VIEW_CELLS: usize = 32;
pub const ELEMENTARY_CELLS: usize = 128;

/// The subdivision's memory budget (eq. 3.3) on the view cell scene and samples.
pub const SUBDIVISION_BUDGET: u64 = 100 << 10;

/// The file in the golden folder.
pub const FILE: &str = "figures.json";

/// One algorithm's figures over a walkthrough: sums over its frames.
fn sums(rows: &[FrameRow]) -> Value {
    let total = |f: &dyn Fn(&FrameRow) -> u64| rows.iter().map(f).sum::<u64>();
    let ms = |f: &dyn Fn(&FrameRow) -> f64| rows.iter().map(f).sum::<f64>();
    json!({
        "frame_ms": ms(&|r| r.stats.frame_ms),
        "cpu_stall_ms": ms(&|r| r.stats.cpu_stall_ms),
        "gpu_idle_ms": ms(&|r| r.stats.gpu_idle_ms),
        "draw_calls": total(&|r| r.stats.draw_calls),
        "triangles": total(&|r| r.stats.triangles),
        "fragments": total(&|r| r.stats.fragments),
        "queries": total(&|r| r.stats.queries()),
        "query_boxes": total(&|r| r.stats.query_boxes),
        "state_changes": total(&|r| r.stats.state_changes),
        "wasted_queries": total(&|r| r.wasted_queries),
        "rendered_leaves": total(&|r| r.rendered_leaves),
        "false_negative_leaves": total(&|r| r.false_negative_leaves),
        "wrong_pixels": total(&|r| r.wrong_pixels),
    })
}

/// `{path: {algorithm: {figure: value}}}` of the culling walkthroughs.
fn culling() -> Result<Value> {
    let algorithms = Algorithm::NAMES.iter().map(|a| Algorithm::named(a)).collect::<Result<Vec<Algorithm>>>()?;
    let mut walks = Map::new();
    for (scene, path) in WALKS {
        let s = scenes::load(scene, Scale::Tiny, 1)?;
        let setup = Setup {
            path: s.path(path)?,
            scene: &s,
            profile: crate::profiles::load(PROFILE)?,
            width: WIDTH,
            height: HEIGHT,
            frames: FRAMES,
            shader_mode: ShaderMode::Materials,
            hierarchy: HierarchyParams::default(),
        };
        let (rows, _) = run(&setup, &algorithms, None, &indicatif::ProgressBar::hidden())?;
        let per_algorithm = Algorithm::NAMES.iter().zip(&rows).map(|(a, r)| (a.to_string(), sums(r))).collect();
        walks.insert(path.to_string(), Value::Object(per_algorithm));
    }
    Ok(Value::Object(walks))
}

/// `{path: {method: figures}}`: the AO summary's figures of every method (errors against
/// both references, flicker, ghost frames, modelled milliseconds), with TSSAO's table 5.1
/// parameters and cheaper references than `vislab ao`'s.
fn ao() -> Result<Value> {
    let s = scenes::load(AO_WALK.0, Scale::Tiny, 1)?;
    let path = s.path(AO_WALK.1)?;
    let setup = AoSetup {
        scene: &s,
        frames: AO_FRAMES.min(path.frames),
        path,
        width: WIDTH,
        height: HEIGHT,
        methods: AO_METHODS.iter().map(|m| Method::parse(m)).collect::<Result<_>>()?,
        samples: 32,
        blur: Blur::Weak,
        tssao: TssaoParams::default(),
        reference_every: 4,
        raytrace_spp: 64,
        converged_samples: 256,
        half_resolution: false,
        guard_band: 0.0,
        timing: Timing::Modeled,
    };
    setup.validate()?;
    let res = crate::ao_experiment::run(&setup, &|_| {})?;
    Ok(json!({ AO_WALK.1: crate::ao_output::summary(&setup, &res)["methods"] }))
}

/// `{scene: {method: {cells, render_cost, memory_bytes}}}` of every view cell
/// construction (the render cost in µs from the evaluation samples).
fn view_cells() -> Result<Value> {
    let s = scenes::load(VIEW_CELL_SCENE, Scale::Tiny, 1)?;
    let setup =
        ViewCellSetup::new(&s, VIEW_CELL_SAMPLES, VIEW_CELL_SAMPLES, VIEW_CELLS, ELEMENTARY_CELLS, cost_model()?);
    crate::viewcells::validate(&setup)?;
    let run = crate::viewcells::run(&setup, &|_| {})?;
    let methods = run
        .results
        .iter()
        .map(|r| {
            let f = json!({"cells": r.cells, "render_cost": r.render_cost, "memory_bytes": r.memory_bytes});
            (r.name.clone(), f)
        })
        .collect();
    Ok(json!({ VIEW_CELL_SCENE: Value::Object(methods) }))
}

/// `{scene: {method: …}}` of INT and SEQ-k (the scene's two default k) at one memory
/// budget: the state each reports, evaluated with the separate samples.
fn subdivision() -> Result<Value> {
    let s = scenes::load(VIEW_CELL_SCENE, Scale::Tiny, 1)?;
    let setup = SubdivideSetup::new(&s, VIEW_CELL_SAMPLES, VIEW_CELL_SAMPLES, SUBDIVISION_BUDGET, cost_model()?);
    let run = crate::subdivide::run(&setup, &|_| {})?;
    let methods = run
        .methods
        .iter()
        .map(|m| {
            let r = &m.result().eval;
            let f = json!({
                "view_cells": r.view_cells,
                "objects": r.objects,
                "entries": r.entries,
                "memory_bytes": r.memory_bytes,
                "render_cost": r.render_cost,
            });
            (m.method.name(), f)
        })
        .collect();
    Ok(json!({ VIEW_CELL_SCENE: Value::Object(methods) }))
}

/// The render cost model of the view cell figures.
fn cost_model() -> Result<RenderCostModel> {
    Ok(crate::viewcells::cost_model(&crate::profiles::load(PROFILE)?))
}

/// Every figure, freshly run: `{"culling": …, "ao": …, "view_cells": …, "subdivision": …}`.
pub fn figures() -> Result<Value> {
    Ok(json!({"culling": culling()?, "ao": ao()?, "view_cells": view_cells()?, "subdivision": subdivision()?}))
}

/// Writes fresh figures into `dir`, unless they fail [`conservative`].
pub fn bless(dir: &Path) -> Result<()> {
    let v = figures()?;
    conservative(&v)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let file = dir.join(FILE);
    let text = serde_json::to_string_pretty(&v).map_err(|e| Error::new(FILE, e.to_string()))?;
    std::fs::write(&file, text + "\n").map_err(|e| Error::io(&file, e))
}

/// An error where a culling algorithm of `figures` missed a visible leaf or left a wrong
/// pixel: every configuration here is conservative, so such figures are a bug to fix, not a
/// reference to keep.
pub fn conservative(figures: &Value) -> Result<()> {
    for (path, algorithms) in figures["culling"].as_object().into_iter().flatten() {
        for (a, f) in algorithms.as_object().into_iter().flatten() {
            for key in ["wrong_pixels", "false_negative_leaves"] {
                if f[key] != 0 {
                    return Err(Error::new(FILE, format!("{a} on {path} has {} {key}; not blessed", f[key])));
                }
            }
        }
    }
    Ok(())
}

/// A figure that moved: its name (`path/algorithm/figure`), the golden value and the
/// fresh one (`null` where one side lacks it).
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    pub figure: String,
    pub golden: Value,
    pub now: Value,
}

/// The golden figures kept in `dir`.
pub fn read(dir: &Path) -> Result<Value> {
    let file = dir.join(FILE);
    let text = std::fs::read_to_string(&file).map_err(|e| Error::io(&file, e))?;
    serde_json::from_str(&text).map_err(|e| Error::new(file.display().to_string(), e.to_string()))
}

/// Every figure whose fresh value is not exactly its golden one in `dir`.
pub fn compare(dir: &Path) -> Result<Vec<Difference>> {
    let golden = read(dir)?;
    Ok(differences(&golden, &figures()?))
}

/// The leaves of `golden` and `now` (JSON objects nested alike) that differ, named by
/// their keys joined with `/`.
pub fn differences(golden: &Value, now: &Value) -> Vec<Difference> {
    let mut out = vec![];
    differences_under("", golden, now, &mut out);
    out
}

fn differences_under(name: &str, golden: &Value, now: &Value, out: &mut Vec<Difference>) {
    match (golden, now) {
        (Value::Object(g), Value::Object(n)) => {
            for (k, v) in g {
                differences_under(&join(name, k), v, n.get(k).unwrap_or(&Value::Null), out);
            }
            for (k, v) in n.iter().filter(|(k, _)| !g.contains_key(*k)) {
                differences_under(&join(name, k), &Value::Null, v, out);
            }
        }
        _ if golden == now => {}
        _ => out.push(Difference { figure: name.to_string(), golden: golden.clone(), now: now.clone() }),
    }
}

fn join(name: &str, key: &str) -> String {
    if name.is_empty() {
        key.to_string()
    } else {
        format!("{name}/{key}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_name_every_moved_missing_or_added_leaf() {
        let golden = json!({"w": {"a": {"x": 1.5, "y": 2, "gone": 3}}, "old": {"b": 1}});
        let now = json!({"w": {"a": {"x": 1.5, "y": 4, "new": 5}}, "old": {"b": 1}});
        let d = differences(&golden, &now);
        let named: Vec<(&str, Value, Value)> =
            d.iter().map(|d| (d.figure.as_str(), d.golden.clone(), d.now.clone())).collect();
        assert_eq!(
            named,
            [("w/a/y", json!(2), json!(4)), ("w/a/gone", json!(3), Value::Null), ("w/a/new", Value::Null, json!(5))]
        );
        assert!(differences(&golden, &golden).is_empty());
    }

    #[test]
    fn figures_with_a_wrong_pixel_or_a_missed_leaf_are_refused() {
        let clean = json!({"culling": {"w": {"chc": {"wrong_pixels": 0, "false_negative_leaves": 0}}}});
        assert!(conservative(&clean).is_ok());
        for key in ["wrong_pixels", "false_negative_leaves"] {
            let mut bad = clean.clone();
            bad["culling"]["w"]["chc"][key] = json!(3);
            let e = conservative(&bad).unwrap_err().to_string();
            assert!(e.contains(&format!("chc on w has 3 {key}")), "{e}");
        }
    }
}
