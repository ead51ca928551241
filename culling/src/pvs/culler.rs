//! `pvs` — rendering from precomputed visibility (thesis 6.2.1): the camera's view cell is
//! looked up and only the objects of its PVS that pass view-frustum culling are drawn. A
//! sampled PVS is aggressive: objects the samples missed leave wrong pixels, which the
//! culling experiment counts. Outside every view cell it falls back to plain VFC.

use super::file::PvsCells;
use crate::culler::{Culler, FrameInput, FrameReport};
use crate::vfc::render_frustum;
use std::sync::Arc;
use vislab_raster::device::Device;

pub struct PvsCuller {
    pub cells: Arc<PvsCells>,
}

impl Culler for PvsCuller {
    fn name(&self) -> String {
        "pvs".into()
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        match self.cells.cell_at(input.camera.position) {
            Some(c) => {
                let pvs = &self.cells.pvs[c];
                render_frustum(input, device, &|o| pvs.binary_search(&o).is_ok())
            }
            None => render_frustum(input, device, &|_| true),
        }
    }
}
