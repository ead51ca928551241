//! SEQ-k, the sequential baseline of thesis 3.5.6: an SAH object subdivision into k
//! objects, then the visibility-driven view cell construction of 3.4 (AV-S) over those
//! objects until the memory budget is reached.

use super::avs::{self, AvsParams};
use super::bsp::{ObjectInfo, ViewCells};
use super::memory::{MemoryLimit, MemoryModel};
use super::object_space::{ObjectTree, Triangles};
use super::partition_eval::{dense_ids, Partition};
use super::render_cost::RenderCostModel;
use super::sampling::Segment;
use vislab_raster::Aabb;

/// A SEQ-k partition: the objects and AV-S's cells, with the order of its splits.
pub struct Seq {
    pub objects: ObjectTree,
    /// Dense object id of each triangle.
    pub object_of_triangle: Vec<u32>,
    pub infos: Vec<ObjectInfo>,
    pub cells: ViewCells,
}

impl Seq {
    /// Builds SEQ-`k` from `segments` to `budget` bytes of `memory`.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        view_space: Aabb,
        segments: &[Segment],
        tris: &Triangles,
        k: usize,
        model: &RenderCostModel,
        memory: MemoryModel,
        budget: u64,
        avs_params: &AvsParams,
    ) -> Seq {
        let objects = ObjectTree::sah(tris, k);
        let leaves = objects.leaves();
        let dense = dense_ids(objects.nodes.len(), &leaves);
        let object_of_triangle: Vec<u32> = objects.leaf_of.iter().map(|&l| dense[l as usize]).collect();
        let infos: Vec<ObjectInfo> = leaves
            .iter()
            .map(|&l| ObjectInfo { triangles: objects.nodes[l].count as u64, bounds: objects.nodes[l].bounds })
            .collect();
        let remapped: Vec<Segment> = segments
            .iter()
            .map(|s| Segment {
                objects: s.triangles.map(|t| t.and_then(|t| object_of_triangle.get(t as usize).copied())),
                ..*s
            })
            .collect();
        let limit = MemoryLimit { model: memory, objects: infos.len() as u64, budget };
        let params = AvsParams { max_cells: usize::MAX, memory_limit: Some(limit), ..*avs_params };
        let cells = avs::subdivide(view_space, &remapped, &infos, model, &params);
        Seq { objects, object_of_triangle, infos, cells }
    }

    /// The number of view cell splits made.
    pub fn splits(&self) -> usize {
        self.cells.split_order.len()
    }

    /// The partition after the first `splits` view cell splits.
    pub fn partition(&self, splits: usize) -> Partition<'_> {
        let (leaves, group_of) = self.cells.prefix(splits);
        let groups = group_of.iter().copied().max().map_or(0, |g| g + 1);
        let mut bounds = vec![Aabb::EMPTY; groups];
        let mut group_of_node = vec![u32::MAX; self.cells.nodes.len()];
        for (&l, &g) in leaves.iter().zip(&group_of) {
            group_of_node[l] = g as u32;
            if let Some(c) = self.cells.leaf(l) {
                bounds[g] = bounds[g].union(&c.bounds);
            }
        }
        let cells = &self.cells;
        Partition {
            cells: bounds,
            cells_of: Box::new(move |s, out| {
                let start = out.len();
                out.extend(cells.leaves_of(s).into_iter().map(|n| group_of_node[n]));
                out[start..].sort_unstable();
                out.dedup();
            }),
            object_of_triangle: self.object_of_triangle.clone(),
            objects: self.infos.clone(),
        }
    }
}
