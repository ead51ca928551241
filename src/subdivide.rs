//! The interleaved subdivision experiment (`vislab subdivide`, thesis 3.5.6): INT against
//! SEQ-k at one memory budget, every partition judged with separate evaluation samples
//! along its construction (render cost against memory, fig. 3.17).

use crate::error::{Error, Result};
use crate::scenes::LoadedScene;
use std::time::Instant;
use vislab_culling::pvs::avs::AvsParams;
use vislab_culling::pvs::interleaved::{IntParams, Interleaved};
use vislab_culling::pvs::object_space::Triangles;
use vislab_culling::pvs::partition_eval::{dense_ids, evaluate, Evaluation, Partition};
use vislab_culling::pvs::render_cost::RenderCostModel;
use vislab_culling::pvs::sampling::{Distribution, SceneRays, Segment};
use vislab_culling::pvs::seq::Seq;
use vislab_culling::pvs::view_space::ViewTree;
use vislab_raster::Aabb;

/// A subdivision method: INT, or SEQ with k objects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    Int,
    Seq(usize),
}

impl Method {
    /// `int`, or `seq-K` with K a count such as 600, 10k or 1.5k.
    pub fn parse(s: &str) -> Option<Method> {
        if s == "int" {
            return Some(Method::Int);
        }
        let k = s.strip_prefix("seq-")?;
        let (digits, scale) = match k.strip_suffix('k') {
            Some(d) => (d, 1000.0),
            None => (k, 1.0),
        };
        let k = (digits.parse::<f64>().ok()? * scale).round();
        (k >= 1.0 && k <= u32::MAX as f64).then_some(Method::Seq(k as usize))
    }

    pub fn name(&self) -> String {
        match self {
            Method::Int => "int".into(),
            Method::Seq(k) if k % 1000 == 0 => format!("seq-{}k", k / 1000),
            Method::Seq(k) => format!("seq-{k}"),
        }
    }
}

/// Everything one run needs.
pub struct SubdivideSetup<'a> {
    pub scene: &'a LoadedScene,
    pub view_space: Aabb,
    pub samples: u32,
    pub eval_samples: u32,
    pub memory_budget: u64,
    pub methods: Vec<Method>,
    pub distribution: Distribution,
    pub model: RenderCostModel,
    pub params: IntParams,
    /// Evaluated states along each construction.
    pub checkpoints: usize,
}

impl<'a> SubdivideSetup<'a> {
    /// INT against SEQ-k for the scene's two default k, from a sample mixture, with the
    /// defaults of 3.5.5 and 24 evaluated states per method.
    pub fn new(
        scene: &'a LoadedScene,
        samples: u32,
        eval_samples: u32,
        memory_budget: u64,
        model: RenderCostModel,
    ) -> SubdivideSetup<'a> {
        let [k1, k2] = default_seq(scene);
        SubdivideSetup {
            scene,
            view_space: crate::viewcells::default_view_space(scene),
            samples,
            eval_samples,
            memory_budget,
            methods: vec![Method::Int, Method::Seq(k1), Method::Seq(k2)],
            distribution: Distribution::Mixture,
            model,
            params: IntParams { memory_budget, ..IntParams::default() },
            checkpoints: 24,
        }
    }
}

/// SEQ's object counts scaled to the scene: the reference's 10k and 60k objects for its
/// 1M-triangle Vienna, i.e. one object per 100 and per ~17 triangles.
pub fn default_seq(scene: &LoadedScene) -> [usize; 2] {
    let t = scene.scene.triangle_count() as f64;
    let round = |x: f64| ((x / 100.0).round() * 100.0).max(100.0) as usize;
    [round(t / 100.0), round(t * 0.06)]
}

/// One evaluated state of a construction.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub eval: Evaluation,
    /// INT's c_m and c_r as its construction samples saw them (none for SEQ, whose
    /// AV-S keeps its own costs).
    pub construction: Option<(u64, f64)>,
}

/// One method's result.
pub struct MethodRun {
    pub method: Method,
    /// Construction time (sampling excluded, evaluations excluded).
    pub build_s: f64,
    pub points: Vec<Point>,
    /// The point reported: the last whose evaluated memory is within the budget.
    pub chosen: usize,
    /// INT's view cells and objects for the pictures and the view cell file.
    pub cut: Option<CutData>,
}

/// A partition kept for pictures: view cells as boxes with r(PVS) and their PVS in
/// scene objects, and the object of every triangle.
pub struct CutData {
    pub tree: ViewTree,
    /// The dense cell id of each leaf node of `tree`.
    pub cell_of_node: Vec<u32>,
    pub cells: Vec<(Aabb, f64)>,
    pub pvs_scene_objects: Vec<Vec<u32>>,
    pub object_of_triangle: Vec<u32>,
}

impl MethodRun {
    pub fn result(&self) -> &Point {
        &self.points[self.chosen]
    }
}

/// Every method's result.
pub struct SubdivideRun {
    pub sampling_s: f64,
    pub methods: Vec<MethodRun>,
}

/// Refuses settings that cannot give a result.
pub fn validate(setup: &SubdivideSetup<'_>) -> Result<()> {
    let name = &setup.scene.scene.name;
    if setup.scene.scene.triangle_count() == 0 {
        return Err(Error::new(format!("--scene {name}"), "the scene has no triangles"));
    }
    if setup.samples == 0 || setup.eval_samples == 0 {
        return Err(Error::new("--samples/--eval-samples", "must be at least 1"));
    }
    if setup.methods.is_empty() {
        return Err(Error::new("--methods", "no method given"));
    }
    let floor = setup.params.memory.bytes(1, 1, 0);
    if setup.memory_budget <= floor {
        return Err(Error::new("--memory-mb", format!("the budget must exceed {floor} bytes")));
    }
    Ok(())
}

/// Runs every method; `progress` names each step as it starts.
pub fn run(setup: &SubdivideSetup<'_>, progress: &dyn Fn(&str)) -> Result<SubdivideRun> {
    validate(setup)?;
    progress("sampling");
    let t = Instant::now();
    let rays = SceneRays::new(&setup.scene.scene, 0);
    let (segments, eval) =
        crate::viewcells::sample(&rays, setup.distribution, &setup.view_space, setup.samples, setup.eval_samples);
    let tris = Triangles::of_rays(&rays);
    let sampling_s = t.elapsed().as_secs_f64();
    let mut methods = vec![];
    for &m in &setup.methods {
        progress(&m.name());
        methods.push(match m {
            Method::Int => run_int(setup, &segments, &eval, &tris, rays.triangle_objects(), progress),
            Method::Seq(k) => run_seq(setup, k, &segments, &eval, &tris, progress),
        });
    }
    Ok(SubdivideRun { sampling_s, methods })
}

fn point(setup: &SubdivideSetup<'_>, p: &Partition, eval: &[Segment], memory: u64, cost: f64) -> Point {
    let e = evaluate(p, eval, &setup.view_space, &setup.model, &setup.params.memory);
    Point { eval: e, construction: Some((memory, cost)) }
}

fn run_int(
    setup: &SubdivideSetup<'_>,
    segments: &[Segment],
    eval: &[Segment],
    tris: &Triangles,
    scene_object: &[u32],
    progress: &dyn Fn(&str),
) -> MethodRun {
    let t = Instant::now();
    let mut evaluating = 0.0;
    let mut points = vec![];
    let mut cut = None;
    let mut int = Interleaved::new(setup.view_space, segments, tris, &setup.model, setup.params);
    int.run(setup.checkpoints, |s| {
        let t = Instant::now();
        let pr = s.progress();
        let share = 100.0 * pr.memory_bytes as f64 / setup.memory_budget as f64;
        progress(&format!("int: {share:.0}% of the budget, {} view cells, {} objects", pr.view_cells, pr.objects));
        let partition = s.partition();
        let p = point(setup, &partition, eval, pr.memory_bytes, pr.render_cost);
        // Keep the pictures' data of the state that will be reported.
        if points.is_empty() || p.eval.memory_bytes <= setup.memory_budget {
            cut = Some(cut_data(&s.view, &partition, &p.eval, scene_object));
        }
        points.push(p);
        evaluating += t.elapsed().as_secs_f64();
    });
    let build_s = t.elapsed().as_secs_f64() - evaluating;
    let chosen = choose(&points, setup.memory_budget);
    MethodRun { method: Method::Int, build_s, points, chosen, cut }
}

fn run_seq(
    setup: &SubdivideSetup<'_>,
    k: usize,
    segments: &[Segment],
    eval: &[Segment],
    tris: &Triangles,
    progress: &dyn Fn(&str),
) -> MethodRun {
    let name = Method::Seq(k).name();
    progress(&format!("{name}: SAH objects, then AV-S to the budget"));
    let t = Instant::now();
    let avs = AvsParams { max_candidates: setup.params.max_candidates, ..AvsParams::default() };
    let seq =
        Seq::build(setup.view_space, segments, tris, k, &setup.model, setup.params.memory, setup.memory_budget, &avs);
    let build_s = t.elapsed().as_secs_f64();
    progress(&format!("{name}: evaluating {} view cells", seq.cells.cell_count()));
    let splits = seq.splits();
    let steps = setup.checkpoints.max(1);
    let mut counts: Vec<usize> = (0..=steps).map(|i| i * splits / steps).collect();
    counts.dedup();
    let points: Vec<Point> = counts
        .iter()
        .map(|&n| {
            let p = seq.partition(n);
            let e = evaluate(&p, eval, &setup.view_space, &setup.model, &setup.params.memory);
            Point { construction: None, eval: e }
        })
        .collect();
    let chosen = choose(&points, setup.memory_budget);
    MethodRun { method: Method::Seq(k), build_s, points, chosen, cut: None }
}

/// The last point whose evaluated memory is within `budget` (the first if none is).
fn choose(points: &[Point], budget: u64) -> usize {
    points.iter().rposition(|p| p.eval.memory_bytes <= budget).unwrap_or(0)
}

fn cut_data(tree: &ViewTree, p: &Partition, e: &Evaluation, scene_object: &[u32]) -> CutData {
    // A PVS in scene objects: every scene object with a triangle in a visible object.
    let mut members: Vec<Vec<u32>> = vec![vec![]; p.objects.len()];
    for (t, &o) in p.object_of_triangle.iter().enumerate() {
        if let Some(&so) = scene_object.get(t) {
            members[o as usize].push(so);
        }
    }
    for m in &mut members {
        m.sort_unstable();
        m.dedup();
    }
    let pvs_scene_objects = e
        .pvs
        .iter()
        .map(|pvs| {
            let mut s: Vec<u32> = pvs.iter().flat_map(|&o| members[o as usize].iter().copied()).collect();
            s.sort_unstable();
            s.dedup();
            s
        })
        .collect();
    CutData {
        tree: tree.clone(),
        cell_of_node: dense_ids(tree.nodes.len(), &tree.leaves()),
        cells: p.cells.iter().zip(&e.cells).map(|(&b, &(_, r))| (b, r)).collect(),
        pvs_scene_objects,
        object_of_triangle: p.object_of_triangle.clone(),
    }
}
