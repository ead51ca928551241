//! `vfc` — hierarchical view-frustum culling: every leaf in the frustum is drawn, front
//! to back. The baseline every occlusion culling method must beat.

use crate::culler::{in_frustum, render_leaf, visit, Culler, DistanceQueue, FrameInput, FrameReport};
use vislab_raster::device::Device;

#[derive(Default)]
pub struct Vfc;

impl Culler for Vfc {
    fn name(&self) -> String {
        "vfc".into()
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        let h = input.hierarchy;
        let eye = input.camera.position;
        let mut report = FrameReport::default();
        let mut queue = DistanceQueue::default();
        queue.push(h, eye, h.root(), false);
        while let Some((n, _)) = queue.pop() {
            visit(device);
            if !in_frustum(input, n) {
                continue;
            }
            match h.node(n).children {
                Some(children) if !h.is_leaf(n) => children.iter().for_each(|&c| queue.push(h, eye, c, false)),
                _ => render_leaf(h, n, device, &mut report),
            }
        }
        report
    }
}
