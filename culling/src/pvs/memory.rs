//! The memory cost of a visibility description, thesis eq. 3.3–3.4:
//! c_m = M_V + M_O + M_PVS with M_PVS = Σ_V Σ_{o ∈ PVS_V} m_e.

/// Bytes per view cell, per object and per PVS entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryModel {
    /// A kD leaf: its box (24 B) and PVS reference (8 B), plus its share of the inner
    /// nodes (8 B).
    pub view_cell: u64,
    /// A BVH leaf: its box (24 B) and triangle range (8 B), plus its share of the inner
    /// nodes (8 B).
    pub object: u64,
    /// m_e: one 32-bit object identifier.
    pub entry: u64,
}

impl Default for MemoryModel {
    fn default() -> Self {
        MemoryModel { view_cell: 40, object: 40, entry: 4 }
    }
}

impl MemoryModel {
    /// c_m of `cells` view cells, `objects` objects and `entries` PVS entries (eq. 3.3).
    pub fn bytes(&self, cells: u64, objects: u64, entries: u64) -> u64 {
        self.view_cell * cells + self.object * objects + self.entry * entries
    }
}

/// A memory budget for AV-S: stop once the cells, their PVS entries and a fixed object
/// partition need `budget` bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryLimit {
    pub model: MemoryModel,
    pub objects: u64,
    pub budget: u64,
}
