//! AV-S, the adaptive view space subdivision of thesis 3.4.3.1: starting from the whole
//! view space, always split the leaf whose best plane reduces the expected render cost
//! (eq. 3.1) most, with a 1% weight of the leaf's absolute cost against local minima.
//! Candidate planes lie on the three axes at the end points of the visibility segments in
//! the leaf (a subset above a limit) and are evaluated by one sweep per axis that counts
//! the objects seen on either side incrementally.
//!
//! Optionally, the planes of the largest scene polygons that cut a leaf are tried too
//! (geometry-aligned planes, [`super::geometry_planes`]), each evaluated directly; they
//! make cells convex polytopes. During the evaluation each object's cost r̄(O, V) is that
//! of the leaf being split, and the children's costs are computed anew once the split is
//! made.

#[cfg(test)]
use super::bsp::make_cell;
use super::bsp::{clip_cell, halves, object_cost, BspNode, Cell, ObjectInfo, ViewCells};
use super::geometry_planes::GeometryPlane;
use super::memory::MemoryLimit;
use super::polytope::{Plane, Polytope};
use super::ranked::Ranked;
use super::render_cost::{volume, RenderCostModel};
use super::sampling::Segment;
use super::subset::{random, seed_of};
use glam::Vec3;
use rayon::prelude::*;
use std::collections::BinaryHeap;
use vislab_raster::Aabb;

/// AV-S's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AvsParams {
    /// Stop at this many view cells.
    pub max_cells: usize,
    /// Stop when the best reduction stays below this fraction of the current total cost …
    pub min_reduction: f64,
    /// … for this many successive splits.
    pub stagnation: usize,
    /// Candidate planes per axis at most (a random subset, seeded by the cell, above it).
    pub max_candidates: usize,
    /// Weight of a leaf's absolute render cost in its priority (3.4.3.1: 1%).
    pub absolute_weight: f64,
    /// Stop once the cells and their PVSs need this much memory (the SEQ baseline of 3.5.6).
    pub memory_limit: Option<MemoryLimit>,
    /// Geometry-aligned planes tried per leaf besides the axis sweeps (a random subset,
    /// seeded by the cell, of the planes that cut it); 0 keeps every cell a box.
    pub geometry_planes: usize,
}

impl Default for AvsParams {
    fn default() -> Self {
        AvsParams {
            max_cells: 1000,
            min_reduction: 1e-6,
            stagnation: 20,
            max_candidates: 64,
            absolute_weight: 0.01,
            memory_limit: None,
            geometry_planes: 0,
        }
    }
}

/// A leaf's best split: the plane and the cost reduction (in Vol·µs).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Split {
    plane: Plane,
    reduction: f64,
}

/// A queue entry: a leaf and its best split.
type Entry = Ranked<Split>;

/// Builds the AV-S subdivision of `view_space` from `segments` with axis-aligned planes.
pub fn subdivide(
    view_space: Aabb,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
    params: &AvsParams,
) -> ViewCells {
    subdivide_with_planes(view_space, segments, objects, model, params, &[])
}

/// AV-S that also tries, per leaf, up to `params.geometry_planes` of `planes` (largest
/// first) that cut it.
pub fn subdivide_with_planes(
    view_space: Aabb,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
    params: &AvsParams,
    planes: &[GeometryPlane],
) -> ViewCells {
    let mut cells = ViewCells::new(view_space, segments, objects, model);
    let overlapping = |list: &[u32], b: &Aabb| -> Vec<u32> {
        list.iter().copied().filter(|&i| overlaps(&planes[i as usize].bounds, b)).collect()
    };
    let all: Vec<u32> = if params.geometry_planes > 0 { (0..planes.len() as u32).collect() } else { vec![] };
    // Per node, the geometry planes whose polygons reach into it.
    let mut near: Vec<Vec<u32>> = vec![overlapping(&all, &view_space)];
    let ctx = Context { segments, objects, model, params, planes };
    let total_volume = volume(&view_space);
    let weighted = |c: &ViewCells, n: usize| c.leaf(n).map_or(0.0, |l| l.volume * l.cost);
    let mut total_cost = weighted(&cells, 0) / total_volume;
    let mut queue = BinaryHeap::new();
    push(&mut queue, &cells.nodes, 0, &near[0], &ctx);
    let (mut leaves, mut stagnant) = (1usize, 0usize);
    let pvs_len = |c: &ViewCells, n: usize| c.leaf(n).map_or(0, |l| l.pvs.len() as u64);
    let mut entries = pvs_len(&cells, 0);
    let within = |leaves: usize, entries: u64| {
        params.memory_limit.is_none_or(|m| m.model.bytes(leaves as u64, m.objects, entries) < m.budget)
    };
    while leaves < params.max_cells && within(leaves, entries) {
        let Some(Ranked { node, item: split, .. }) = queue.pop() else { break };
        let before = weighted(&cells, node);
        entries -= pvs_len(&cells, node);
        let children = cells.split_by(node, split.plane, segments, objects, model);
        for &c in &children {
            near.resize(near.len().max(c + 1), vec![]);
            near[c] = cells.leaf(c).map_or(vec![], |l| overlapping(&near[node], &l.bounds));
        }
        entries += children.iter().map(|&c| pvs_len(&cells, c)).sum::<u64>();
        leaves += 1;
        let reduction = (before - children.iter().map(|&c| weighted(&cells, c)).sum::<f64>()) / total_volume;
        total_cost -= reduction;
        stagnant = if reduction < params.min_reduction * total_cost.max(f64::MIN_POSITIVE) { stagnant + 1 } else { 0 };
        if stagnant >= params.stagnation {
            break;
        }
        let [a, b] = children.map(|c| (c, cells.leaf(c)));
        let (sa, sb) = rayon::join(
            || a.1.and_then(|l| best_split(l, &near[a.0], &ctx)),
            || b.1.and_then(|l| best_split(l, &near[b.0], &ctx)),
        );
        for (node, split) in [(a.0, sa), (b.0, sb)] {
            if let (Some(split), Some(l)) = (split, cells.leaf(node)) {
                let priority = split.reduction + params.absolute_weight * l.volume * l.cost;
                queue.push(Ranked { priority, node, item: split });
            }
        }
    }
    cells
}

/// What evaluating a split needs besides the cell.
struct Context<'a> {
    segments: &'a [Segment],
    objects: &'a [ObjectInfo],
    model: &'a RenderCostModel,
    params: &'a AvsParams,
    planes: &'a [GeometryPlane],
}

fn overlaps(a: &Aabb, b: &Aabb) -> bool {
    (a.min.cmple(b.max) & a.max.cmpge(b.min)).all()
}

/// Queues leaf `node` with its best split, if it has one.
fn push(queue: &mut BinaryHeap<Entry>, nodes: &[BspNode], node: usize, near: &[u32], ctx: &Context) {
    let BspNode::Leaf(cell) = &nodes[node] else { return };
    if let Some(split) = best_split(cell, near, ctx) {
        let priority = split.reduction + ctx.params.absolute_weight * cell.volume * cell.cost;
        queue.push(Ranked { priority, node, item: split });
    }
}

/// The best split of a cell: sweeps over candidate planes on each axis, and the
/// geometry-aligned planes among `near` that cut it.
fn best_split(cell: &Cell, near: &[u32], ctx: &Context) -> Option<Split> {
    let (segments, objects, model, params) = (ctx.segments, ctx.objects, ctx.model, ctx.params);
    if cell.segments.is_empty() || cell.pvs.is_empty() {
        return None;
    }
    // Local object indices and each object's cost in this cell.
    let local = |o: u32| cell.pvs.binary_search(&o).ok();
    let cost: Vec<f64> = cell.pvs.iter().map(|&o| object_cost(objects, o, model, &cell.bounds)).collect();
    let clipped: Vec<(Vec3, Vec3, [Option<usize>; 2])> = cell
        .segments
        .iter()
        .filter_map(|&i| {
            let s = &segments[i as usize];
            clip_cell(s, cell).map(|(a, b)| (a, b, s.objects.map(|o| o.and_then(local))))
        })
        .collect();
    let parent = cell.volume * cell.cost;
    let per_axis: Vec<Option<Split>> =
        (0..3usize).into_par_iter().map(|axis| axis_split(cell, &clipped, &cost, parent, axis, params)).collect();
    let geometric = geometry_split(cell, near, ctx, &clipped, &cost, parent);
    // The first axis wins ties, then the axes win over geometry, as a sequential scan would.
    per_axis.into_iter().chain([geometric]).flatten().fold(None, |best: Option<Split>, s| match best {
        Some(b) if b.reduction >= s.reduction => Some(b),
        _ => Some(s),
    })
}

/// The best of the first `geometry_planes` planes of `near` that cut the cell, each
/// evaluated by splitting its polytope and the clipped segments.
fn geometry_split(
    cell: &Cell,
    near: &[u32],
    ctx: &Context,
    clipped: &[(Vec3, Vec3, [Option<usize>; 2])],
    cost: &[f64],
    parent: f64,
) -> Option<Split> {
    if ctx.params.geometry_planes == 0 || near.is_empty() {
        return None;
    }
    let polytope = Polytope::from_cuts(&cell.bounds, &cell.cuts)?;
    let cutting: Vec<(Plane, f64, f64)> = near
        .par_iter()
        .filter_map(|&i| {
            let plane = ctx.planes[i as usize].plane;
            let [below, above] = polytope.split(&plane);
            Some((plane, below?.volume(), above?.volume()))
        })
        .collect();
    // Above the limit, a random subset seeded by the cell (3.4.3.1).
    let b = &cell.bounds;
    let seed = seed_of(&[b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z]);
    let evaluated = random(&cutting, ctx.params.geometry_planes, seed);
    let splits: Vec<Split> = evaluated
        .par_iter()
        .map(|&(plane, below, above)| {
            let (mut back, mut front) = (vec![false; cost.len()], vec![false; cost.len()]);
            for (a, b, objs) in clipped {
                let (da, db) = (plane.distance(*a), plane.distance(*b));
                for &o in objs.iter().flatten() {
                    back[o] |= da.min(db) < 0.0;
                    front[o] |= da.max(db) > 0.0;
                }
            }
            let side = |seen: &[bool]| seen.iter().zip(cost).filter(|p| *p.0).map(|p| p.1).sum::<f64>();
            Split { plane, reduction: parent - below * side(&back) - above * side(&front) }
        })
        .collect();
    splits.into_iter().fold(None, |best: Option<Split>, s| match best {
        Some(b) if b.reduction >= s.reduction => Some(b),
        _ => Some(s),
    })
}

/// The best split of `cell` on one axis: a sweep over the candidate planes.
fn axis_split(
    cell: &Cell,
    clipped: &[(Vec3, Vec3, [Option<usize>; 2])],
    cost: &[f64],
    parent: f64,
    axis: usize,
    params: &AvsParams,
) -> Option<Split> {
    let mut best: Option<Split> = None;
    // A cut cell's sides are measured on its polytope; a box's are box halves.
    let polytope = (!cell.cuts.is_empty()).then(|| Polytope::from_cuts(&cell.bounds, &cell.cuts)).flatten();
    let side_volumes = |x: f32| match &polytope {
        None => {
            let (below, above) = halves(&cell.bounds, axis, x);
            (volume(&below), volume(&above))
        }
        Some(p) => {
            let v = p.split(&Plane::axis(axis, x)).map(|side| side.map_or(0.0, |s| s.volume()));
            (v[0], v[1])
        }
    };
    {
        let (lo_b, hi_b) = (cell.bounds.min[axis], cell.bounds.max[axis]);
        if hi_b - lo_b <= 1e-5 * (1.0 + hi_b.abs()) {
            return None;
        }
        let mut candidates: Vec<f32> =
            clipped.iter().flat_map(|(a, b, _)| [a[axis], b[axis]]).filter(|&x| x > lo_b && x < hi_b).collect();
        candidates.sort_by(f32::total_cmp);
        candidates.dedup();
        if candidates.len() > params.max_candidates {
            // A random subset seeded by the cell and axis (3.4.3.1).
            let b = &cell.bounds;
            let seed = seed_of(&[b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z, axis as f32]);
            candidates = random(&candidates, params.max_candidates, seed);
        }
        // Events: a segment joins the back side where its interval starts, leaves the front
        // side where it ends.
        let mut starts: Vec<(f32, usize)> = vec![];
        let mut ends: Vec<(f32, usize)> = vec![];
        let (mut back_count, mut front_count) = (vec![0u32; cost.len()], vec![0u32; cost.len()]);
        let mut front_cost = 0.0;
        for (k, (a, b, objs)) in clipped.iter().enumerate() {
            starts.push((a[axis].min(b[axis]), k));
            ends.push((a[axis].max(b[axis]), k));
            for &o in objs.iter().flatten() {
                if front_count[o] == 0 {
                    front_cost += cost[o];
                }
                front_count[o] += 1;
            }
        }
        starts.sort_by(|x, y| x.0.total_cmp(&y.0));
        ends.sort_by(|x, y| x.0.total_cmp(&y.0));
        let (mut si, mut ei, mut back_cost) = (0usize, 0usize, 0.0f64);
        for &x in &candidates {
            while si < starts.len() && starts[si].0 < x {
                for &o in clipped[starts[si].1].2.iter().flatten() {
                    if back_count[o] == 0 {
                        back_cost += cost[o];
                    }
                    back_count[o] += 1;
                }
                si += 1;
            }
            while ei < ends.len() && ends[ei].0 <= x {
                for &o in clipped[ends[ei].1].2.iter().flatten() {
                    front_count[o] -= 1;
                    if front_count[o] == 0 {
                        front_cost -= cost[o];
                    }
                }
                ei += 1;
            }
            let (below, above) = side_volumes(x);
            let after = below * back_cost + above * front_cost.max(0.0);
            let reduction = parent - after;
            if best.is_none_or(|b| reduction > b.reduction) {
                best = Some(Split { plane: Plane::axis(axis, x), reduction });
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> RenderCostModel {
        RenderCostModel { a: 4.0, b: 0.003, c: 0.00016, width: 640, height: 480, fov_y: 1.0 }
    }

    /// Pseudo-random segments between objects scattered in a 10 m cube.
    fn instance(n: usize) -> (Aabb, Vec<Segment>, Vec<ObjectInfo>) {
        let mut next = crate::pvs::uniform(0x9e37_79b9_7f4a_7c15u64);
        let objects: Vec<ObjectInfo> = (0..12)
            .map(|k| {
                let c = Vec3::new(next(), next(), next()) * 10.0;
                ObjectInfo { triangles: 100 * (k + 1), bounds: Aabb { min: c - 0.3, max: c + 0.3 } }
            })
            .collect();
        let segments = (0..n)
            .map(|_| {
                let a = Vec3::new(next(), next(), next()) * 10.0;
                let b = Vec3::new(next(), next(), next()) * 10.0;
                let o = (next() * 12.0) as u32 % 12;
                Segment { a, b, objects: [Some(o), (next() < 0.5).then_some((o + 5) % 12)], triangles: [None, None] }
            })
            .collect();
        (Aabb { min: Vec3::ZERO, max: Vec3::splat(10.0) }, segments, objects)
    }

    #[test]
    fn the_sweep_finds_the_brute_force_best_split() {
        let (vs, segments, objects) = instance(40);
        let m = model();
        let all: Vec<u32> = (0..segments.len() as u32).collect();
        let cell = make_cell(vs, all, &segments, &objects, &m);
        let params = AvsParams { max_candidates: 1000, ..AvsParams::default() };
        let ctx = Context { segments: &segments, objects: &objects, model: &m, params: &params, planes: &[] };
        let split = best_split(&cell, &[], &ctx).unwrap();
        // Brute force: every end point on every axis, explicit PVSs with the cell's costs.
        let cost = |o: u32| object_cost(&objects, o, &m, &vs);
        let mut best = f64::NEG_INFINITY;
        for axis in 0..3 {
            for s in &segments {
                for x in [s.a[axis], s.b[axis]] {
                    if x <= 0.0 || x >= 10.0 {
                        continue;
                    }
                    let side = |back: bool| {
                        let mut pvs: Vec<u32> = segments
                            .iter()
                            .filter(|t| {
                                let (lo, hi) = (t.a[axis].min(t.b[axis]), t.a[axis].max(t.b[axis]));
                                if back {
                                    lo < x
                                } else {
                                    hi > x
                                }
                            })
                            .flat_map(|t| t.objects.into_iter().flatten())
                            .collect();
                        pvs.sort_unstable();
                        pvs.dedup();
                        pvs.iter().map(|&o| cost(o)).sum::<f64>()
                    };
                    let (below, above) = halves(&vs, axis, x);
                    let r = volume(&vs) * cell.cost - volume(&below) * side(true) - volume(&above) * side(false);
                    best = best.max(r);
                }
            }
        }
        assert!((split.reduction - best).abs() < 1e-6 * best.abs().max(1.0), "{} vs {best}", split.reduction);
    }

    #[test]
    fn more_cells_never_cost_more_and_cells_tile_the_view_space() {
        let (vs, segments, objects) = instance(400);
        let m = model();
        let mut last = f64::INFINITY;
        for cells in [1, 2, 4, 8, 16, 32, 64] {
            let params = AvsParams { max_cells: cells, stagnation: usize::MAX, ..AvsParams::default() };
            let vc = subdivide(vs, &segments, &objects, &m, &params);
            assert!(vc.cell_count() <= cells);
            let total: f64 = vc.leaves().map(|c| c.volume).sum();
            assert!((total - volume(&vs)).abs() < 1e-6 * volume(&vs), "leaves cover {total}");
            let cost = vc.render_cost(&segments, &objects, &m);
            assert!(cost <= last * (1.0 + 1e-9), "{cells} cells: {cost} after {last}");
            last = cost;
        }
    }
}
