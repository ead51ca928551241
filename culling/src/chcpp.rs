//! `chcpp` — CHC++ (thesis chapter 4): the whole of thesis fig. 4.6 and 4.7.
//!
//! On top of CHC: queries for previously invisible nodes collect in the i-queue and are
//! issued in batches of b (one state change per batch) as multi-queries grouped by
//! benefit/cost (eq. 4.3–4.5); queries for previously visible leaves collect in the
//! v-queue and fill the time spent waiting for results, the rest issued at frame end; a
//! visible leaf's first query after it turned visible is scheduled at a random frame
//! within n_av (4.3.3.2); queries use tight bounds (4.3.4); previously frustum-culled
//! nodes keep their classification (4.3.5); visible nodes go through a render queue
//! sorted by material before each query batch (4.3.2.3). Each part can be switched off.
//!
//! The main loop, [`ChcPlusPlus::render_frame`], maps line by line to fig. 4.6; the
//! functions below it carry the names of fig. 4.7.

use crate::culler::{
    eye_near, hash_random, in_frustum, render_sorted, visit, Culler, DistanceQueue, FrameInput, FrameReport,
    QueryRecord,
};
use crate::hierarchy::NodeId;
use crate::pkeep::{next_group_size, PKeep, PKeepModel};
use crate::tight_bounds::{TightBoundsCache, TightBoundsParams};
use crate::visibility::NodeVisibility;
use std::collections::VecDeque;
use vislab_raster::device::{Device, QueryHandle};

/// The parts of CHC++ that can be switched off for ablation (thesis fig. 4.9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Components {
    /// B: batching of previously invisible (i-queue) and visible (v-queue) queries.
    pub batching: bool,
    /// R: randomized first query of a node that turned visible.
    pub randomization: bool,
    /// TB: tight bounding volumes.
    pub tight_bounds: bool,
    /// MQ: multi-queries.
    pub multi_queries: bool,
    /// PFC: previously frustum-culled nodes keep their classification.
    pub frustum_handling: bool,
    /// RQ: render queue sorted by material.
    pub render_queue: bool,
}

impl Components {
    pub const ALL: Components = Components {
        batching: true,
        randomization: true,
        tight_bounds: true,
        multi_queries: true,
        frustum_handling: true,
        render_queue: true,
    };
    pub const NONE: Components = Components {
        batching: false,
        randomization: false,
        tight_bounds: false,
        multi_queries: false,
        frustum_handling: false,
        render_queue: false,
    };

    /// Switches a component off by its abbreviation (B, R, TB, MQ, PFC, RQ).
    pub fn without(mut self, name: &str) -> Option<Components> {
        match name {
            "B" => self.batching = false,
            "R" => self.randomization = false,
            "TB" => self.tight_bounds = false,
            "MQ" => self.multi_queries = false,
            "PFC" => self.frustum_handling = false,
            "RQ" => self.render_queue = false,
            _ => return None,
        }
        Some(self)
    }
}

/// CHC++ parameters; defaults are thesis table 4.2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChcPlusPlusParams {
    /// n_av, assumed visible frames.
    pub assumed_visible_frames: u32,
    /// b, the previously invisible nodes batch size.
    pub batch_size: usize,
    pub tight_bounds: TightBoundsParams,
    pub p_keep: PKeepModel,
    /// A query with more visible pixels than this says visible (0: conservative).
    pub threshold: u64,
    pub components: Components,
    /// Seed of the randomized query schedule.
    pub seed: u64,
}

impl Default for ChcPlusPlusParams {
    fn default() -> Self {
        ChcPlusPlusParams {
            assumed_visible_frames: 10,
            batch_size: 50,
            tight_bounds: TightBoundsParams::default(),
            p_keep: PKeepModel::Measured,
            threshold: 0,
            components: Components::ALL,
            seed: 1,
        }
    }
}

/// A query in flight: its nodes (several for a multi-query) and whether each was
/// previously visible.
struct Pending {
    nodes: Vec<(NodeId, bool)>,
    query: QueryHandle,
}

pub struct ChcPlusPlus {
    pub params: ChcPlusPlusParams,
    vis: NodeVisibility,
    pub p_keep: PKeep,
    tight: TightBoundsCache,
}

/// One frame's working state: the queues of thesis fig. 4.3.
struct Queues {
    distance: DistanceQueue,
    query: VecDeque<Pending>,
    /// Previously invisible nodes waiting to be queried, with their persistence.
    i_queue: Vec<NodeId>,
    /// Previously visible leaves waiting to be queried.
    v_queue: VecDeque<NodeId>,
    /// Objects waiting to be drawn.
    render: Vec<u32>,
    report: FrameReport,
}

impl ChcPlusPlus {
    pub fn new(params: ChcPlusPlusParams) -> Self {
        ChcPlusPlus {
            params,
            vis: NodeVisibility::default(),
            p_keep: PKeep::new(params.p_keep),
            tight: TightBoundsCache::default(),
        }
    }

    fn c(&self) -> Components {
        self.params.components
    }

    /// Fig. 4.7 `TraverseNode`: render a leaf, or push the children.
    fn traverse_node(
        &mut self,
        input: &FrameInput<'_>,
        n: NodeId,
        keep_old: bool,
        q: &mut Queues,
        device: &mut dyn Device,
    ) {
        let h = input.hierarchy;
        match h.node(n).children {
            Some(children) if !h.is_leaf(n) => {
                children.iter().for_each(|&c| q.distance.push(h, input.camera.position, c, keep_old))
            }
            _ => {
                q.report.rendered_leaves.push(n);
                if self.c().render_queue {
                    q.render.extend_from_slice(h.objects_of(n));
                } else {
                    h.objects_of(n).iter().for_each(|&o| device.draw(o));
                }
            }
        }
    }

    /// Draws the render queue sorted by material (4.3.2.3), before a query batch.
    fn flush_render_queue(input: &FrameInput<'_>, q: &mut Queues, device: &mut dyn Device) {
        render_sorted(input, &mut q.render, device);
    }

    /// Issues one query over the (tight) bounds of `nodes`.
    fn issue_query(
        &mut self,
        input: &FrameInput<'_>,
        nodes: Vec<(NodeId, bool)>,
        q: &mut Queues,
        device: &mut dyn Device,
    ) {
        let h = input.hierarchy;
        let mut boxes = vec![];
        for &(n, _) in &nodes {
            if self.c().tight_bounds {
                boxes.extend_from_slice(self.tight.get(h, n, self.params.tight_bounds));
            } else {
                boxes.push(h.node(n).bounds);
            }
        }
        let query = device.issue_query(&boxes);
        q.query.push_back(Pending { nodes, query });
    }

    /// Fig. 4.7 `QueryPreviouslyInvisibleNode`: collect in the i-queue, issue a batch
    /// when it is full.
    fn query_previously_invisible_node(
        &mut self,
        input: &FrameInput<'_>,
        n: NodeId,
        q: &mut Queues,
        device: &mut dyn Device,
    ) {
        q.i_queue.push(n);
        let batch = if self.c().batching { self.params.batch_size.max(1) } else { 1 };
        if q.i_queue.len() >= batch {
            self.issue_multi_queries(input, q, device);
        }
    }

    /// Fig. 4.7 `IssueMultiQueries`: the i-queue as multi-queries, most likely to stay
    /// invisible first, each group as large as maximises eq. 4.5.
    fn issue_multi_queries(&mut self, input: &FrameInput<'_>, q: &mut Queues, device: &mut dyn Device) {
        if q.i_queue.is_empty() {
            return;
        }
        Self::flush_render_queue(input, q, device);
        let frame = input.frame;
        let mut nodes: Vec<(f64, NodeId)> =
            q.i_queue.drain(..).map(|n| (self.p_keep.p(self.vis.persistence(n, frame)), n)).collect();
        if !self.c().multi_queries {
            for (_, n) in nodes {
                self.issue_query(input, vec![(n, false)], q, device);
            }
            return;
        }
        nodes.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut rest = &nodes[..];
        while !rest.is_empty() {
            let p: Vec<f64> = rest.iter().map(|x| x.0).collect();
            let j = next_group_size(&p).max(1);
            let group: Vec<(NodeId, bool)> = rest[..j].iter().map(|x| (x.1, false)).collect();
            self.issue_query(input, group, q, device);
            rest = &rest[j..];
        }
    }

    /// Fig. 4.7 `HandleReturnedQuery`.
    fn handle_returned_query(
        &mut self,
        input: &FrameInput<'_>,
        p: Pending,
        pixels: u64,
        q: &mut Queues,
        device: &mut dyn Device,
    ) {
        let (h, frame) = (input.hierarchy, input.frame);
        let visible = pixels > self.params.threshold;
        q.report.queries.push(QueryRecord { nodes: p.nodes.iter().map(|x| x.0).collect(), visible });
        if visible && p.nodes.len() > 1 {
            // A failed multi-query: query the nodes one by one.
            Self::flush_render_queue(input, q, device);
            for node in p.nodes {
                self.issue_query(input, vec![node], q, device);
            }
            return;
        }
        for (n, was_visible) in p.nodes {
            self.p_keep.record(self.vis.persistence(n, frame), visible == was_visible);
            if self.vis.apply_result(h, n, visible, was_visible, frame) {
                self.schedule_first_test(n, frame);
                self.traverse_node(input, n, false, q, device);
            }
        }
    }

    /// Fig. 4.6 `QueryReasonable` for a previously visible leaf: every n_av + 1 frames.
    fn query_reasonable(&mut self, n: NodeId, frame: u32) -> bool {
        if frame < self.vis.next_test[n as usize] {
            return false;
        }
        self.vis.next_test[n as usize] = frame + self.params.assumed_visible_frames + 1;
        true
    }

    /// 4.3.3.2: after a node turned visible, its first query comes at a random frame
    /// within n_av (with R), or after the regular n_av frames (without).
    fn schedule_first_test(&mut self, n: NodeId, frame: u32) {
        let n_av = self.params.assumed_visible_frames;
        let wait =
            if self.c().randomization { 1 + hash_random(self.params.seed, n, frame, n_av.max(1)) } else { n_av + 1 };
        self.vis.next_test[n as usize] = frame + wait;
    }

    /// Whether the first query in flight has its result; polls it.
    fn first_query_finished(q: &Queues, device: &mut dyn Device) -> Option<u64> {
        q.query.front().and_then(|p| device.poll(p.query))
    }

    /// Fig. 4.6: the CHC++ main traversal loop, for one frame.
    fn frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        let (h, frame) = (input.hierarchy, input.frame);
        let c = self.c();
        let mut q = Queues {
            distance: DistanceQueue::default(),
            query: VecDeque::new(),
            i_queue: vec![],
            v_queue: VecDeque::new(),
            render: vec![],
            report: FrameReport::default(),
        };
        // DistanceQueue.push(Root)
        q.distance.push(h, input.camera.position, h.root(), false);
        // while !DistanceQueue.Empty() || !QueryQueue.Empty()
        while !q.distance.is_empty() || !q.query.is_empty() {
            // while !QueryQueue.Empty() && (DistanceQueue.Empty() || FirstQueryFinished)
            while !q.query.is_empty() {
                let mut result = None;
                if !q.distance.is_empty() {
                    result = Self::first_query_finished(&q, device);
                    if result.is_none() {
                        break;
                    }
                }
                // while !FirstQueryFinished && !v-queue.Empty(): fill the waiting time
                // with queries for previously visible nodes.
                while result.is_none() && !q.v_queue.is_empty() {
                    result = Self::first_query_finished(&q, device);
                    if result.is_none() {
                        let n = q.v_queue.pop_front().unwrap_or_default();
                        Self::flush_render_queue(input, &mut q, device);
                        self.issue_query(input, vec![(n, true)], &mut q, device);
                    }
                }
                // N = QueryQueue.Pop(); HandleReturnedQuery(N)
                let Some(p) = q.query.pop_front() else { break };
                let pixels = match result {
                    Some(pixels) => pixels,
                    None => {
                        Self::flush_render_queue(input, &mut q, device);
                        device.wait(p.query)
                    }
                };
                self.handle_returned_query(input, p, pixels, &mut q, device);
            }
            // else if !DistanceQueue.Empty(): N = DistanceQueue.DeQueue()
            if let Some((n, inherited)) = q.distance.pop() {
                visit(device);
                let keep_old = c.frustum_handling && (inherited || self.vis.previously_frustum_culled(n, frame));
                // if InsideViewFrustum(N) (else: frustum culled, 4.3.5)
                if !in_frustum(input, n) {
                    if !c.frustum_handling {
                        self.vis.visible[n as usize] = false;
                    }
                    self.vis.visit(n, frame, true);
                } else {
                    let was_visible = self.vis.was_visible(n, frame, keep_old);
                    self.vis.visit(n, frame, false);
                    self.vis.visible[n as usize] = false; // invisible by default
                    if eye_near(input, &h.node(n).bounds) {
                        self.vis.pull_up(h, n);
                        self.traverse_node(input, n, keep_old, &mut q, device);
                    } else if !was_visible {
                        // if !WasVisible(N): QueryPreviouslyInvisibleNode(N)
                        self.query_previously_invisible_node(input, n, &mut q, device);
                    } else {
                        // if N.IsLeaf(): if QueryReasonable(N) v-queue.push(N)
                        // else PullUpVisibility(N); then TraverseNode(N)
                        if h.is_leaf(n) {
                            if self.query_reasonable(n, frame) {
                                if c.batching {
                                    q.v_queue.push_back(n);
                                } else {
                                    self.issue_query(input, vec![(n, true)], &mut q, device);
                                }
                            } else {
                                self.vis.pull_up(h, n);
                            }
                        }
                        self.traverse_node(input, n, keep_old, &mut q, device);
                    }
                }
                // if DistanceQueue.Empty(): issue remaining query batch
                if q.distance.is_empty() {
                    self.issue_multi_queries(input, &mut q, device);
                }
            }
        }
        // while !v-queue.empty(): remaining previously visible node queries, one batch
        Self::flush_render_queue(input, &mut q, device);
        while let Some(n) = q.v_queue.pop_front() {
            self.issue_query(input, vec![(n, true)], &mut q, device);
        }
        // while !QueryQueue.empty(): N = QueryQueue.pop(); HandleReturnedQuery(N)
        while let Some(p) = q.query.pop_front() {
            let pixels = device.wait(p.query);
            self.handle_returned_query(input, p, pixels, &mut q, device);
            // Visible answers here only update classifications; anything they render
            // goes out at once.
            Self::flush_render_queue(input, &mut q, device);
        }
        q.report
    }
}

impl Culler for ChcPlusPlus {
    fn name(&self) -> String {
        "chcpp".into()
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        let h = input.hierarchy;
        self.vis.begin_frame(h, input.frame);
        self.tight.begin_frame(h);
        let report = self.frame(input, device);
        self.vis.end_frame(h);
        report
    }

    fn p_keep(&self) -> Option<&PKeep> {
        Some(&self.p_keep)
    }
}
