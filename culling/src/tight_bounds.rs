//! Tight bounding volumes (thesis 4.3.4): a node is queried with the boxes of its
//! descendants down to depth d_max instead of its own box, as long as their summed
//! surface area stays within s_max times the node's.

use crate::hierarchy::{NodeId, ObjectHierarchy};
use vislab_raster::Aabb;

/// Parameters with table 4.2's values as defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TightBoundsParams {
    pub max_depth: u32,
    pub max_surface_ratio: f32,
}

impl Default for TightBoundsParams {
    fn default() -> Self {
        TightBoundsParams { max_depth: 3, max_surface_ratio: 1.4 }
    }
}

/// The tight bounding volume of `node`: refined level by level while the next level's
/// total surface area stays within the limit.
pub fn tight_bounds(h: &ObjectHierarchy, node: NodeId, p: TightBoundsParams) -> Vec<Aabb> {
    let limit = h.node(node).bounds.surface_area() * p.max_surface_ratio;
    let mut level = vec![node];
    for _ in 0..p.max_depth {
        let next: Vec<NodeId> =
            level.iter().flat_map(|&n| h.node(n).children.map_or(vec![n], |c| c.to_vec())).collect();
        if next.len() == level.len() {
            break;
        }
        let area: f32 = next.iter().map(|&n| h.node(n).bounds.surface_area()).sum();
        if area > limit {
            break;
        }
        level = next;
    }
    level.iter().map(|&n| h.node(n).bounds).collect()
}

/// Tight bounds of every node, cached; the dynamic branch is recomputed every frame.
#[derive(Clone, Debug, Default)]
pub struct TightBoundsCache {
    boxes: Vec<Option<Vec<Aabb>>>,
}

impl TightBoundsCache {
    /// Forgets the dynamic branch (rebuilt this frame).
    pub fn begin_frame(&mut self, h: &ObjectHierarchy) {
        self.boxes.resize(h.nodes.len(), None);
        self.boxes.truncate(h.nodes.len());
        for n in h.dynamic_nodes() {
            self.boxes[n as usize] = None;
        }
    }

    pub fn get(&mut self, h: &ObjectHierarchy, node: NodeId, p: TightBoundsParams) -> &[Aabb] {
        self.boxes[node as usize].get_or_insert_with(|| tight_bounds(h, node, p))
    }
}
