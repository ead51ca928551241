//! `nohc` — Near Optimal Hierarchical Culling (Guthe et al. 2006; thesis 2.4.3.1,
//! 4.2.2): a query is issued only when its expected benefit exceeds its cost under a
//! calibrated hardware model.
//!
//! The occlusion estimate accumulates the screen coverage of the objects rendered so far
//! in the frame (eq. 2.7): c_scr ← c_scr + (1 − c_scr)·c(O), with c(O) the share of the
//! screen covered by the projected box of O. The hardware model is the device profile's
//! own cost parameters — in the simulator the calibration is exact, NOHC's best case.
//!
//! Where the reference text is silent, the choices made here:
//! - probability that a node is occluded: c_scr for a previously invisible node, c_scr²
//!   for a previously visible one (visibility is coherent);
//! - render cost of a node: its draw calls, triangles and (covered and shaded) fragments
//!   of its projected box; query cost: the query, its fragments, and two state changes
//!   (into query mode and back), on both CPU and GPU;
//! - a query is issued when p_occluded · render cost > query cost; otherwise the node is
//!   rendered (leaves) or traversed (interior nodes) without one;
//! - queries are interleaved with rendering like CHC's; previously visible leaves are
//!   rendered at once and queried, when worth it, for the next frame.

use crate::culler::{
    eye_near, in_frustum, render_leaf, visit, Culler, DistanceQueue, FrameInput, FrameReport, QueryQueue, QueryRecord,
};
use crate::hierarchy::NodeId;
use crate::visibility::NodeVisibility;
use vislab_raster::device::{CostProfile, Device};
use vislab_raster::Aabb;

pub struct Nohc {
    pub profile: CostProfile,
    pub width: u32,
    pub height: u32,
    pub threshold: u64,
    vis: NodeVisibility,
}

impl Nohc {
    pub fn new(profile: CostProfile, width: u32, height: u32, threshold: u64) -> Self {
        Nohc { profile, width, height, threshold, vis: NodeVisibility::default() }
    }

    /// Share of the screen the projected box covers (1 when it reaches behind the eye).
    fn coverage(input: &FrameInput<'_>, b: &Aabb, aspect: f32) -> f64 {
        let vp = input.camera.view_projection(aspect);
        let (mut lo, mut hi) = (glam::Vec2::splat(f32::INFINITY), glam::Vec2::splat(f32::NEG_INFINITY));
        for p in b.clip_corners(&vp) {
            if p.w <= input.camera.near {
                return 1.0;
            }
            let ndc = glam::Vec2::new(p.x, p.y) / p.w;
            lo = lo.min(ndc);
            hi = hi.max(ndc);
        }
        let lo = lo.clamp(glam::Vec2::splat(-1.0), glam::Vec2::ONE);
        let hi = hi.clamp(glam::Vec2::splat(-1.0), glam::Vec2::ONE);
        ((hi - lo).max(glam::Vec2::ZERO).element_product() / 4.0) as f64
    }

    /// Whether a query on `n` pays off: p_occluded · render cost > query cost.
    fn query_feasible(&self, input: &FrameInput<'_>, n: NodeId, c_scr: f64, was_visible: bool) -> bool {
        let p = &self.profile;
        let h = input.hierarchy;
        let node = h.node(n);
        let aspect = self.width as f32 / self.height as f32;
        let pixels = Self::coverage(input, &node.bounds, aspect) * (self.width * self.height) as f64;
        let draws = h.objects_of(n).len() as f64;
        let render = draws * (p.cpu_draw_us + p.gpu_draw_us)
            + node.triangles as f64 * p.gpu_triangle_ns * 1e-3
            + pixels * (p.gpu_fragment_ns + p.gpu_shaded_fragment_ns) * 1e-3;
        let query = p.cpu_query_us
            + p.gpu_query_us
            + pixels * p.gpu_query_fragment_ns * 1e-3
            + 2.0 * (p.cpu_state_change_us + p.gpu_state_change_us);
        let p_occluded = if was_visible { c_scr * c_scr } else { c_scr };
        p_occluded * render > query
    }

    fn traverse(
        &mut self,
        input: &FrameInput<'_>,
        n: NodeId,
        queue: &mut DistanceQueue,
        c_scr: &mut f64,
        device: &mut dyn Device,
        report: &mut FrameReport,
    ) {
        let h = input.hierarchy;
        match h.node(n).children {
            Some(children) if !h.is_leaf(n) => {
                children.iter().for_each(|&c| queue.push(h, input.camera.position, c, false))
            }
            _ => {
                render_leaf(h, n, device, report);
                let aspect = self.width as f32 / self.height as f32;
                let c = Self::coverage(input, &h.node(n).bounds, aspect);
                *c_scr += (1.0 - *c_scr) * c; // eq. 2.7
            }
        }
    }
}

impl Culler for Nohc {
    fn name(&self) -> String {
        "nohc".into()
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        let (h, frame) = (input.hierarchy, input.frame);
        self.vis.begin_frame(h, frame);
        let mut report = FrameReport::default();
        let mut c_scr = 0.0;
        let mut distance_queue = DistanceQueue::default();
        let mut query_queue = QueryQueue::default();
        distance_queue.push(h, input.camera.position, h.root(), false);
        while !distance_queue.is_empty() || !query_queue.is_empty() {
            while let Some((n, pixels, was_visible)) = query_queue.next_result(device, distance_queue.is_empty()) {
                let visible = pixels > self.threshold;
                report.queries.push(QueryRecord { nodes: vec![n], visible });
                if self.vis.apply_result(h, n, visible, was_visible, frame) {
                    self.traverse(input, n, &mut distance_queue, &mut c_scr, device, &mut report);
                }
            }
            let Some((n, _)) = distance_queue.pop() else { continue };
            visit(device);
            let Some(was_visible) = self.vis.enter(n, frame, in_frustum(input, n)) else { continue };
            let near = eye_near(input, &h.node(n).bounds);
            if !was_visible {
                if !near && self.query_feasible(input, n, c_scr, false) {
                    query_queue.push(n, device.issue_query(&[h.node(n).bounds]), false);
                } else {
                    self.vis.pull_up(h, n);
                    self.traverse(input, n, &mut distance_queue, &mut c_scr, device, &mut report);
                }
            } else {
                if h.is_leaf(n) {
                    if !near && self.query_feasible(input, n, c_scr, true) {
                        query_queue.push(n, device.issue_query(&[h.node(n).bounds]), true);
                    } else {
                        self.vis.pull_up(h, n);
                    }
                }
                self.traverse(input, n, &mut distance_queue, &mut c_scr, device, &mut report);
            }
        }
        self.vis.end_frame(h);
        report
    }
}
