//! `chc` — Coherent Hierarchical Culling (Bittner et al. 2004; thesis 2.4.3.1, 4.2.1):
//! the unmarked lines of thesis fig. 4.6.
//!
//! Front-to-back traversal with a query queue. Previously visible leaves are rendered at
//! once and queried (every n_av + 1 frames) only to update their classification for the
//! next frame; previously invisible nodes are queried, and the traversal descends into
//! them when the result says visible. Visibility is pulled up to the ancestors. Nodes
//! outside the frustum become invisible.

use crate::culler::{
    eye_near, in_frustum, render_leaf, visit, Culler, DistanceQueue, FrameInput, FrameReport, QueryQueue, QueryRecord,
};
use crate::hierarchy::NodeId;
use crate::visibility::NodeVisibility;
use vislab_raster::device::Device;

/// CHC's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChcParams {
    /// n_av: a visible leaf is assumed visible for this many frames before it is
    /// queried again.
    pub assumed_visible_frames: u32,
    /// A query with more visible pixels than this says visible (0: conservative).
    pub threshold: u64,
}

impl Default for ChcParams {
    fn default() -> Self {
        ChcParams { assumed_visible_frames: 10, threshold: 0 }
    }
}

#[derive(Default)]
pub struct Chc {
    pub params: ChcParams,
    vis: NodeVisibility,
}

impl Chc {
    pub fn new(params: ChcParams) -> Self {
        Chc { params, vis: NodeVisibility::default() }
    }

    fn traverse(
        &mut self,
        input: &FrameInput<'_>,
        n: NodeId,
        queue: &mut DistanceQueue,
        device: &mut dyn Device,
        report: &mut FrameReport,
    ) {
        let h = input.hierarchy;
        match h.node(n).children {
            Some(children) if !h.is_leaf(n) => {
                children.iter().for_each(|&c| queue.push(h, input.camera.position, c, false))
            }
            _ => render_leaf(h, n, device, report),
        }
    }
}

impl Culler for Chc {
    fn name(&self) -> String {
        "chc".into()
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        let (h, frame) = (input.hierarchy, input.frame);
        self.vis.begin_frame(h, frame);
        let mut report = FrameReport::default();
        let mut distance_queue = DistanceQueue::default();
        let mut query_queue = QueryQueue::default();
        distance_queue.push(h, input.camera.position, h.root(), false);
        while !distance_queue.is_empty() || !query_queue.is_empty() {
            // Handle returned queries; wait for one only when there is nothing to traverse.
            while let Some((n, pixels, was_visible)) = query_queue.next_result(device, distance_queue.is_empty()) {
                let visible = pixels > self.params.threshold;
                report.queries.push(QueryRecord { nodes: vec![n], visible });
                if self.vis.apply_result(h, n, visible, was_visible, frame) {
                    self.vis.next_test[n as usize] = frame + self.params.assumed_visible_frames + 1;
                    self.traverse(input, n, &mut distance_queue, device, &mut report);
                }
            }
            let Some((n, _)) = distance_queue.pop() else { continue };
            visit(device);
            let Some(was_visible) = self.vis.enter(n, frame, in_frustum(input, n)) else { continue };
            if eye_near(input, &h.node(n).bounds) {
                self.vis.pull_up(h, n);
                self.traverse(input, n, &mut distance_queue, device, &mut report);
            } else if !was_visible {
                query_queue.push(n, device.issue_query(&[h.node(n).bounds]), false);
            } else {
                if h.is_leaf(n) {
                    if frame >= self.vis.next_test[n as usize] {
                        self.vis.next_test[n as usize] = frame + self.params.assumed_visible_frames + 1;
                        query_queue.push(n, device.issue_query(&[h.node(n).bounds]), true);
                    } else {
                        self.vis.pull_up(h, n);
                    }
                }
                self.traverse(input, n, &mut distance_queue, device, &mut report);
            }
        }
        self.vis.end_frame(h);
        report
    }
}
