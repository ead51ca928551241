//! Evaluation of a view space and object space partition with separate samples (thesis
//! 3.5.6): the PVSs the evaluation segments give, their memory c_m (eq. 3.3–3.4) and the
//! expected render cost c_r (eq. 3.1, p(V) by volume).

use super::bsp::ObjectInfo;
use super::memory::MemoryModel;
use super::render_cost::{volume, RenderCostModel};
use super::sampling::Segment;
use rayon::prelude::*;
use vislab_raster::Aabb;

/// Pushes the cells a segment crosses.
pub type CellsOf<'a> = Box<dyn Fn(&Segment, &mut Vec<u32>) + Sync + 'a>;

/// View cells and objects with dense ids.
pub struct Partition<'a> {
    pub cells: Vec<Aabb>,
    pub cells_of: CellsOf<'a>,
    /// The object of each scene triangle.
    pub object_of_triangle: Vec<u32>,
    pub objects: Vec<ObjectInfo>,
}

/// What evaluation samples say of a partition.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    pub view_cells: usize,
    pub objects: usize,
    pub entries: u64,
    pub memory_bytes: u64,
    /// c_r in µs.
    pub render_cost: f64,
    /// Per cell: p(V) and r(PVS_V) in µs.
    pub cells: Vec<(f64, f64)>,
    /// Sorted object ids per cell.
    pub pvs: Vec<Vec<u32>>,
}

/// Evaluates `partition` of `view_space` with `segments`.
pub fn evaluate(
    partition: &Partition,
    segments: &[Segment],
    view_space: &Aabb,
    model: &RenderCostModel,
    memory: &MemoryModel,
) -> Evaluation {
    let mut seen: Vec<u64> = segments
        .par_iter()
        .flat_map_iter(|s| {
            let mut cells = vec![];
            (partition.cells_of)(s, &mut cells);
            let objects: Vec<u32> = s
                .triangles
                .iter()
                .flatten()
                .filter_map(|&t| partition.object_of_triangle.get(t as usize).copied())
                .collect();
            cells.into_iter().flat_map(move |c| objects.clone().into_iter().map(move |o| ((c as u64) << 32) | o as u64))
        })
        .collect();
    seen.par_sort_unstable();
    seen.dedup();
    let costs: Vec<f64> = seen
        .par_iter()
        .map(|&k| {
            let (c, o) = ((k >> 32) as usize, (k & 0xffff_ffff) as usize);
            let info = &partition.objects[o];
            model.object_cost(info.triangles, &info.bounds, &partition.cells[c])
        })
        .collect();
    let total = volume(view_space).max(f64::MIN_POSITIVE);
    let mut cells: Vec<(f64, f64)> = partition.cells.iter().map(|b| (volume(b) / total, 0.0)).collect();
    let mut pvs = vec![vec![]; partition.cells.len()];
    for (&k, r) in seen.iter().zip(costs) {
        let c = (k >> 32) as usize;
        cells[c].1 += r;
        pvs[c].push((k & 0xffff_ffff) as u32);
    }
    let entries = seen.len() as u64;
    let (n_cells, n_objects) = (partition.cells.len(), partition.objects.len());
    Evaluation {
        view_cells: n_cells,
        objects: n_objects,
        entries,
        memory_bytes: memory.bytes(n_cells as u64, n_objects as u64, entries),
        render_cost: cells.iter().map(|&(p, r)| p * r).sum(),
        cells,
        pvs,
    }
}

/// Dense ids for the leaves of a hierarchy: `dense[node]` (u32::MAX for inner nodes).
pub fn dense_ids(nodes: usize, leaves: &[usize]) -> Vec<u32> {
    let mut dense = vec![u32::MAX; nodes];
    for (i, &l) in leaves.iter().enumerate() {
        dense[l] = i as u32;
    }
    dense
}
