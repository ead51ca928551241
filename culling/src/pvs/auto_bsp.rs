//! The auto-partition BSP baseline of thesis 3.4.5.3 (Teller 1992): split a cell by the
//! plane of the largest polygon that intersects it, breadth-first, and stop where no
//! polygon is left. Cells here are boxes, so only axis-aligned polygons (within 10⁻⁴ of
//! an axis) are candidates — in the procedural scenes nearly all of them are.

use super::bsp::{ObjectInfo, ViewCells};
use super::geometry_planes::world_triangles;
use super::render_cost::RenderCostModel;
use super::sampling::Segment;
use std::collections::VecDeque;
use vislab_raster::{Aabb, Scene};

/// An axis-aligned scene triangle: its plane and extent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polygon {
    pub axis: usize,
    pub position: f32,
    pub area: f32,
    pub bounds: Aabb,
}

/// The axis-aligned triangles of `scene` at `frame`, largest first.
pub fn polygons(scene: &Scene, frame: u32) -> Vec<Polygon> {
    let mut out = vec![];
    for [a, b, c] in world_triangles(scene, frame) {
        let n = (b - a).cross(c - a);
        let area = 0.5 * n.length();
        let n = n.normalize_or_zero();
        let axis = n.abs().max_position();
        if area > 0.0 && n[axis].abs() > 1.0 - 1e-4 {
            let bounds = Aabb { min: a.min(b).min(c), max: a.max(b).max(c) };
            out.push(Polygon { axis, position: (a[axis] + b[axis] + c[axis]) / 3.0, area, bounds });
        }
    }
    out.sort_by(|x, y| y.area.total_cmp(&x.area));
    out
}

/// Whether a polygon's plane cuts the cell's interior and the polygon meets the cell.
fn cuts(p: &Polygon, cell: &Aabb) -> bool {
    let inside = p.position > cell.min[p.axis] && p.position < cell.max[p.axis];
    let overlaps =
        (0..3).filter(|&k| k != p.axis).all(|k| p.bounds.max[k] > cell.min[k] && p.bounds.min[k] < cell.max[k]);
    inside && overlaps
}

/// Builds the auto-partition BSP of `view_space` with at most `max_cells` cells.
pub fn subdivide(
    view_space: Aabb,
    polygons: &[Polygon],
    segments: &[Segment],
    objects: &[ObjectInfo],
    model: &RenderCostModel,
    max_cells: usize,
) -> ViewCells {
    let mut cells = ViewCells::new(view_space, segments, objects, model);
    // Each pending leaf carries the polygons (indices, largest first) that still cut it.
    let root: Vec<u32> = (0..polygons.len() as u32).filter(|&i| cuts(&polygons[i as usize], &view_space)).collect();
    let mut pending = VecDeque::from([(0usize, root)]);
    let mut leaves = 1;
    while leaves < max_cells {
        let Some((node, candidates)) = pending.pop_front() else { break };
        let Some(&first) = candidates.first() else { continue };
        let p = polygons[first as usize];
        let children = cells.split(node, p.axis, p.position, segments, objects, model);
        leaves += 1;
        for c in children {
            let bounds = cells.leaf(c).map(|l| l.bounds).unwrap_or(view_space);
            let left: Vec<u32> = candidates.iter().copied().filter(|&i| cuts(&polygons[i as usize], &bounds)).collect();
            pending.push_back((c, left));
        }
    }
    cells
}
