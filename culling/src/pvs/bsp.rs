//! The view space partition shared by every construction method: a BSP tree whose
//! leaves are view cells, each with the visibility segments through it and the PVS they
//! give (thesis 3.4.2.2), and the expected render cost c_r of eq. 3.1 evaluated with any
//! set of segments. Axis-aligned planes keep cells boxes; a plane of any other
//! orientation (geometry-aligned, 3.4.3.1) makes them convex polytopes, kept as their
//! bounding box and the oblique half-spaces that cut it down.

use super::polytope::{Plane, Polytope};
use super::render_cost::{volume, RenderCostModel};
use super::sampling::Segment;
use glam::Vec3;
use rayon::prelude::*;
use vislab_raster::Aabb;

/// What the cost model needs to know of an object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectInfo {
    pub triangles: u64,
    pub bounds: Aabb,
}

/// A node of the view space BSP tree.
#[derive(Clone, Debug, PartialEq)]
pub enum BspNode {
    Leaf(Cell),
    /// Split by `plane`: `children[0]` below, `children[1]` above (ties go above).
    Inner {
        plane: Plane,
        children: [usize; 2],
    },
}

/// A view cell: its region, the construction segments through it and its PVS.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The bounding box; the cell itself when `cuts` is empty.
    pub bounds: Aabb,
    /// Oblique planes the cell lies below (it is `bounds` cut down by them).
    pub cuts: Vec<Plane>,
    pub volume: f64,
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
    /// The inner nodes in the order they were split (split k made nodes 2k+1, 2k+2).
    pub split_order: Vec<usize>,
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
                    if clip_cell(s, c).is_some() {
                        out.push(i);
                    }
                }
                BspNode::Inner { plane, children } => {
                    let (da, db) = (plane.distance(s.a), plane.distance(s.b));
                    if da.min(db) < 0.0 {
                        stack.push(children[0]);
                    }
                    if da.max(db) > 0.0 {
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
        let leaves = self.leaf_nodes();
        let identity: Vec<usize> = (0..leaves.len()).collect();
        self.grouped_render_cost(&leaves, &identity, segments, objects, model)
    }

    /// c_r of a partition whose view cells are groups of leaves: `group_of[k]` is the
    /// group (0..) of leaf `leaves[k]`. A group's PVS is what `segments` see through any
    /// of its leaves; its p(V) is their volume, its r̄ uses their bounding box.
    pub fn grouped_render_cost(
        &self,
        leaves: &[usize],
        group_of: &[usize],
        segments: &[Segment],
        objects: &[ObjectInfo],
        model: &RenderCostModel,
    ) -> f64 {
        let total = volume(&self.view_space);
        self.grouped_costs(leaves, group_of, segments, objects, model).iter().map(|&(v, r)| v / total * r).sum()
    }

    /// Per group of leaves (as in [`ViewCells::grouped_render_cost`]): its volume and its
    /// render cost r(PVS) in µs with PVSs from `segments`.
    pub fn grouped_costs(
        &self,
        leaves: &[usize],
        group_of: &[usize],
        segments: &[Segment],
        objects: &[ObjectInfo],
        model: &RenderCostModel,
    ) -> Vec<(f64, f64)> {
        let groups = group_of.iter().copied().max().map_or(0, |g| g + 1);
        let mut node_group = vec![usize::MAX; self.nodes.len()];
        for (&n, &g) in leaves.iter().zip(group_of) {
            node_group[n] = g;
        }
        let mut seen: Vec<(usize, u32)> = segments
            .par_iter()
            .flat_map_iter(|s| {
                let groups: Vec<usize> = self.leaves_of(s).into_iter().map(|n| node_group[n]).collect();
                groups.into_iter().flat_map(move |g| s.objects.into_iter().flatten().map(move |o| (g, o)))
            })
            .collect();
        seen.par_sort_unstable();
        seen.dedup();
        let mut out = vec![(0.0f64, 0.0f64); groups];
        let mut bounds_of: Vec<Option<Aabb>> = vec![None; groups];
        for (&n, &g) in leaves.iter().zip(group_of) {
            if let Some(c) = self.leaf(n) {
                out[g].0 += c.volume;
                bounds_of[g] = Some(match bounds_of[g] {
                    Some(b) => Aabb { min: b.min.min(c.bounds.min), max: b.max.max(c.bounds.max) },
                    None => c.bounds,
                });
            }
        }
        for &(g, o) in seen.iter().filter(|&&(g, _)| g != usize::MAX) {
            out[g].1 += object_cost(objects, o, model, &bounds_of[g].unwrap_or(self.view_space));
        }
        out
    }
}

pub fn object_cost(objects: &[ObjectInfo], o: u32, model: &RenderCostModel, cell: &Aabb) -> f64 {
    objects.get(o as usize).map_or(0.0, |info| model.object_cost(info.triangles, &info.bounds, cell))
}

/// The part of a segment inside a cell, as its end points, if any.
pub fn clip_cell(s: &Segment, c: &Cell) -> Option<(Vec3, Vec3)> {
    let (a, b) = clip(s, &c.bounds)?;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for p in &c.cuts {
        let (da, db) = (p.distance(a), p.distance(b));
        if da >= 0.0 && db >= 0.0 {
            return None;
        }
        if da > 0.0 {
            t0 = t0.max(da / (da - db));
        } else if db > 0.0 {
            t1 = t1.min(da / (da - db));
        }
        if t0 > t1 {
            return None;
        }
    }
    Some((a + (b - a) * t0, a + (b - a) * t1))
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

impl ViewCells {
    /// A partition of one cell holding the segments that meet `view_space`.
    pub fn new(view_space: Aabb, segments: &[Segment], objects: &[ObjectInfo], model: &RenderCostModel) -> ViewCells {
        let all = (0..segments.len() as u32).filter(|&i| clip(&segments[i as usize], &view_space).is_some()).collect();
        let root = make_cell(view_space, all, segments, objects, model);
        ViewCells { view_space, nodes: vec![BspNode::Leaf(root)], split_order: vec![] }
    }

    /// Splits leaf `node` at `axis` = `position`; returns the two new leaves (below,
    /// above). A segment goes to each side it reaches into.
    pub fn split(
        &mut self,
        node: usize,
        axis: usize,
        position: f32,
        segments: &[Segment],
        objects: &[ObjectInfo],
        model: &RenderCostModel,
    ) -> [usize; 2] {
        self.split_by(node, Plane::axis(axis, position), segments, objects, model)
    }

    /// Splits leaf `node` by any plane, as [`ViewCells::split`].
    pub fn split_by(
        &mut self,
        node: usize,
        plane: Plane,
        segments: &[Segment],
        objects: &[ObjectInfo],
        model: &RenderCostModel,
    ) -> [usize; 2] {
        let BspNode::Leaf(cell) = std::mem::replace(&mut self.nodes[node], BspNode::Leaf(empty_cell())) else {
            panic!("split of inner node {node}")
        };
        let side = |below: bool| -> Vec<u32> {
            cell.segments
                .iter()
                .copied()
                .filter(|&i| {
                    clip_cell(&segments[i as usize], &cell).is_some_and(|(a, b)| {
                        let (da, db) = (plane.distance(a), plane.distance(b));
                        if below {
                            da.min(db) < 0.0
                        } else {
                            da.max(db) > 0.0
                        }
                    })
                })
                .collect()
        };
        let [back, front] = regions(&cell, &plane);
        let back = make_region_cell(back, side(true), segments, objects, model);
        let front = make_region_cell(front, side(false), segments, objects, model);
        let children = [self.nodes.len(), self.nodes.len() + 1];
        self.nodes.push(BspNode::Leaf(back));
        self.nodes.push(BspNode::Leaf(front));
        self.nodes[node] = BspNode::Inner { plane, children };
        self.split_order.push(node);
        children
    }

    /// The partition after the first `splits` splits, as groups of the final leaves:
    /// (leaf nodes, group of each) for [`ViewCells::grouped_render_cost`].
    pub fn prefix(&self, splits: usize) -> (Vec<usize>, Vec<usize>) {
        let splits = splits.min(self.split_order.len());
        let mut parent = vec![usize::MAX; self.nodes.len()];
        for (i, n) in self.nodes.iter().enumerate() {
            if let BspNode::Inner { children, .. } = n {
                parent[children[0]] = i;
                parent[children[1]] = i;
            }
        }
        // Nodes that exist after `splits` splits are 0..=2·splits.
        let leaves = self.leaf_nodes();
        let mut dense = std::collections::HashMap::new();
        let group_of = leaves
            .iter()
            .map(|&l| {
                let mut n = l;
                while n > 2 * splits {
                    n = parent[n];
                }
                let next = dense.len();
                *dense.entry(n).or_insert(next)
            })
            .collect();
        (leaves, group_of)
    }

    /// The leaf containing point `p` (ties go above the plane).
    pub fn locate(&self, p: Vec3) -> usize {
        let mut n = 0;
        while let BspNode::Inner { plane, children } = &self.nodes[n] {
            n = children[(plane.distance(p) >= 0.0) as usize];
        }
        n
    }

    /// The leaf at `node`.
    pub fn leaf(&self, node: usize) -> Option<&Cell> {
        match &self.nodes[node] {
            BspNode::Leaf(c) => Some(c),
            BspNode::Inner { .. } => None,
        }
    }

    /// Indices of the leaf nodes.
    pub fn leaf_nodes(&self) -> Vec<usize> {
        (0..self.nodes.len()).filter(|&i| self.leaf(i).is_some()).collect()
    }

    /// PVS storage: 4 bytes per PVS entry and 16 per tree node.
    pub fn memory_bytes(&self) -> u64 {
        self.leaves().map(|c| 4 * c.pvs.len() as u64).sum::<u64>() + 16 * self.nodes.len() as u64
    }
}

/// A box cell with its PVS and r(PVS).
pub fn make_cell(
    bounds: Aabb,
    segs: Vec<u32>,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
) -> Cell {
    make_region_cell(Region { bounds, cuts: vec![], volume: volume(&bounds) }, segs, segments, objects, model)
}

/// A view cell's region: bounding box, oblique cuts and volume.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    pub bounds: Aabb,
    pub cuts: Vec<Plane>,
    pub volume: f64,
}

/// A cell of any region with its PVS and r(PVS) (r̄ from the bounding box).
pub fn make_region_cell(
    region: Region,
    segs: Vec<u32>,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
) -> Cell {
    let mut pvs: Vec<u32> = segs.iter().flat_map(|&i| segments[i as usize].objects.into_iter().flatten()).collect();
    pvs.sort_unstable();
    pvs.dedup();
    let Region { bounds, cuts, volume } = region;
    let cost = pvs.iter().map(|&o| object_cost(objects, o, model, &bounds)).sum();
    Cell { bounds, cuts, volume, segments: segs, pvs, cost }
}

/// The regions below and above `plane` of a cell: box halves for an axis-aligned plane
/// through a box cell, else the two parts of its polytope (an oblique plane becomes a
/// cut of both). A side with no volume is an empty region.
pub fn regions(cell: &Cell, plane: &Plane) -> [Region; 2] {
    let axis = (0..3).find(|&k| plane.normal[k] == 1.0 && plane.normal.length_squared() == 1.0);
    if let (Some(axis), true) = (axis, cell.cuts.is_empty()) {
        let (below, above) = halves(&cell.bounds, axis, plane.offset);
        return [below, above].map(|bounds| Region { bounds, cuts: vec![], volume: volume(&bounds) });
    }
    let parts = Polytope::from_cuts(&cell.bounds, &cell.cuts).map(|p| p.split(plane));
    let [below, above] = parts.unwrap_or([None, None]);
    let oblique = axis.is_none();
    [(below, *plane), (above, plane.flipped())].map(|(part, cut)| match part {
        Some(p) => {
            let mut cuts = cell.cuts.clone();
            if oblique {
                cuts.push(cut);
            }
            Region { bounds: p.bounds(), cuts, volume: p.volume() }
        }
        None => Region { bounds: Aabb { min: cell.bounds.min, max: cell.bounds.min }, cuts: vec![], volume: 0.0 },
    })
}

/// The two halves of a box cut at `axis` = `position`.
pub fn halves(b: &Aabb, axis: usize, position: f32) -> (Aabb, Aabb) {
    let (mut below, mut above) = (*b, *b);
    below.max[axis] = position;
    above.min[axis] = position;
    (below, above)
}

fn empty_cell() -> Cell {
    Cell {
        bounds: Aabb { min: Vec3::ZERO, max: Vec3::ZERO },
        cuts: vec![],
        volume: 0.0,
        segments: vec![],
        pvs: vec![],
        cost: 0.0,
    }
}
