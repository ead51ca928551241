//! AV-M, view space merging (thesis 3.4.3.2): starting from the elementary cells of a
//! subdivision, greedily merge the pair of neighbouring cells whose merge increases the
//! expected render cost least, Δc_r(x, y) = c_r({x ⊕ y}) − c_r({x, y}) (eq. 3.2). The merges
//! form the merge history tree; cutting it after k merges gives the best found partition
//! of N − k cells (3.4.4.1).

use super::bsp::{object_cost, Cell, ObjectInfo, ViewCells};
use super::polytope::{box_planes, Plane, Polytope};
use super::render_cost::{volume, RenderCostModel};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use vislab_raster::Aabb;

/// A merged view cell: a union of elementary cells.
#[derive(Clone, Debug, PartialEq)]
struct Cluster {
    volume: f64,
    /// Bounding box of the union (r̄'s pixel estimate uses its points).
    bounds: Aabb,
    pvs: Vec<u32>,
    /// r(PVS) in µs.
    cost: f64,
    neighbours: Vec<usize>,
    alive: bool,
}

/// One merge of the history: clusters `a` and `b` became `into`; c_r after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Merge {
    pub a: usize,
    pub b: usize,
    pub into: usize,
    pub render_cost: f64,
    /// PVS entries of the partition after it.
    pub entries: u64,
}

/// The merge history tree over the leaves of a subdivision: clusters `0..leaves` are the
/// elementary cells (in `leaf_nodes` order), every merge adds one.
#[derive(Clone, Debug, PartialEq)]
pub struct MergeHistory {
    pub leaf_nodes: Vec<usize>,
    pub merges: Vec<Merge>,
    /// c_r of the elementary cells.
    pub initial_cost: f64,
    /// PVS entries of the elementary cells.
    pub initial_entries: u64,
}

impl MergeHistory {
    /// The most cells whose PVSs fit in `bytes` (4 bytes per entry), by cutting the history
    /// after the fewest merges that get there (3.4.4.1, memory budget).
    pub fn cells_for_memory(&self, bytes: u64) -> usize {
        let n = self.leaf_nodes.len();
        if 4 * self.initial_entries <= bytes {
            return n;
        }
        self.merges.iter().position(|m| 4 * m.entries <= bytes).map_or(1, |k| n - k - 1)
    }

    /// The fewest cells whose c_r stays within `ratio` × the elementary cells' c_r, by
    /// merging as long as it does (3.4.4.1, cost ratio).
    pub fn cells_for_cost_ratio(&self, ratio: f64) -> usize {
        let limit = ratio * self.initial_cost;
        let merges = self.merges.iter().take_while(|m| m.render_cost <= limit).count();
        self.leaf_nodes.len() - merges
    }

    /// PVS entries the whole hierarchy stores when every merged cell keeps the objects all
    /// the elementary cells below it share and each node keeps only what its parent does
    /// not (3.4.4.2): a cell's PVS is what it and its ancestors store.
    pub fn compressed_entries(&self, cells: &ViewCells) -> u64 {
        let n = self.leaf_nodes.len();
        // inter[i]: the objects every elementary cell below node i sees.
        let mut inter: Vec<Vec<u32>> =
            self.leaf_nodes.iter().map(|&l| cells.leaf(l).map_or(vec![], |c| c.pvs.clone())).collect();
        let mut parent = vec![usize::MAX; n + self.merges.len()];
        for m in &self.merges {
            let common: Vec<u32> = inter[m.a].iter().copied().filter(|o| inter[m.b].binary_search(o).is_ok()).collect();
            inter.push(common);
            parent[m.a] = m.into;
            parent[m.b] = m.into;
        }
        (0..inter.len())
            .map(|i| match parent[i] {
                usize::MAX => inter[i].len() as u64,
                p => inter[i].iter().filter(|o| inter[p].binary_search(o).is_err()).count() as u64,
            })
            .sum()
    }

    /// The cluster of every elementary cell after cutting the history at `cells` cells
    /// (as many merges as that takes), numbered 0.. densely.
    pub fn partition(&self, cells: usize) -> Vec<usize> {
        let n = self.leaf_nodes.len();
        let merges = n.saturating_sub(cells.max(1)).min(self.merges.len());
        let mut parent: Vec<usize> = (0..n + merges).collect();
        for m in &self.merges[..merges] {
            parent[m.a] = m.into;
            parent[m.b] = m.into;
        }
        let root = |mut i: usize| {
            while parent[i] != i {
                i = parent[i];
            }
            i
        };
        let mut dense = HashMap::new();
        (0..n)
            .map(|i| {
                let r = root(i);
                let next = dense.len();
                *dense.entry(r).or_insert(next)
            })
            .collect()
    }
}

/// A merge candidate ordered by smallest cost increase.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    delta: f64,
    a: usize,
    b: usize,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap pops the largest: the smallest delta, ties by cluster ids.
        other.delta.total_cmp(&self.delta).then((other.a, other.b).cmp(&(self.a, self.b)))
    }
}

/// Pairs of leaves that share a face of positive area: box cells by matching faces,
/// and pairs with a cut cell by the area of its boundary inside the other.
pub fn neighbours(cells: &ViewCells, leaves: &[usize]) -> Vec<(usize, usize)> {
    let leaf_cells: Vec<&Cell> = leaves.iter().filter_map(|&n| cells.leaf(n)).collect();
    let bounds: Vec<Aabb> = leaf_cells.iter().map(|c| c.bounds).collect();
    let mut pairs = cut_neighbours(&leaf_cells);
    for axis in 0..3 {
        let mut by_max: HashMap<u32, Vec<usize>> = HashMap::new();
        for (i, b) in bounds.iter().enumerate() {
            by_max.entry(b.max[axis].to_bits()).or_default().push(i);
        }
        for (j, b) in bounds.iter().enumerate() {
            for &i in by_max.get(&b.min[axis].to_bits()).into_iter().flatten() {
                let a = &bounds[i];
                let overlap = (0..3).filter(|&k| k != axis).all(|k| a.max[k] > b.min[k] && a.min[k] < b.max[k]);
                let boxes = leaf_cells[i].cuts.is_empty() && leaf_cells[j].cuts.is_empty();
                if overlap && boxes {
                    pairs.push((i.min(j), i.max(j)));
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// The neighbour pairs that involve a cell cut by an oblique plane: candidates are
/// pairs whose bounding boxes meet; a pair counts when the cut cell's boundary has
/// area inside the other cell.
fn cut_neighbours(cells: &[&Cell]) -> Vec<(usize, usize)> {
    let cut: Vec<usize> = (0..cells.len()).filter(|&i| !cells[i].cuts.is_empty()).collect();
    let polytopes: Vec<Option<Polytope>> =
        cut.par_iter().map(|&i| Polytope::from_cuts(&cells[i].bounds, &cells[i].cuts)).collect();
    cut.par_iter()
        .zip(&polytopes)
        .flat_map_iter(|(&i, poly)| {
            let a = &cells[i].bounds;
            let tol = 1e-5 * (a.max - a.min).length();
            (0..cells.len())
                .filter(move |&j| {
                    let b = &cells[j].bounds;
                    j != i && (0..3).all(|k| a.max[k] >= b.min[k] - tol && a.min[k] <= b.max[k] + tol)
                })
                .filter(move |&j| {
                    let Some(p) = poly else { return false };
                    let region: Vec<Plane> =
                        box_planes(&cells[j].bounds).into_iter().chain(cells[j].cuts.iter().copied()).collect();
                    p.contact_area(&region) > p.area_tolerance()
                })
                .map(move |j| (i.min(j), i.max(j)))
        })
        .collect()
}

/// Merges the leaves of `cells` down to one cell, recording the history.
pub fn merge(cells: &ViewCells, objects: &[ObjectInfo], model: &RenderCostModel) -> MergeHistory {
    let leaf_nodes = cells.leaf_nodes();
    let total = volume(&cells.view_space);
    let mut clusters: Vec<Cluster> = leaf_nodes
        .iter()
        .filter_map(|&n| cells.leaf(n))
        .map(|c| Cluster {
            volume: c.volume,
            bounds: c.bounds,
            pvs: c.pvs.clone(),
            cost: c.cost,
            neighbours: vec![],
            alive: true,
        })
        .collect();
    for (a, b) in neighbours(cells, &leaf_nodes) {
        clusters[a].neighbours.push(b);
        clusters[b].neighbours.push(a);
    }
    let initial_cost: f64 = clusters.iter().map(|c| c.volume * c.cost).sum::<f64>() / total;
    let pairs: Vec<(usize, usize)> = (0..clusters.len())
        .flat_map(|a| clusters[a].neighbours.iter().filter(move |&&b| a < b).map(move |&b| (a, b)))
        .collect();
    let mut queue: BinaryHeap<Candidate> = pairs
        .par_iter()
        .map(|&(a, b)| Candidate { delta: merged(&clusters[a], &clusters[b], objects, model).1 / total, a, b })
        .collect::<Vec<_>>()
        .into();
    let mut merges = vec![];
    let mut render_cost = initial_cost;
    let initial_entries: u64 = clusters.iter().map(|c| c.pvs.len() as u64).sum();
    let mut entries = initial_entries;
    while let Some(Candidate { delta, a, b }) = queue.pop() {
        if !clusters[a].alive || !clusters[b].alive {
            continue;
        }
        let (mut z, _) = merged(&clusters[a], &clusters[b], objects, model);
        let into = clusters.len();
        let mut around: Vec<usize> = clusters[a]
            .neighbours
            .iter()
            .chain(&clusters[b].neighbours)
            .copied()
            .filter(|&n| n != a && n != b)
            .collect();
        around.sort_unstable();
        around.dedup();
        for &n in &around {
            let list = &mut clusters[n].neighbours;
            list.retain(|&m| m != a && m != b);
            list.push(into);
        }
        z.neighbours = around.clone();
        entries = entries + z.pvs.len() as u64 - clusters[a].pvs.len() as u64 - clusters[b].pvs.len() as u64;
        clusters[a].alive = false;
        clusters[b].alive = false;
        clusters.push(z);
        render_cost += delta;
        merges.push(Merge { a, b, into, render_cost, entries });
        let z = &clusters[into];
        let deltas: Vec<f64> = around.par_iter().map(|&n| merged(z, &clusters[n], objects, model).1 / total).collect();
        for (n, d) in around.into_iter().zip(deltas) {
            queue.push(Candidate { delta: d, a: n.min(into), b: n.max(into) });
        }
    }
    MergeHistory { leaf_nodes, merges, initial_cost, initial_entries }
}

/// The union of two clusters and Vol·r increase of forming it.
fn merged(x: &Cluster, y: &Cluster, objects: &[ObjectInfo], model: &RenderCostModel) -> (Cluster, f64) {
    let mut pvs = Vec::with_capacity(x.pvs.len() + y.pvs.len());
    let (mut i, mut j) = (0, 0);
    while i < x.pvs.len() || j < y.pvs.len() {
        let next = match (x.pvs.get(i), y.pvs.get(j)) {
            (Some(&p), Some(&q)) if p == q => {
                i += 1;
                j += 1;
                p
            }
            (Some(&p), Some(&q)) if p < q => {
                i += 1;
                p
            }
            (Some(&p), None) => {
                i += 1;
                p
            }
            (_, Some(&q)) => {
                j += 1;
                q
            }
            (None, None) => unreachable!("loop condition"),
        };
        pvs.push(next);
    }
    let bounds = Aabb { min: x.bounds.min.min(y.bounds.min), max: x.bounds.max.max(y.bounds.max) };
    let cost = pvs.iter().map(|&o| object_cost(objects, o, model, &bounds)).sum();
    let volume = x.volume + y.volume;
    let delta = volume * cost - x.volume * x.cost - y.volume * y.cost;
    (Cluster { volume, bounds, pvs, cost, neighbours: vec![], alive: true }, delta)
}
