//! An online culling algorithm restricted to the PVS of the camera's view cell (thesis
//! 6.2.1): every object carries a flag saying whether it is potentially visible, and the
//! algorithm's hierarchical traversal processes only flagged objects — nodes without one
//! are skipped as if outside the frustum, and unflagged objects are never drawn.
//! Outside every view cell the algorithm runs unrestricted.

use super::file::PvsCells;
use crate::culler::{Culler, FrameInput, FrameReport};
use crate::pkeep::PKeep;
use std::sync::Arc;
use vislab_raster::device::{CpuWork, Device, FrameStats, QueryHandle, RenderState};
use vislab_raster::{Aabb, Camera};

pub struct PvsRestricted {
    pub cells: Arc<PvsCells>,
    pub inner: Box<dyn Culler + Send>,
}

impl Culler for PvsRestricted {
    fn name(&self) -> String {
        format!("{}-pvs", self.inner.name())
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        let Some(cell) = self.cells.cell_at(input.camera.position) else {
            return self.inner.render_frame(input, device);
        };
        let pvs = &self.cells.pvs[cell];
        let h = input.hierarchy;
        // A node is potentially visible when its contiguous object range holds a flagged
        // object: prefix counts over the hierarchy's object order answer that per node.
        let mut prefix = vec![0u32; h.objects.len() + 1];
        for (i, o) in h.objects.iter().enumerate() {
            prefix[i + 1] = prefix[i] + pvs.binary_search(o).is_ok() as u32;
        }
        let flags: Vec<bool> =
            h.nodes.iter().map(|n| prefix[n.objects.end as usize] > prefix[n.objects.start as usize]).collect();
        let restricted = FrameInput {
            hierarchy: h,
            camera: input.camera,
            frustum: input.frustum,
            frame: input.frame,
            visible_leaves: input.visible_leaves,
            materials: input.materials,
            potentially_visible: Some(&flags),
        };
        self.inner.render_frame(&restricted, &mut FlaggedDraws { device, pvs })
    }

    fn p_keep(&self) -> Option<&PKeep> {
        self.inner.p_keep()
    }
}

/// A device that drops draws of objects outside `pvs` (sorted).
struct FlaggedDraws<'a> {
    device: &'a mut dyn Device,
    pvs: &'a [u32],
}

impl Device for FlaggedDraws<'_> {
    fn begin_frame(&mut self, camera: &Camera, frame: u32) {
        self.device.begin_frame(camera, frame)
    }
    fn set_state(&mut self, state: RenderState) {
        self.device.set_state(state)
    }
    fn draw(&mut self, object: u32) {
        if self.pvs.binary_search(&object).is_ok() {
            self.device.draw(object)
        }
    }
    fn issue_query(&mut self, boxes: &[Aabb]) -> QueryHandle {
        self.device.issue_query(boxes)
    }
    fn poll(&mut self, q: QueryHandle) -> Option<u64> {
        self.device.poll(q)
    }
    fn wait(&mut self, q: QueryHandle) -> u64 {
        self.device.wait(q)
    }
    fn cpu_work(&mut self, work: CpuWork, count: u64) {
        self.device.cpu_work(work, count)
    }
    fn end_frame(&mut self) -> FrameStats {
        self.device.end_frame()
    }
}
