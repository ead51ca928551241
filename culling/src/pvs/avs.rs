//! AV-S, the adaptive view space subdivision of thesis 3.4.3.1: starting from the whole
//! view space, always split the leaf whose best plane reduces the expected render cost
//! (eq. 3.1) most, with a 1% weight of the leaf's absolute cost against local minima.
//! Candidate planes lie on the three axes at the end points of the visibility segments in
//! the leaf (a random subset above a limit) and are evaluated by one sweep per axis that
//! counts the objects seen on either side incrementally.
//!
//! This first version splits with axis-aligned planes only, so cells stay boxes; during a
//! sweep each object's cost r̄(O, V) is that of the leaf being split, and the children's
//! costs are computed anew once the split is made.

use super::render_cost::{volume, RenderCostModel};
use super::sampling::Segment;
use glam::Vec3;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use vislab_raster::Aabb;

/// What the cost model needs to know of an object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectInfo {
    pub triangles: u64,
    pub bounds: Aabb,
}

/// AV-S's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AvsParams {
    /// Stop at this many view cells.
    pub max_cells: usize,
    /// Stop when the best reduction stays below this fraction of the current total cost …
    pub min_reduction: f64,
    /// … for this many successive splits.
    pub stagnation: usize,
    /// Candidate planes per axis at most (a deterministic random subset above it).
    pub max_candidates: usize,
    /// Weight of a leaf's absolute render cost in its priority (3.4.3.1: 1%).
    pub absolute_weight: f64,
}

impl Default for AvsParams {
    fn default() -> Self {
        AvsParams { max_cells: 1000, min_reduction: 1e-6, stagnation: 20, max_candidates: 64, absolute_weight: 0.01 }
    }
}

/// A node of the view space BSP tree.
#[derive(Clone, Debug, PartialEq)]
pub enum BspNode {
    Leaf(Cell),
    /// Split by the plane `axis` = `position`: `children[0]` below, `children[1]` above.
    Inner {
        axis: usize,
        position: f32,
        children: [usize; 2],
    },
}

/// A view cell: its box, the construction segments through it and its PVS.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    pub bounds: Aabb,
    pub segments: Vec<u32>,
    /// Sorted object ids seen by the segments.
    pub pvs: Vec<u32>,
    /// r(PVS_V) in µs.
    pub cost: f64,
}

/// A view space partition as a BSP tree (node 0 is the root).
#[derive(Clone, Debug, PartialEq)]
pub struct ViewCells {
    pub view_space: Aabb,
    pub nodes: Vec<BspNode>,
}

impl ViewCells {
    pub fn leaves(&self) -> impl Iterator<Item = &Cell> {
        self.nodes.iter().filter_map(|n| match n {
            BspNode::Leaf(c) => Some(c),
            BspNode::Inner { .. } => None,
        })
    }

    pub fn cell_count(&self) -> usize {
        self.leaves().count()
    }

    /// The leaves a segment passes through (node indices).
    pub fn leaves_of(&self, s: &Segment) -> Vec<usize> {
        let mut out = vec![];
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            match &self.nodes[i] {
                BspNode::Leaf(c) => {
                    if clip(s, &c.bounds).is_some() {
                        out.push(i);
                    }
                }
                &BspNode::Inner { axis, position, children } => {
                    let (lo, hi) = (s.a[axis].min(s.b[axis]), s.a[axis].max(s.b[axis]));
                    if lo < position {
                        stack.push(children[0]);
                    }
                    if hi > position {
                        stack.push(children[1]);
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// The expected render cost c_r (eq. 3.1, p(V) by volume) with PVSs from
    /// `segments` — the construction samples, or separate evaluation samples.
    pub fn render_cost(&self, segments: &[Segment], objects: &[ObjectInfo], model: &RenderCostModel) -> f64 {
        let mut pvs: Vec<Vec<u32>> = vec![vec![]; self.nodes.len()];
        for s in segments {
            for leaf in self.leaves_of(s) {
                pvs[leaf].extend(s.objects.iter().flatten());
            }
        }
        let total = volume(&self.view_space);
        let mut cost = 0.0;
        for (i, n) in self.nodes.iter().enumerate() {
            if let BspNode::Leaf(c) = n {
                let p = &mut pvs[i];
                p.sort_unstable();
                p.dedup();
                let r: f64 = p.iter().map(|&o| object_cost(objects, o, model, &c.bounds)).sum();
                cost += volume(&c.bounds) / total * r;
            }
        }
        cost
    }
}

fn object_cost(objects: &[ObjectInfo], o: u32, model: &RenderCostModel, cell: &Aabb) -> f64 {
    objects.get(o as usize).map_or(0.0, |info| model.object_cost(info.triangles, &info.bounds, cell))
}

/// The part of a segment inside a box, as its end points, if any.
pub fn clip(s: &Segment, b: &Aabb) -> Option<(Vec3, Vec3)> {
    let d = s.b - s.a;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if s.a[k] < b.min[k] || s.a[k] > b.max[k] {
                return None;
            }
            continue;
        }
        let (ta, tb) = ((b.min[k] - s.a[k]) / d[k], (b.max[k] - s.a[k]) / d[k]);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
        if t0 > t1 {
            return None;
        }
    }
    Some((s.a + d * t0, s.a + d * t1))
}

/// A leaf's best split: axis, position and the cost reduction (in Vol·µs).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Split {
    axis: usize,
    position: f32,
    reduction: f64,
}

/// A queue entry: a leaf and its best split, ordered by priority.
#[derive(Clone, Copy, Debug)]
struct Entry {
    priority: f64,
    node: usize,
    split: Split,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Ties go to the older node, so the order is deterministic.
        self.priority.total_cmp(&other.priority).then(other.node.cmp(&self.node))
    }
}

/// Builds the AV-S subdivision of `view_space` from `segments`.
pub fn subdivide(
    view_space: Aabb,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
    params: &AvsParams,
) -> ViewCells {
    let all: Vec<u32> =
        (0..segments.len() as u32).filter(|&i| clip(&segments[i as usize], &view_space).is_some()).collect();
    let root = make_cell(view_space, all, segments, objects, model);
    let mut cells = ViewCells { view_space, nodes: vec![BspNode::Leaf(root)] };
    let total_volume = volume(&view_space);
    let mut total_cost = leaf_cost(&cells.nodes[0]) / total_volume;
    let mut queue = BinaryHeap::new();
    push(&mut queue, &cells.nodes, 0, segments, objects, model, params);
    let (mut leaves, mut stagnant) = (1usize, 0usize);
    while leaves < params.max_cells {
        let Some(Entry { node, split, .. }) = queue.pop() else { break };
        let BspNode::Leaf(cell) = std::mem::replace(&mut cells.nodes[node], BspNode::Leaf(empty_cell())) else {
            unreachable!("only leaves are queued")
        };
        let (below, above) = halves(&cell.bounds, split.axis, split.position);
        let side = |keep: &dyn Fn(f32, f32) -> bool| -> Vec<u32> {
            cell.segments
                .iter()
                .copied()
                .filter(|&i| {
                    clip(&segments[i as usize], &cell.bounds)
                        .is_some_and(|(a, b)| keep(a[split.axis].min(b[split.axis]), a[split.axis].max(b[split.axis])))
                })
                .collect()
        };
        let back = make_cell(below, side(&|lo, _| lo < split.position), segments, objects, model);
        let front = make_cell(above, side(&|_, hi| hi > split.position), segments, objects, model);
        let before = volume(&cell.bounds) * cell.cost;
        let after = volume(&back.bounds) * back.cost + volume(&front.bounds) * front.cost;
        let (ib, ifr) = (cells.nodes.len(), cells.nodes.len() + 1);
        cells.nodes.push(BspNode::Leaf(back));
        cells.nodes.push(BspNode::Leaf(front));
        cells.nodes[node] = BspNode::Inner { axis: split.axis, position: split.position, children: [ib, ifr] };
        leaves += 1;
        let reduction = (before - after) / total_volume;
        total_cost -= reduction;
        stagnant = if reduction < params.min_reduction * total_cost.max(f64::MIN_POSITIVE) { stagnant + 1 } else { 0 };
        if stagnant >= params.stagnation {
            break;
        }
        for child in [ib, ifr] {
            push(&mut queue, &cells.nodes, child, segments, objects, model, params);
        }
    }
    cells
}

fn empty_cell() -> Cell {
    Cell { bounds: Aabb { min: Vec3::ZERO, max: Vec3::ZERO }, segments: vec![], pvs: vec![], cost: 0.0 }
}

fn leaf_cost(n: &BspNode) -> f64 {
    match n {
        BspNode::Leaf(c) => volume(&c.bounds) * c.cost,
        BspNode::Inner { .. } => 0.0,
    }
}

/// The two halves of a box cut at `axis` = `position`.
fn halves(b: &Aabb, axis: usize, position: f32) -> (Aabb, Aabb) {
    let (mut below, mut above) = (*b, *b);
    below.max[axis] = position;
    above.min[axis] = position;
    (below, above)
}

/// A cell with its PVS and r(PVS).
fn make_cell(
    bounds: Aabb,
    segs: Vec<u32>,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
) -> Cell {
    let mut pvs: Vec<u32> = segs.iter().flat_map(|&i| segments[i as usize].objects.into_iter().flatten()).collect();
    pvs.sort_unstable();
    pvs.dedup();
    let cost = pvs.iter().map(|&o| object_cost(objects, o, model, &bounds)).sum();
    Cell { bounds, segments: segs, pvs, cost }
}

/// Queues leaf `node` with its best split, if it has one.
fn push(
    queue: &mut BinaryHeap<Entry>,
    nodes: &[BspNode],
    node: usize,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
    params: &AvsParams,
) {
    let BspNode::Leaf(cell) = &nodes[node] else { return };
    if let Some(split) = best_split(cell, segments, objects, model, params) {
        let priority = split.reduction + params.absolute_weight * volume(&cell.bounds) * cell.cost;
        queue.push(Entry { priority, node, split });
    }
}

/// The best axis-aligned split of a cell by sweeping candidate planes on each axis.
fn best_split(
    cell: &Cell,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
    params: &AvsParams,
) -> Option<Split> {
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
            clip(s, &cell.bounds).map(|(a, b)| (a, b, s.objects.map(|o| o.and_then(local))))
        })
        .collect();
    let parent = volume(&cell.bounds) * cell.cost;
    let mut best: Option<Split> = None;
    for axis in 0..3 {
        let (lo_b, hi_b) = (cell.bounds.min[axis], cell.bounds.max[axis]);
        if hi_b - lo_b <= 1e-5 * (1.0 + hi_b.abs()) {
            continue;
        }
        let mut candidates: Vec<f32> =
            clipped.iter().flat_map(|(a, b, _)| [a[axis], b[axis]]).filter(|&x| x > lo_b && x < hi_b).collect();
        candidates.sort_by(f32::total_cmp);
        candidates.dedup();
        if candidates.len() > params.max_candidates {
            candidates = subset(&candidates, params.max_candidates);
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
            let (below, above) = halves(&cell.bounds, axis, x);
            let after = volume(&below) * back_cost + volume(&above) * front_cost.max(0.0);
            let reduction = parent - after;
            if best.is_none_or(|b| reduction > b.reduction) {
                best = Some(Split { axis, position: x, reduction });
            }
        }
    }
    best
}

/// `n` evenly spread members of a sorted list (a deterministic stand-in for the random
/// subset of 3.4.3.1 that keeps results independent of any seed).
fn subset(sorted: &[f32], n: usize) -> Vec<f32> {
    (0..n).map(|k| sorted[(k * sorted.len()) / n + sorted.len() / (2 * n)]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> RenderCostModel {
        RenderCostModel { a: 4.0, b: 0.003, c: 0.00016, width: 640, height: 480, fov_y: 1.0 }
    }

    /// Pseudo-random segments between objects scattered in a 10 m cube.
    fn instance(n: usize) -> (Aabb, Vec<Segment>, Vec<ObjectInfo>) {
        let mut h = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            (h >> 40) as f32 / (1u64 << 24) as f32
        };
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
                Segment { a, b, objects: [Some(o), (next() < 0.5).then_some((o + 5) % 12)] }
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
        let split = best_split(&cell, &segments, &objects, &m, &params).unwrap();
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
            let total: f64 = vc.leaves().map(|c| volume(&c.bounds)).sum();
            assert!((total - volume(&vs)).abs() < 1e-6 * volume(&vs), "leaves cover {total}");
            let cost = vc.render_cost(&segments, &objects, &m);
            assert!(cost <= last * (1.0 + 1e-9), "{cells} cells: {cost} after {last}");
            last = cost;
        }
    }
}
