//! INT, the interleaved view space and object space subdivision of thesis 3.5: a kD-tree
//! over view space and a BVH over the scene's triangles, refined together by the split
//! with the best ratio of render cost reduction to memory increase, p = dR/dM (eq. 3.5),
//! until the memory c_m (eq. 3.3) reaches a budget.
//!
//! Every visibility segment is linked to the view cells it crosses and, through the
//! triangles at its ends, to objects. A view cell's PVS is the objects its segments see;
//! an object's \overline{PVS} the cells crossed by the segments that end on it. The
//! partition keeps exact r(PVS_V) per cell and c_r(O) per object (eq. 3.6, 3.8), so the
//! total c_r is the same summed either way.
//!
//! Splits are scheduled in batches (3.5.5.2): each domain has its own queue; at least
//! `n_min` splits are taken from one domain without re-evaluation; then, when the other
//! domain's front is better or after `n_max` splits, up to `repair` randomly chosen
//! candidates of the other domain that the batch affected are re-evaluated and the
//! domain with the better front continues.

use super::bsp::{clip, ObjectInfo};
use super::int_candidates::{best_of, object_axis, view_axis, Candidate, ObjectInput, SweepSettings, ViewInput};
use super::memory::MemoryModel;
use super::object_space::{ObjectTree, Triangles};
use super::partition_eval::{dense_ids, Partition};
use super::ranked::Ranked;
use super::render_cost::{volume, RenderCostModel};
use super::sampling::Segment;
use super::view_space::ViewTree;
use rayon::prelude::*;
use std::collections::{BTreeSet, BinaryHeap};
use vislab_raster::Aabb;

/// INT's settings: n_min, n_max and the repair count are 3.5.5.2's; the budget, the
/// initial subdivisions, the candidate limit and the trust ratio are chosen here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntParams {
    /// Stop when c_m reaches this many bytes.
    pub memory_budget: u64,
    pub memory: MemoryModel,
    /// Initial view space: spatial median splits with a cycling axis to this depth.
    pub initial_view_depth: u32,
    /// Initial object space: an SAH subdivision into this many objects.
    pub initial_objects: usize,
    /// Splits taken from one domain before switching is considered.
    pub n_min: usize,
    /// Splits after which the other domain is re-evaluated in any case.
    pub n_max: usize,
    /// Affected candidates re-evaluated per batch.
    pub repair: usize,
    /// Candidate planes per axis at most.
    pub max_candidates: usize,
    /// Rays per PVS entry from which estimates need no undersampling correction.
    pub trust_ratio: f64,
    /// Seed of the random choice of candidates to repair.
    pub seed: u64,
}

impl Default for IntParams {
    fn default() -> Self {
        IntParams {
            memory_budget: 8 << 20,
            memory: MemoryModel::default(),
            initial_view_depth: 6,
            initial_objects: 256,
            n_min: 100,
            n_max: 900,
            repair: 2000,
            max_candidates: 64,
            trust_ratio: 4.0,
            seed: 1,
        }
    }
}

/// The two domains of the subdivision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Domain {
    View = 0,
    Object = 1,
}

impl Domain {
    fn other(self) -> Domain {
        match self {
            Domain::View => Domain::Object,
            Domain::Object => Domain::View,
        }
    }
}

/// The state after some splits, as the construction samples see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    pub view_cells: usize,
    pub objects: usize,
    pub entries: u64,
    pub memory_bytes: u64,
    pub render_cost: f64,
    pub view_splits: usize,
    pub object_splits: usize,
}

#[derive(Clone, Debug, Default)]
struct CellState {
    segments: Vec<u32>,
    pvs: u32,
    /// r(PVS_V) in µs.
    cost: f64,
}

#[derive(Clone, Debug, Default)]
struct ObjectState {
    /// Segment ends on the object's triangles: 2·segment + end.
    ends: Vec<u32>,
    pvs: u32,
    /// c_r(O) = Σ_{V ∈ \overline{PVS}_O} p(V)·r̄(O, V) in µs.
    cost: f64,
}

/// A queued candidate of a leaf, valid while its version is the leaf's.
type Entry = Ranked<(u32, Candidate)>;

/// The interleaved subdivision in progress.
pub struct Interleaved<'a> {
    segments: &'a [Segment],
    tris: &'a Triangles,
    model: &'a RenderCostModel,
    params: IntParams,
    sweep: SweepSettings,
    pub view: ViewTree,
    pub objects: ObjectTree,
    cells: Vec<CellState>,
    objs: Vec<ObjectState>,
    /// The view cells each segment crosses.
    seg_cells: Vec<Vec<u32>>,
    total_volume: f64,
    render_cost: f64,
    entries: u64,
    queues: [BinaryHeap<Entry>; 2],
    versions: [Vec<u32>; 2],
    /// Leaves whose queued candidate the other domain's splits may have changed.
    dirty: [BTreeSet<usize>; 2],
    rng: u64,
    splits: [usize; 2],
}

impl<'a> Interleaved<'a> {
    /// The initial subdivisions of 3.5.5.4 with every leaf's candidate queued.
    pub fn new(
        view_space: Aabb,
        segments: &'a [Segment],
        tris: &'a Triangles,
        model: &'a RenderCostModel,
        params: IntParams,
    ) -> Interleaved<'a> {
        let view = ViewTree::median(view_space, params.initial_view_depth);
        let objects = ObjectTree::sah(tris, params.initial_objects);
        let sweep = SweepSettings {
            max_candidates: params.max_candidates,
            trust_ratio: params.trust_ratio,
            memory: params.memory,
        };
        let mut int = Interleaved {
            segments,
            tris,
            model,
            params,
            sweep,
            cells: vec![CellState::default(); view.nodes.len()],
            objs: vec![ObjectState::default(); objects.nodes.len()],
            view,
            objects,
            seg_cells: vec![],
            total_volume: volume(&view_space).max(f64::MIN_POSITIVE),
            render_cost: 0.0,
            entries: 0,
            queues: [BinaryHeap::new(), BinaryHeap::new()],
            versions: [vec![], vec![]],
            dirty: [BTreeSet::new(), BTreeSet::new()],
            rng: params.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1,
            splits: [0, 0],
        };
        int.link_all();
        let view_leaves = int.view.leaves();
        let object_leaves = int.objects.leaves();
        int.versions = [vec![0; int.view.nodes.len()], vec![0; int.objects.nodes.len()]];
        int.evaluate(Domain::View, &view_leaves);
        int.evaluate(Domain::Object, &object_leaves);
        int
    }

    /// Links every segment to its cells and objects and computes all costs from scratch.
    fn link_all(&mut self) {
        let view = &self.view;
        self.seg_cells = self
            .segments
            .par_iter()
            .map(|s| {
                let mut out = vec![];
                view.leaves_of(s, 0, &mut out);
                out
            })
            .collect();
        for c in &mut self.cells {
            *c = CellState::default();
        }
        for o in &mut self.objs {
            *o = ObjectState::default();
        }
        for (i, cells) in self.seg_cells.iter().enumerate() {
            if cells.is_empty() {
                continue;
            }
            for &c in cells {
                self.cells[c as usize].segments.push(i as u32);
            }
            for (k, t) in self.segments[i].triangles.iter().enumerate() {
                if let Some(t) = t {
                    let o = self.objects.leaf_of[*t as usize] as usize;
                    self.objs[o].ends.push(2 * i as u32 + k as u32);
                }
            }
        }
        for v in self.view.leaves() {
            let pvs = self.cell_pvs(v);
            self.cells[v].pvs = pvs.len() as u32;
            self.cells[v].cost = pvs.iter().map(|&o| self.r_bar(o, v)).sum();
        }
        for o in self.objects.leaves() {
            let seen = self.object_cells(o);
            self.objs[o].pvs = seen.len() as u32;
            self.objs[o].cost = seen.iter().map(|&v| self.p(v) * self.r_bar(o, v)).sum();
        }
        self.render_cost = self.view.leaves().iter().map(|&v| self.p(v) * self.cells[v].cost).sum();
        self.entries = self.view.leaves().iter().map(|&v| self.cells[v].pvs as u64).sum();
    }

    /// p(V): the share of the view space (viewpoints uniformly distributed).
    fn p(&self, v: usize) -> f64 {
        volume(&self.view.nodes[v].bounds) / self.total_volume
    }

    /// r̄(O, V) of object leaf `o` seen from view cell `v`.
    fn r_bar(&self, o: usize, v: usize) -> f64 {
        let n = &self.objects.nodes[o];
        self.model.object_cost(n.count as u64, &n.bounds, &self.view.nodes[v].bounds)
    }

    /// The object seen at segment end `e` (2·segment + end).
    fn object_at(&self, e: u32) -> Option<usize> {
        let t = self.segments[(e / 2) as usize].triangles[(e % 2) as usize]?;
        Some(self.objects.leaf_of[t as usize] as usize)
    }

    /// PVS_V: the objects seen by the segments through view cell `v`, sorted.
    fn cell_pvs(&self, v: usize) -> Vec<usize> {
        let mut pvs: Vec<usize> =
            self.cells[v].segments.iter().flat_map(|&s| [2 * s, 2 * s + 1]).filter_map(|e| self.object_at(e)).collect();
        pvs.sort_unstable();
        pvs.dedup();
        pvs
    }

    /// \overline{PVS}_O: the view cells crossed by the segments ending on object `o`, sorted.
    fn object_cells(&self, o: usize) -> Vec<usize> {
        let mut seen: Vec<usize> = self.objs[o]
            .ends
            .iter()
            .flat_map(|&e| self.seg_cells[(e / 2) as usize].iter().map(|&c| c as usize))
            .collect();
        seen.sort_unstable();
        seen.dedup();
        seen
    }

    /// The construction samples' view of the current partition.
    pub fn progress(&self) -> Progress {
        let (view_cells, objects) = (self.view_leaf_count(), self.object_leaf_count());
        Progress {
            view_cells,
            objects,
            entries: self.entries,
            memory_bytes: self.memory_bytes(),
            render_cost: self.render_cost,
            view_splits: self.splits[0],
            object_splits: self.splits[1],
        }
    }

    fn view_leaf_count(&self) -> usize {
        self.view.nodes.len().div_ceil(2)
    }

    fn object_leaf_count(&self) -> usize {
        self.objects.nodes.len().div_ceil(2)
    }

    fn memory_bytes(&self) -> u64 {
        self.params.memory.bytes(self.view_leaf_count() as u64, self.object_leaf_count() as u64, self.entries)
    }

    /// Computes and queues the candidates of `leaves` of one domain.
    fn evaluate(&mut self, d: Domain, leaves: &[usize]) {
        let found: Vec<Option<Candidate>> = leaves
            .par_iter()
            .map(|&n| match d {
                Domain::View => self.view_candidate(n),
                Domain::Object => self.object_candidate(n),
            })
            .collect();
        for (&n, c) in leaves.iter().zip(found) {
            let version = &mut self.versions[d as usize][n];
            *version += 1;
            if let Some(candidate) = c {
                let entry = Ranked { priority: candidate.priority(), node: n, item: (*version, candidate) };
                self.queues[d as usize].push(entry);
            }
        }
    }

    fn view_candidate(&self, v: usize) -> Option<Candidate> {
        let pvs = self.cell_pvs(v);
        if pvs.is_empty() {
            return None;
        }
        let costs: Vec<f64> = pvs.iter().map(|&o| self.r_bar(o, v)).collect();
        let bounds = self.view.nodes[v].bounds;
        let local = |e: u32| self.object_at(e).and_then(|o| pvs.binary_search(&o).ok()).map(|i| i as u32);
        let segments: Vec<_> = self.cells[v]
            .segments
            .iter()
            .filter_map(|&s| {
                clip(&self.segments[s as usize], &bounds).map(|(a, b)| (a, b, [local(2 * s), local(2 * s + 1)]))
            })
            .collect();
        let input = ViewInput { bounds, p: self.p(v), segments: &segments, costs: &costs };
        best_of((0..3).map(|axis| view_axis(&input, axis, &self.sweep)))
    }

    fn object_candidate(&self, o: usize) -> Option<Candidate> {
        let seen = self.object_cells(o);
        if seen.is_empty() {
            return None;
        }
        let node = &self.objects.nodes[o];
        let p: Vec<f64> = seen.iter().map(|&v| self.p(v)).collect();
        let q: Vec<f64> =
            seen.iter().map(|&v| self.model.c * self.model.pixels(&node.bounds, &self.view.nodes[v].bounds)).collect();
        let ids = self.objects.triangles(o);
        let mut cells_of: Vec<Vec<u32>> = vec![vec![]; ids.len()];
        let mut ends: Vec<u32> = self.objs[o].ends.clone();
        ends.sort_unstable();
        let position: std::collections::HashMap<u32, usize> = ids.iter().enumerate().map(|(i, &t)| (t, i)).collect();
        for e in ends {
            let Some(t) = self.segments[(e / 2) as usize].triangles[(e % 2) as usize] else { continue };
            let Some(&i) = position.get(&t) else { continue };
            for &c in &self.seg_cells[(e / 2) as usize] {
                if let Ok(k) = seen.binary_search(&(c as usize)) {
                    cells_of[i].push(k as u32);
                }
            }
        }
        let triangles: Vec<_> = ids
            .iter()
            .zip(cells_of)
            .map(|(&t, cells)| (self.tris.centroid[t as usize], self.tris.bounds[t as usize], cells))
            .collect();
        let input = ObjectInput { triangles: &triangles, p: &p, q: &q, model: self.model };
        best_of((0..3).map(|axis| object_axis(&input, axis, &self.sweep)))
    }

    /// Splits view cell `v` (eq. 3.7 applied): segments go to the children they reach,
    /// and the objects it saw have their c_r(O) updated.
    fn split_view(&mut self, v: usize, c: &Candidate) {
        let old = self.cell_pvs(v);
        for &o in &old {
            let r = self.p(v) * self.r_bar(o, v);
            self.objs[o].cost -= r;
            self.objs[o].pvs -= 1;
        }
        let before = (self.p(v) * self.cells[v].cost, self.cells[v].pvs as u64);
        let children = self.view.split(v, c.axis, c.position);
        self.cells.resize(self.view.nodes.len(), CellState::default());
        self.versions[0].resize(self.view.nodes.len(), 0);
        for s in std::mem::take(&mut self.cells[v].segments) {
            let mut reach = vec![];
            self.view.leaves_of(&self.segments[s as usize], v, &mut reach);
            let list = &mut self.seg_cells[s as usize];
            list.retain(|&x| x as usize != v);
            list.extend_from_slice(&reach);
            for r in reach {
                self.cells[r as usize].segments.push(s);
            }
        }
        self.cells[v] = CellState::default();
        for ch in children {
            let pvs = self.cell_pvs(ch);
            let (p, mut cost) = (self.p(ch), 0.0);
            for &o in &pvs {
                let r = self.r_bar(o, ch);
                cost += r;
                self.objs[o].cost += p * r;
                self.objs[o].pvs += 1;
            }
            self.cells[ch].pvs = pvs.len() as u32;
            self.cells[ch].cost = cost;
            self.render_cost += p * cost;
            self.entries += pvs.len() as u64;
        }
        self.render_cost -= before.0;
        self.entries -= before.1;
        self.dirty[Domain::Object as usize].extend(old);
        self.dirty[Domain::View as usize].remove(&v);
        self.evaluate(Domain::View, &children);
    }

    /// Splits object `o` (eq. 3.9 applied): its triangles go to the side of their
    /// centroid, segment ends follow their triangles, and the cells that saw it have
    /// r(PVS_V) updated. `false` when the plane leaves a side empty.
    fn split_object(&mut self, o: usize, c: &Candidate) -> bool {
        let old = self.object_cells(o);
        let Some(children) = self.objects.split(self.tris, o, c.axis, c.position) else { return false };
        self.objs.resize(self.objects.nodes.len(), ObjectState::default());
        self.versions[1].resize(self.objects.nodes.len(), 0);
        for &v in &old {
            let r = self.r_bar(o, v);
            self.cells[v].cost -= r;
            self.cells[v].pvs -= 1;
        }
        let before = (self.objs[o].cost, self.objs[o].pvs as u64);
        for e in std::mem::take(&mut self.objs[o].ends) {
            if let Some(ch) = self.object_at(e) {
                self.objs[ch].ends.push(e);
            }
        }
        self.objs[o] = ObjectState::default();
        for ch in children {
            let seen = self.object_cells(ch);
            let mut cost = 0.0;
            for &v in &seen {
                let r = self.r_bar(ch, v);
                cost += self.p(v) * r;
                self.cells[v].cost += r;
                self.cells[v].pvs += 1;
            }
            self.objs[ch].pvs = seen.len() as u32;
            self.objs[ch].cost = cost;
            self.render_cost += cost;
            self.entries += seen.len() as u64;
        }
        self.render_cost -= before.0;
        self.entries -= before.1;
        self.dirty[Domain::View as usize].extend(old);
        self.dirty[Domain::Object as usize].remove(&o);
        self.evaluate(Domain::Object, &children);
        true
    }

    /// The best valid entry of a domain's queue (stale ones are dropped).
    fn front(&mut self, d: Domain) -> Option<Entry> {
        let i = d as usize;
        while let Some(&e) = self.queues[i].peek() {
            let leaf = match d {
                Domain::View => self.view.is_leaf(e.node),
                Domain::Object => self.objects.is_leaf(e.node),
            };
            if leaf && self.versions[i][e.node] == e.item.0 {
                return Some(e);
            }
            self.queues[i].pop();
        }
        None
    }

    /// Re-evaluates up to `repair` randomly chosen affected candidates of a domain.
    fn repair(&mut self, d: Domain) {
        let mut dirty: Vec<usize> = std::mem::take(&mut self.dirty[d as usize]).into_iter().collect();
        let k = self.params.repair.min(dirty.len());
        for i in 0..k {
            // A partial Fisher–Yates shuffle with a seeded xorshift.
            self.rng ^= self.rng << 13;
            self.rng ^= self.rng >> 7;
            self.rng ^= self.rng << 17;
            let j = i + (self.rng % (dirty.len() - i) as u64) as usize;
            dirty.swap(i, j);
        }
        let rest = dirty.split_off(k);
        dirty.sort_unstable();
        self.evaluate(d, &dirty);
        self.dirty[d as usize].extend(rest);
    }

    /// Runs the subdivision to the memory budget; `checkpoint` sees the partition at
    /// the start, each time c_m has grown by `budget / checkpoints`, and at the end.
    pub fn run(&mut self, checkpoints: usize, mut checkpoint: impl FnMut(&Interleaved)) {
        let budget = self.params.memory_budget;
        let step = (budget / checkpoints.max(1) as u64).max(1);
        let mut next = (self.memory_bytes() / step + 1) * step;
        checkpoint(self);
        let better = |a: Option<Entry>, b: Option<Entry>| match (a, b) {
            (Some(a), Some(b)) => a.priority > b.priority,
            (a, _) => a.is_some(),
        };
        let mut domain =
            if better(self.front(Domain::Object), self.front(Domain::View)) { Domain::Object } else { Domain::View };
        let mut streak = 0usize;
        while self.memory_bytes() < budget {
            let Some(e) = self.front(domain) else {
                let other = domain.other();
                self.repair(other);
                if self.front(other).is_none() {
                    break;
                }
                (domain, streak) = (other, 0);
                continue;
            };
            self.queues[domain as usize].pop();
            let done = match domain {
                Domain::View => {
                    self.split_view(e.node, &e.item.1);
                    true
                }
                Domain::Object => self.split_object(e.node, &e.item.1),
            };
            if !done {
                continue;
            }
            self.splits[domain as usize] += 1;
            streak += 1;
            if self.memory_bytes() >= next && self.memory_bytes() < budget {
                checkpoint(self);
                next = (self.memory_bytes() / step + 1) * step;
            }
            if streak >= self.params.n_min {
                let other = domain.other();
                if better(self.front(other), self.front(domain)) || streak >= self.params.n_max {
                    self.repair(other);
                    if better(self.front(other), self.front(domain)) {
                        domain = other;
                    }
                    streak = 0;
                }
            }
        }
        checkpoint(self);
    }

    /// Checks the incrementally kept costs against a computation from scratch: the
    /// relative difference of c_r and the difference of PVS entries.
    pub fn drift(&self) -> (f64, i64) {
        let mut fresh = Interleaved {
            segments: self.segments,
            tris: self.tris,
            model: self.model,
            params: self.params,
            sweep: self.sweep,
            view: self.view.clone(),
            objects: self.objects.clone(),
            cells: vec![CellState::default(); self.view.nodes.len()],
            objs: vec![ObjectState::default(); self.objects.nodes.len()],
            seg_cells: vec![],
            total_volume: self.total_volume,
            render_cost: 0.0,
            entries: 0,
            queues: [BinaryHeap::new(), BinaryHeap::new()],
            versions: [vec![], vec![]],
            dirty: [BTreeSet::new(), BTreeSet::new()],
            rng: 1,
            splits: [0, 0],
        };
        fresh.link_all();
        let object_sum: f64 = self.objects.leaves().iter().map(|&o| self.objs[o].cost).sum();
        let scale = fresh.render_cost.abs().max(f64::MIN_POSITIVE);
        let d = (self.render_cost - fresh.render_cost).abs().max((object_sum - fresh.render_cost).abs());
        (d / scale, self.entries as i64 - fresh.entries as i64)
    }
}

impl Interleaved<'_> {
    /// The current partition with dense ids, for evaluation.
    pub fn partition(&self) -> Partition<'_> {
        let cell_leaves = self.view.leaves();
        let cell_id = dense_ids(self.view.nodes.len(), &cell_leaves);
        let object_leaves = self.objects.leaves();
        let object_id = dense_ids(self.objects.nodes.len(), &object_leaves);
        let view = &self.view;
        Partition {
            cells: cell_leaves.iter().map(|&v| view.nodes[v].bounds).collect(),
            cells_of: Box::new(move |s, out| {
                let start = out.len();
                view.leaves_of(s, 0, out);
                for c in &mut out[start..] {
                    *c = cell_id[*c as usize];
                }
            }),
            object_of_triangle: self.objects.leaf_of.iter().map(|&l| object_id[l as usize]).collect(),
            objects: object_leaves
                .iter()
                .map(|&o| ObjectInfo {
                    triangles: self.objects.nodes[o].count as u64,
                    bounds: self.objects.nodes[o].bounds,
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn model() -> RenderCostModel {
        RenderCostModel { a: 4.0, b: 0.003, c: 0.00016, width: 640, height: 480, fov_y: 1.0 }
    }

    /// 600 small triangles in 12 clusters in a 10 m cube and segments between random
    /// points that end on random triangles of one or two clusters.
    fn instance(n: usize) -> (Aabb, Vec<Segment>, Triangles) {
        let mut next = crate::pvs::uniform(0x2545_f491_4f6c_dd1du64);
        let mut tris = Triangles::default();
        for k in 0..600 {
            let cluster = Vec3::new((k % 12) as f32 * 0.8 + 0.5, 2.0 + (k % 3) as f32, 5.0);
            let c = cluster + Vec3::new(next(), next(), next()) * 0.5;
            tris.centroid.push(c);
            tris.bounds.push(Aabb { min: c - 0.05, max: c + 0.05 });
        }
        let segments = (0..n)
            .map(|_| {
                let a = Vec3::new(next(), next(), next()) * 10.0;
                let b = Vec3::new(next(), next(), next()) * 10.0;
                let t0 = (next() * 600.0) as u32 % 600;
                let t1 = (next() < 0.5).then_some((t0 + 7 * (next() * 20.0) as u32) % 600);
                Segment { a, b, objects: [None, None], triangles: [Some(t0), t1] }
            })
            .collect();
        (Aabb { min: Vec3::ZERO, max: Vec3::splat(10.0) }, segments, tris)
    }

    fn params(budget: u64) -> IntParams {
        IntParams {
            memory_budget: budget,
            initial_view_depth: 2,
            initial_objects: 4,
            n_min: 5,
            n_max: 20,
            repair: 50,
            ..IntParams::default()
        }
    }

    #[test]
    fn incremental_costs_match_a_recomputation_and_both_domains_split() {
        let (vs, segments, tris) = instance(3000);
        let m = model();
        let mut int = Interleaved::new(vs, &segments, &tris, &m, params(40_000));
        let start = int.progress();
        let mut seen = vec![];
        int.run(8, |s| seen.push(s.progress()));
        let end = int.progress();
        let (drift, entries) = int.drift();
        assert!(drift < 1e-9, "c_r drifted by {drift}");
        assert_eq!(entries, 0);
        assert!(end.view_splits > 0 && end.object_splits > 0, "{end:?}");
        assert!(end.render_cost < start.render_cost, "{start:?} -> {end:?}");
        assert!(end.memory_bytes >= 40_000 && seen.len() >= 3);
        assert!(seen.windows(2).all(|w| w[0].memory_bytes <= w[1].memory_bytes));
        // Every triangle in exactly one object; the view cells tile the view space.
        let mut count = vec![0; tris.len()];
        for o in int.objects.leaves() {
            for &t in int.objects.triangles(o) {
                count[t as usize] += 1;
            }
        }
        assert!(count.iter().all(|&c| c == 1));
        let v: f64 = int.view.leaves().iter().map(|&l| volume(&int.view.nodes[l].bounds)).sum();
        assert!((v - 1000.0).abs() < 1e-3, "leaves cover {v}");
    }

    #[test]
    fn the_same_inputs_give_the_same_partition_on_any_thread_count() {
        let (vs, segments, tris) = instance(2000);
        let m = model();
        let build = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut int = Interleaved::new(vs, &segments, &tris, &m, params(30_000));
                int.run(4, |_| {});
                (int.progress(), int.view.clone(), int.objects.clone())
            })
        };
        assert_eq!(build(1), build(3));
    }
}
