//! The kD-tree baselines of thesis 3.4.5.3: spatial median splits along a cycling axis
//! (KD-CASM) or the longest axis (KD-LASM), breadth-first; and KD-VT, longest-axis median
//! splits depth-first that stop when a cell's PVS has fewer entries than a threshold
//! (Saona-Vázquez et al. 1999, Nirenstein and Blake 2004), also breadth-first.

use super::bsp::{ObjectInfo, ViewCells};
use super::render_cost::RenderCostModel;
use super::sampling::Segment;
use std::collections::VecDeque;
use vislab_raster::Aabb;

/// Which axis a median split uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// x, y, z by depth in the tree.
    Cycling,
    /// The longest side of the cell.
    Longest,
}

/// The order cells are split in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    BreadthFirst,
    DepthFirst,
}

/// A kD baseline's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KdParams {
    pub axis: Axis,
    pub order: Order,
    pub max_cells: usize,
    /// KD-VT: cells whose PVS has fewer entries are not split.
    pub pvs_threshold: Option<usize>,
}

impl KdParams {
    pub fn casm(max_cells: usize) -> KdParams {
        KdParams { axis: Axis::Cycling, order: Order::BreadthFirst, max_cells, pvs_threshold: None }
    }

    pub fn lasm(max_cells: usize) -> KdParams {
        KdParams { axis: Axis::Longest, order: Order::BreadthFirst, max_cells, pvs_threshold: None }
    }

    /// KD-VT with a PVS threshold of `threshold` entries, depth- or breadth-first.
    pub fn vt(max_cells: usize, threshold: usize, order: Order) -> KdParams {
        KdParams { axis: Axis::Longest, order, max_cells, pvs_threshold: Some(threshold) }
    }
}

/// Builds a kD baseline subdivision of `view_space`.
pub fn subdivide(
    view_space: Aabb,
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
    params: &KdParams,
) -> ViewCells {
    let mut cells = ViewCells::new(view_space, segments, objects, model);
    let mut pending = VecDeque::from([(0usize, 0usize)]);
    let mut leaves = 1;
    while leaves < params.max_cells {
        let next = match params.order {
            Order::BreadthFirst => pending.pop_front(),
            Order::DepthFirst => pending.pop_back(),
        };
        let Some((node, depth)) = next else { break };
        let Some(cell) = cells.leaf(node) else { continue };
        if params.pvs_threshold.is_some_and(|t| cell.pvs.len() < t) {
            continue;
        }
        let b = cell.bounds;
        let e = b.max - b.min;
        let axis = match params.axis {
            Axis::Cycling => depth % 3,
            Axis::Longest => e.max_position(),
        };
        if e[axis] <= 1e-5 * (1.0 + b.max[axis].abs()) {
            continue;
        }
        let children = cells.split(node, axis, 0.5 * (b.min[axis] + b.max[axis]), segments, objects, model);
        leaves += 1;
        // Depth-first pops the last pushed: the lower half first.
        for &c in children.iter().rev() {
            pending.push_back((c, depth + 1));
        }
    }
    cells
}
