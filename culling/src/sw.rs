//! `sw` — hierarchical stop-and-wait occlusion culling: visit nodes front to back, query
//! each, wait for the answer, descend into visible nodes. Exact visibility per frame, no
//! use of coherence, and every query's latency is paid in full (thesis 2.4.3.1).

use crate::culler::{
    eye_near, in_frustum, render_leaf, visit, Culler, DistanceQueue, FrameInput, FrameReport, QueryRecord,
};
use vislab_raster::device::Device;

/// Stop-and-wait with a visible-pixel `threshold` (0: conservative).
#[derive(Default)]
pub struct StopAndWait {
    pub threshold: u64,
}

impl Culler for StopAndWait {
    fn name(&self) -> String {
        "sw".into()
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
            let b = h.node(n).bounds;
            if !eye_near(input, &b) {
                let q = device.issue_query(&[b]);
                let visible = device.wait(q) > self.threshold;
                report.queries.push(QueryRecord { nodes: vec![n], visible });
                if !visible {
                    continue;
                }
            }
            match h.node(n).children {
                Some(children) if !h.is_leaf(n) => children.iter().for_each(|&c| queue.push(h, eye, c, false)),
                _ => render_leaf(h, n, device, &mut report),
            }
        }
        report
    }
}
