//! `vfc` — hierarchical view-frustum culling: every leaf in the frustum is collected in a
//! render queue, sorted by material and drawn, as an engine without occlusion culling
//! does. The baseline every occlusion culling method must beat.

use crate::culler::{in_frustum, render_sorted, visit, Culler, DistanceQueue, FrameInput, FrameReport};
use vislab_raster::device::Device;

#[derive(Default)]
pub struct Vfc;

impl Culler for Vfc {
    fn name(&self) -> String {
        "vfc".into()
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        render_frustum(input, device, &|_| true)
    }
}

/// Draws, sorted by material, every object that `keep` accepts in the leaves inside the
/// frustum; VFC keeps all, PVS rendering those of the camera's cell.
pub fn render_frustum(input: &FrameInput<'_>, device: &mut dyn Device, keep: &dyn Fn(u32) -> bool) -> FrameReport {
    let h = input.hierarchy;
    let eye = input.camera.position;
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
                render_queue.extend(h.objects_of(n).iter().copied().filter(|&o| keep(o)));
                if render_queue.len() > before || h.objects_of(n).is_empty() {
                    report.rendered_leaves.push(n);
                }
            }
        }
    }
    render_sorted(input, &mut render_queue, device);
    report
}
