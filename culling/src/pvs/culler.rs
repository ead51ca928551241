//! `pvs` — rendering from precomputed visibility (thesis 6.2.1): the camera's view cell is
//! looked up and only the objects of its PVS that pass view-frustum culling are drawn. A
//! sampled PVS is aggressive: objects the samples missed leave wrong pixels, which the
//! culling experiment counts. Outside every view cell it falls back to plain VFC.

use super::file::PvsCells;
use crate::culler::{in_frustum, render_sorted, visit, Culler, DistanceQueue, FrameInput, FrameReport};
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
        let h = input.hierarchy;
        let eye = input.camera.position;
        let pvs = self.cells.cell_at(eye).map(|c| &self.cells.pvs[c]);
        let mut report = FrameReport::default();
        let mut queue = DistanceQueue::default();
        let mut render_queue = vec![];
        queue.push(h, eye, h.root(), false);
        while let Some((n, _)) = queue.pop() {
            visit(device);
            if !in_frustum(input, n) {
                continue;
            }
            match h.node(n).children {
                Some(children) if !h.is_leaf(n) => children.iter().for_each(|&c| queue.push(h, eye, c, false)),
                _ => {
                    let before = render_queue.len();
                    render_queue
                        .extend(h.objects_of(n).iter().filter(|o| pvs.is_none_or(|p| p.binary_search(o).is_ok())));
                    if render_queue.len() > before {
                        report.rendered_leaves.push(n);
                    }
                }
            }
        }
        render_sorted(input, &mut render_queue, device);
        report
    }
}
